"""The env's per-agent infos: fixed keys, numbers only, and the names of the integer codes.

Every ``infos[agent]`` (at reset and at every step) has the keys ``INFO_KEYS``, each a finite
number or a fixed-shape float array, so tensor libraries (TorchRL, BenchMARL, RLlib) and
PettingZoo's seed tests take the raw env. Where a value does not apply, a documented sentinel
stands in and a ``*_valid`` flag (0/1) says so:

- ``termination_reason``: int code, name ``TERMINATION_REASONS[code]`` (0: the episode goes on);
- ``collided_with``: int code of what the agent touched, name ``COLLISION_KINDS[code]``
  (0: nothing);
- ``at_goal``: 0/1;
- ``link_length`` (m): rover-to-leader planar distance; ``LINK_SENTINEL_M`` (0.0) for drones,
  which have no leader, with ``link_valid`` 0 (1 for rovers);
- ``min_clearance`` (m): centre-to-surface distance to the nearest obstacle the agent must
  avoid; with no such obstacle, the observation padding distance (arena diagonal + 1 m) and
  ``clearance_valid`` 0;
- ``t`` (s), ``goal_distance`` (m): floats; ``position``, ``velocity``: (3,) float arrays.

``termination_reason_name(code)`` and ``collision_kind_name(code)`` turn a code back into its
name (``None`` for code 0); ``termination_reason_code(name)`` and ``collision_kind_code(name)``
go the other way.
"""

from __future__ import annotations

import math
import operator
from typing import Any

import numpy as np

from hetswarm_marl.envs.context import StepContext

TERMINATION_REASONS: tuple[str | None, ...] = (
    None,
    "goal",
    "collision",
    "out_of_arena",
    "link_broken",
    "time_limit",
)
"""Name of each ``termination_reason`` code (index = code; 0, ``None``: the episode goes on)."""

COLLISION_KINDS: tuple[str | None, ...] = (None, "tall", "low", "drone", "rover", "ground")
"""Name of each ``collided_with`` code (index = code; 0, ``None``: nothing touched)."""

LINK_SENTINEL_M = 0.0
"""``link_length`` of an agent without a leader (drones); ``link_valid`` is 0 then."""

INFO_KEYS: tuple[str, ...] = (
    "termination_reason",
    "t",
    "position",
    "velocity",
    "min_clearance",
    "clearance_valid",
    "collided_with",
    "at_goal",
    "goal_distance",
    "link_length",
    "link_valid",
)
"""The keys of every ``infos[agent]``, at reset and at every step."""

_MAX_SHOWN_CODE = 10**6


def termination_reason_name(code: Any) -> str | None:
    """The name of a ``termination_reason`` code (``None`` for 0); ValueError if unknown."""
    return _name_of(code, TERMINATION_REASONS, "termination_reason")


def collision_kind_name(code: Any) -> str | None:
    """The name of a ``collided_with`` code (``None`` for 0); ValueError if unknown."""
    return _name_of(code, COLLISION_KINDS, "collided_with")


def termination_reason_code(name: str | None) -> int:
    """The code of a termination reason name (``None``: 0); ValueError if unknown."""
    return _code_of(name, TERMINATION_REASONS, "termination_reason")


def collision_kind_code(name: str | None) -> int:
    """The code of a collision kind name (``None``: 0); ValueError if unknown."""
    return _code_of(name, COLLISION_KINDS, "collided_with")


def agent_info(
    ctx: StepContext, i: int, reason: str | None, clearance_pad_m: float
) -> dict[str, Any]:
    """The info of agent ``i`` (drones first) in ``ctx``; ``reason`` is the step's outcome."""
    clearance = float(ctx.min_clearance[i])
    clearance_valid = math.isfinite(clearance)
    link = float(ctx.link_length[i])
    link_valid = math.isfinite(link)
    return {
        "termination_reason": termination_reason_code(reason),
        "t": float(ctx.t),
        "position": np.array(ctx.pos[i], dtype=np.float64),
        "velocity": np.array(ctx.vel[i], dtype=np.float64),
        "min_clearance": clearance if clearance_valid else float(clearance_pad_m),
        "clearance_valid": int(clearance_valid),
        "collided_with": collision_kind_code(ctx.collided_with[i]),
        "at_goal": int(bool(ctx.at_goal[i])),
        "goal_distance": float(ctx.goal_dist[i]),
        "link_length": link if link_valid else LINK_SENTINEL_M,
        "link_valid": int(link_valid),
    }


def _name_of(code: Any, names: tuple[str | None, ...], key: str) -> str | None:
    index = _as_index(code)
    if index is None or not 0 <= index < len(names):
        raise ValueError(
            f"unknown {key} code {_shown(code)}; codes are 0..{len(names) - 1} ({_legend(names)})"
        )
    return names[index]


def _code_of(name: str | None, names: tuple[str | None, ...], key: str) -> int:
    if name is None or isinstance(name, str):
        for code, known in enumerate(names):
            if known == name:
                return code
    raise ValueError(f"unknown {key} name {_shown(name)}; names are {list(names)}")


def _as_index(code: Any) -> int | None:
    """``code`` as an int (ints, numpy/torch integer scalars, integral floats); else None."""
    if hasattr(code, "item") and getattr(code, "ndim", None) == 0:
        code = code.item()  # numpy / torch scalars
    if isinstance(code, bool):
        return None
    if isinstance(code, float):
        return int(code) if code.is_integer() else None
    try:
        return operator.index(code)
    except TypeError:
        return None


def _shown(value: Any) -> str:
    """A short, bounded rendering of a bad value for an error message."""
    if isinstance(value, int) and not isinstance(value, bool):
        return repr(value) if abs(value) < _MAX_SHOWN_CODE else f"of {value.bit_length()} bits"
    if isinstance(value, str):
        return repr(value[:40] + ("..." if len(value) > 40 else ""))
    if isinstance(value, float):
        return repr(value)
    return f"of type {type(value).__name__}"


def _legend(names: tuple[str | None, ...]) -> str:
    return ", ".join(f"{code}: {name}" for code, name in enumerate(names))
