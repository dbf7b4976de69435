"""A compact, goal-aligned view for residual learners (``residual.features: threat``).

The full observation is in the world frame and lists obstacles nearest first, so a learner must
find the fast obstacle among eight slots and learn every crossing once per route direction.
``ThreatView`` gives it instead, in the agent's *goal frame* (x toward its goal, y to the left):

- goal distance; own velocity; the expert's action (a drone's xy rotated into the frame);
- rovers: heading, leader offset and leader velocity;
- the ``n_threats`` nearest obstacles moving at ``min_speed`` or faster: surface vector,
  distance, velocity, radius, valid (padded with zeros);
- the two nearest obstacles of any kind: surface vector and distance;
- the fraction of time left.

A drone's correction is read in the same frame (along the route, across it, vertical) and
rotated back to the world frame at every env step; a rover's (speed, yaw rate) is already in
its body frame and passes unchanged. The same object serves the training wrapper and the
deployed ``agents.residual.compose.ResidualPolicy``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from agents.residual.gate import check_speed
from hetswarm_marl.config import MAX_K_OBSTACLES
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES

_F = {name: i for i, name in enumerate(OBSTACLE_FEATURES)}
THREAT_FEATURES = 7
NEAREST = 2
BOUND = 100.0


class ThreatView:
    """``observe(obs, base_action)`` and ``to_world(delta, obs)`` for one agent's layout."""

    def __init__(self, layout: Any, n_threats: int = 2, min_speed: float = 0.35):
        if (
            isinstance(n_threats, bool)
            or not isinstance(n_threats, int | np.integer)
            or not 1 <= n_threats <= MAX_K_OBSTACLES
        ):
            raise ValueError(
                f"n_threats must be an integer in [1, {MAX_K_OBSTACLES}], got {n_threats!r:.40}"
            )
        check_speed(min_speed, "threat view min_speed")
        self.rover = "heading" in layout.slices
        self.n_threats = int(n_threats)
        self.min_speed = float(min_speed)
        self._sl = {name: sl for name, sl in layout.slices.items()}
        self._k, self._f = layout.shapes["obstacles"]
        extra = 6 if self.rover else 0
        base = 2 if self.rover else 3
        self.size = 1 + 2 + base + extra + self.n_threats * THREAT_FEATURES + NEAREST * 3 + 1
        self.observation_space = spaces.Box(-BOUND, BOUND, (self.size,), dtype=np.float32)

    def _field(self, obs: np.ndarray, name: str) -> np.ndarray:
        return obs[self._sl[name]]

    def frame(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (toward the goal, to its left) in the world frame."""
        g = np.asarray(self._field(obs, "goal_rel")[:2], np.float64)
        n = float(np.hypot(g[0], g[1]))
        e = g / n if n > 1e-6 else np.array([1.0, 0.0])
        return e, np.array([-e[1], e[0]])

    def observe(self, obs: np.ndarray, base_action: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float64)
        e, left = self.frame(obs)

        def rot(v: np.ndarray) -> list[float]:
            return [float(v[0] * e[0] + v[1] * e[1]), float(v[0] * left[0] + v[1] * left[1])]

        g = self._field(obs, "goal_rel")
        out: list[float] = [float(np.hypot(g[0], g[1]))]
        out += rot(self._field(obs, "velocity")[:2])
        base = np.asarray(base_action, np.float64)
        if self.rover:
            out += [float(base[0]), float(base[1])]
            out += rot(self._field(obs, "heading"))
            out += rot(self._field(obs, "leader_rel")[:2])
            out += rot(self._field(obs, "leader_vel")[:2])
        else:
            out += [*rot(base[:2]), float(base[2])]
        rows = np.asarray(self._field(obs, "obstacles")).reshape(self._k, self._f)
        valid = rows[:, _F["valid"]] > 0.5
        speed = np.hypot(rows[:, _F["vx"]], rows[:, _F["vy"]])
        fast = rows[valid & (speed >= self.min_speed)]  # already nearest first
        for j in range(self.n_threats):
            if j < len(fast):
                r = fast[j]
                out += rot(r[[_F["near_dx"], _F["near_dy"]]])
                out.append(float(r[_F["dist"]]))
                out += rot(r[[_F["vx"], _F["vy"]]])
                out += [float(r[_F["radius"]]), 1.0]
            else:
                out += [0.0] * THREAT_FEATURES
        near = rows[valid]
        for j in range(NEAREST):
            if j < len(near):
                out += [*rot(near[j, [_F["near_dx"], _F["near_dy"]]]), float(near[j, _F["dist"]])]
            else:
                out += [0.0, 0.0, 0.0]
        out.append(float(self._field(obs, "time_left_frac")[0]))
        return np.clip(np.asarray(out, np.float32), -BOUND, BOUND)

    def to_world(self, delta: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The learner's correction in the env's action frame."""
        delta = np.asarray(delta, np.float32)
        if self.rover:
            return delta
        e, left = self.frame(np.asarray(obs, np.float64))
        out = delta.copy()
        out[0] = delta[0] * e[0] + delta[1] * left[0]
        out[1] = delta[0] * e[1] + delta[1] * left[1]
        return out
