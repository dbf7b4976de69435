"""A scripted correction on the expert drone against fast obstacles: the residual teacher.

The paper's drone controller (APF, ``agents.expert``) reacts to where obstacles are, not to
where they will be. In the ``failure`` suite a tall obstacle faster than the team sweeps across
the route, and most of the expert's failures are the drone meeting it. ``ThreatCheckDrone``
keeps the expert's command unless a constant-velocity prediction says it brings the drone
within ``safe_margin`` of a fast obstacle over the next ``horizon_s``; then it scales the
expert's planar velocity (slow down, stop, back off, or dash) to the first scale in ``scales``
that is predicted clear, or to the one with the largest predicted clearance. The height command
is never changed. It is the check the expert rover already has (``MovingObstacleCheck``) carried
to the drone, in its simplest form.

It is not the expert (the expert stays the paper's controller, and its digest is unchanged by
this module) and not a learner: it is the scripted baseline and teacher a learned drone residual
is measured against, as ``python -m eval --policy drone_0=expert+check``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.base import Policy
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES

_NX, _NY, _DIST, _VX, _VY, _RADIUS, _LOW, _VALID = (
    OBSTACLE_FEATURES.index(name)
    for name in ("near_dx", "near_dy", "dist", "vx", "vy", "radius", "is_low", "valid")
)


@dataclass(frozen=True)
class ThreatCheckParams:
    """When and how ``ThreatCheckDrone`` corrects the expert (see the module docstring)."""

    horizon_s: float = 2.5
    """How far ahead (s) the constant-velocity prediction looks."""
    samples: int = 26
    """Instants sampled over ``[0, horizon_s]``."""
    body_radius: float = 0.2
    """The drone's radius (m) in the prediction: body, propellers and a tracking allowance."""
    safe_margin: float = 0.15
    """Predicted surface clearance (m) below which the expert's command is corrected."""
    min_speed: float = 0.35
    """Tall obstacles at least this fast (m/s) are checked (the failure suite's crossing
    obstacle moves at >= 0.4 m/s, its background movers at 0.24 m/s)."""
    scales: tuple[float, ...] = (1.0, 0.7, 0.4, 0.0, -0.5, 1.5, 2.5)
    """Candidate scales of the expert's planar velocity, tried in order (the first is the
    expert's own command; a scaled speed is capped at the drone's maximum)."""

    def __post_init__(self) -> None:
        for name in ("horizon_s", "body_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"threat_check.{name} must be finite and > 0, got {value}")
        for name in ("safe_margin", "min_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"threat_check.{name} must be finite and >= 0, got {value}")
        if not 2 <= self.samples <= 1000:
            raise ValueError(f"threat_check.samples must be in [2, 1000], got {self.samples}")
        if not self.scales or self.scales[0] != 1.0:
            raise ValueError(f"threat_check.scales must start with 1.0, got {self.scales}")
        if not all(math.isfinite(s) and abs(s) <= 10.0 for s in self.scales):
            raise ValueError(f"threat_check.scales must be finite, |s| <= 10, got {self.scales}")


class ThreatCheckDrone:
    """``base`` (the expert drone) with the fast-obstacle check (see the module docstring).

    ``layout``: the drone's observation layout; ``max_speed_xy``: the planar speed (m/s) that
    an action of 1 commands. Accepts one observation or a batch of rows."""

    def __init__(
        self,
        base: Policy,
        layout: Any,
        max_speed_xy: float,
        params: ThreatCheckParams | None = None,
    ):
        if not (math.isfinite(max_speed_xy) and max_speed_xy > 0):
            raise ValueError(f"max_speed_xy must be finite and > 0, got {max_speed_xy}")
        self.params = params or ThreatCheckParams()
        self._base = base
        self._vmax = float(max_speed_xy)
        sl = layout.slices["obstacles"]
        self._start = sl.start
        self._k, self._f = layout.shapes["obstacles"]
        self._size = layout.size
        self._times = np.linspace(0.0, self.params.horizon_s, self.params.samples)
        self._scales = np.asarray(self.params.scales, np.float64)
        self.corrections = 0
        """Decisions whose command the check changed since the last ``reset``."""

    def reset(self) -> None:
        self._base.reset()
        self.corrections = 0

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        action, state = self._base.predict(observation, state, episode_start, deterministic)
        obs = np.asarray(observation, np.float64)
        out = np.array(action, np.float32)
        rows_obs, rows_act = obs.reshape(-1, self._size), out.reshape(-1, out.shape[-1])
        for row, act in zip(rows_obs, rows_act, strict=True):
            fixed = self.corrected(row, act)
            if fixed is not act:
                act[:] = fixed
                self.corrections += 1
        return out, state

    def corrected(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """``action`` (the expert's, for ``obs``) as the check corrects it; ``action`` itself
        when the check keeps it."""
        scale = self.scale_for(np.asarray(obs, np.float64), action)
        if scale == 1.0:
            return action
        out = np.array(action, np.float32)
        out[:2] = self._scaled(np.asarray(action[:2], np.float64) * self._vmax, scale) / self._vmax
        return out

    def scale_for(self, obs: np.ndarray, action: np.ndarray) -> float:
        """The scale applied to ``action``'s planar velocity for observation ``obs``."""
        threats = self._threats(obs)
        v = np.asarray(action[:2], np.float64) * self._vmax
        if threats is None or not np.any(v):
            return 1.0
        clear = self.clearances(threats, np.stack([self._scaled(v, s) for s in self._scales]))
        p = self.params
        if clear[0] >= p.safe_margin:
            return 1.0
        ok = np.flatnonzero(clear[1:] >= p.safe_margin)
        return float(self._scales[1 + ok[0]] if ok.size else self._scales[int(np.argmax(clear))])

    def clearances(self, threats: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """Predicted smallest surface clearance (m) to ``threats`` (rows: centre x, y, velocity
        x, y, radius; relative to the drone) for each planar velocity (rows, m/s)."""
        t = self._times[None, None, :]
        rel_v = threats[None, :, 2:4] - velocities[:, None, :]  # (V, K, 2)
        x = threats[None, :, 0:1] + rel_v[..., 0:1] * t  # (V, K, T)
        y = threats[None, :, 1:2] + rel_v[..., 1:2] * t
        gap = np.hypot(x, y) - threats[None, :, 4:5] - self.params.body_radius
        return gap.min(axis=(1, 2))

    def _threats(self, obs: np.ndarray) -> np.ndarray | None:
        rows = obs[self._start : self._start + self._k * self._f].reshape(self._k, self._f)
        speed = np.hypot(rows[:, _VX], rows[:, _VY])
        near = np.hypot(rows[:, _NX], rows[:, _NY])
        keep = (
            (rows[:, _VALID] > 0.5)
            & (rows[:, _LOW] < 0.5)
            & (speed >= self.params.min_speed)
            & (near > 1e-9)
        )
        if not np.any(keep):
            return None
        r = rows[keep]
        reach = (r[:, _DIST] + r[:, _RADIUS]) / near[keep]  # the nearest surface point -> centre
        return np.column_stack(
            [r[:, _NX] * reach, r[:, _NY] * reach, r[:, _VX], r[:, _VY], r[:, _RADIUS]]
        )

    def _scaled(self, v: np.ndarray, scale: float) -> np.ndarray:
        out = v * scale
        n = math.hypot(out[0], out[1])
        return out * (self._vmax / n) if n > self._vmax else out


def make_threat_check_team(env: Any, params: ThreatCheckParams | None = None) -> dict[str, Policy]:
    """``agents.expert.make_expert_team(env)`` with every drone wrapped in ``ThreatCheckDrone``
    (the rovers run the expert unchanged)."""
    from agents.expert import make_expert_team

    team = make_expert_team(env)
    vmax = float(env.config.drone.max_speed_xy)
    return {
        agent: (
            ThreatCheckDrone(policy, env.obs_layout(agent), vmax, params)
            if agent.startswith("drone")
            else policy
        )
        for agent, policy in team.items()
    }
