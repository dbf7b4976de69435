"""Action validation (before anything reaches PyBullet) and dispatch to onboard controllers."""

from __future__ import annotations

import numbers
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

if TYPE_CHECKING:
    from hetswarm_marl.envs.parallel_env import HetSwarmParallelEnv


NUMERIC_KINDS = "biuf"
"""numpy dtype kinds that are numbers an action or observation may hold: bool, int, float."""


def numeric_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a numpy array of bool, int or float numbers (an object array of such
    numbers, e.g. Python ints beyond int64, as float64); ``ValueError`` naming ``what``
    otherwise. Strings, complex numbers and None are refused, not converted (numpy would turn
    ``"0.5"`` into 0.5 and drop an imaginary part with only a warning)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # e.g. ragged nested lists
        raise ValueError(f"{what} is not numeric: {exc}") from exc
    if arr.dtype.kind == "O" and all(_is_real(x) for x in arr.flat):
        return arr.astype(np.float64)
    if arr.dtype.kind not in NUMERIC_KINDS:
        raise ValueError(
            f"{what} is not numeric: got dtype {arr.dtype} (bool, int or float numbers only)"
        )
    return arr


def _is_real(x: Any) -> bool:
    return isinstance(x, numbers.Real | np.bool_)


def validate_actions(
    actions: dict[str, np.ndarray], agents: list[str], action_spaces: dict[str, spaces.Box]
) -> dict[str, np.ndarray]:
    """Check keys, shapes and finiteness; clip into ``Box(-1, 1)``. Raises before any effect."""
    if not isinstance(actions, dict):
        raise TypeError(f"actions must be a dict agent -> array, got {type(actions).__name__}")
    missing = sorted(set(agents) - set(actions))
    unknown = sorted(set(actions) - set(agents))
    if missing or unknown:
        raise KeyError(
            f"action keys must be the live agents {agents}: missing {missing}, unknown {unknown}"
        )
    out = {}
    for a in agents:
        space = action_spaces[a]
        act = numeric_array(actions[a], f"action of {a!r}").astype(np.float64)
        if act.shape != space.shape:
            raise ValueError(f"action of {a!r} has shape {act.shape}; expected {space.shape}")
        if not np.isfinite(act).all():
            raise ValueError(f"action of {a!r} contains NaN or inf: {act.tolist()}")
        out[a] = np.clip(act, space.low, space.high)
    return out


def apply_actions(env: HetSwarmParallelEnv, acts: dict[str, np.ndarray], dt: float) -> None:
    """Turn normalised actions into controller setpoints for this control step."""
    cfg = env.config
    low_level = cfg.action_mode == "low_level"
    dp, rp = cfg.drone, cfg.rover
    states = env._states
    nd = len(env.drones)
    for i, (agent, drone) in enumerate(zip(env.drone_ids, env.drones, strict=True)):
        a = acts[agent]
        if low_level:
            h, m = dp.hover_rpm, dp.max_rpm
            drone.command_rpm(tuple(h + x * ((m - h) if x >= 0 else h) for x in a), states[i])
        else:
            v = (a[0] * dp.max_speed_xy, a[1] * dp.max_speed_xy, a[2] * dp.max_speed_z)
            drone.command_velocity(v, states[i], dt)
    for j, (agent, rover) in enumerate(zip(env.rover_ids, env.rovers, strict=True)):
        a = acts[agent]
        if low_level:
            w = rp.max_speed / rp.wheel_radius
            rover.command_wheels(a[0] * w, a[1] * w)
        else:
            rover.command(a[0] * rp.max_speed, a[1] * rp.max_yaw_rate, states[nd + j], dt)
