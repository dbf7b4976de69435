"""Threat-gated residuals: the learner decides only while a fast obstacle is close.

Most of a failure episode is plain expert driving; what decides it is a few seconds around the
crossing of a fast obstacle. ``ThreatGate`` reads an agent's raw observation and is open while
some listed obstacle moves at ``min_speed`` m/s or faster within ``max_distance`` m (surface
distance). ``GatedRepeat`` turns that into a semi-MDP for the learner: a decision is held for
``repeat`` env steps; then, while the gate is closed, the env advances with a zero correction
(the expert's own action) until the gate opens or the episode ends, and the rewards of all those
steps are summed into the decision's reward. ``agents.residual.ResidualPolicy`` applies the same
rule at deployment, so a gated residual acts exactly as it was trained.

Order: env -> single agent -> residual -> GatedRepeat -> Monitor -> VecNormalize (the gate reads
the residual wrapper's raw observation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from hetswarm_marl.envs.layout import OBSTACLE_FEATURES
from hetswarm_marl.wrappers.repeat import ActionRepeat

_DIST = OBSTACLE_FEATURES.index("dist")
_VX = OBSTACLE_FEATURES.index("vx")
_VY = OBSTACLE_FEATURES.index("vy")
_VALID = OBSTACLE_FEATURES.index("valid")

MAX_RESET_TRIES = 20
"""Resets tried in a row when episodes end before the gate ever opens."""


@dataclass(frozen=True)
class GateParams:
    """When a gated residual may act (see the module docstring)."""

    min_speed: float = 0.35
    """Obstacles at least this fast (m/s) count as threats (the failure family's crossing
    obstacle moves at >= 0.4 m/s, its background movers at 0.24 m/s)."""
    max_distance: float = 2.0
    """... while their surface is at most this far (m)."""

    def __post_init__(self) -> None:
        if not self.min_speed >= 0:
            raise ValueError(f"gate.min_speed must be >= 0, got {self.min_speed}")
        if not self.max_distance > 0:
            raise ValueError(f"gate.max_distance must be > 0, got {self.max_distance}")


class ThreatGate:
    """``gate(obs) -> bool`` for one agent's observation layout."""

    def __init__(self, layout: Any, params: GateParams | None = None):
        self.params = params or GateParams()
        sl = layout.slices["obstacles"]
        self._start = sl.start
        self._k, self._f = layout.shapes["obstacles"]
        self._size = layout.size

    def __call__(self, obs: np.ndarray) -> bool:
        rows = np.asarray(obs[self._start : self._start + self._k * self._f]).reshape(
            self._k, self._f
        )
        speed2 = rows[:, _VX] ** 2 + rows[:, _VY] ** 2
        p = self.params
        near = rows[:, _DIST] <= p.max_distance
        hit = (rows[:, _VALID] > 0.5) & (speed2 >= p.min_speed**2) & near
        return bool(hit.any())


class GatedRepeat(ActionRepeat):
    """Hold each decision ``repeat`` steps, then skip ahead (zero correction) while the gate is
    closed; the reward is the sum over all steps taken, ``info["env_steps"]`` their number."""

    def __init__(self, env: gym.Env, gate: ThreatGate, repeat: int = 1):
        super().__init__(env, repeat)
        self.gate = gate
        self._zero = np.zeros(env.action_space.shape, dtype=np.float32)

    def _raw(self, obs: np.ndarray) -> np.ndarray:
        """The raw observation the gate reads (the residual wrapper's, when it has a view)."""
        raw = getattr(self.env, "last_raw_observation", None)
        return obs if raw is None else raw

    def _skip(self, obs: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict, int]:
        total, steps, info = 0.0, 0, {}
        terminated = truncated = False
        while not self.gate(self._raw(obs)):
            obs, reward, terminated, truncated, info = self.env.step(self._zero)
            total += float(reward)
            steps += 1
            if terminated or truncated:
                break
        return obs, total, terminated, truncated, info, steps

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        for _ in range(MAX_RESET_TRIES):
            obs, info = self.env.reset(seed=seed, options=options)
            obs, _, terminated, truncated, _, _ = self._skip(obs)
            if not (terminated or truncated):
                return obs, info
            seed = None  # the next layout comes from the env's own RNG
        raise RuntimeError(
            f"the threat gate never opened in {MAX_RESET_TRIES} episodes in a row; "
            "gated residuals need scenarios with fast obstacles (suite 'failure')"
        )

    def step(self, action: np.ndarray):
        obs, total, terminated, truncated, info = super().step(action)
        if not (terminated or truncated):
            steps = info["env_steps"]
            obs, extra, terminated, truncated, skip_info, skipped = self._skip(obs)
            total += extra
            if skip_info:
                info = dict(skip_info)
            info["env_steps"] = steps + skipped
        return obs, total, terminated, truncated, info
