"""Residual composition: ``executed = clip(base(obs) + scale * delta, -1, 1)``.

``compose`` is the one composition rule, used by the training wrapper
(``agents.residual.wrappers.ResidualActionWrapper``) and by the deployed ``ResidualPolicy``.

``ResidualPolicy``: a base policy (the expert) plus a learned, scaled correction. The
residual sees ``concat(obs, base(obs))`` when it was trained with the base action in its
observation. The base is called on every observation (it keeps its own state); the residual
decides every ``repeat`` calls and its correction is held in between, exactly as
``ActionRepeat`` above ``ResidualActionWrapper`` did in training. With a ``gate``
(``agents.residual.gate.ThreatGate``) a decision that falls due while the gate is closed is a
zero correction, and the gate is asked again at the next call, as ``GatedRepeat`` did in
training. With a ``view`` (``agents.residual.threat_view.ThreatView``) the residual sees
``view.observe(obs, base(obs))`` and its held correction is rotated by ``view.to_world`` at
every call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Real
from typing import Any

import numpy as np
from gymnasium import spaces

from agents.base import Policy
from hetswarm_marl.wrappers.repeat import checked_repeat

MAX_SCALE = float(np.finfo(np.float32).max)
"""The largest residual scale: the composition runs in float32, and a larger scale would be
inf there, turning a zero correction (a closed gate) into ``inf * 0 = NaN``."""


def check_scale(scale: Any, name: str = "residual scale") -> float:
    """``scale`` as a float; ValueError naming ``name`` unless a number in (0, ``MAX_SCALE``]."""
    ok = isinstance(scale, Real) and not isinstance(scale, bool) and math.isfinite(scale)
    if not (ok and 0 < scale <= MAX_SCALE):
        raise ValueError(f"{name} must be > 0 and at most {MAX_SCALE:.3g}, got {scale!r:.40}")
    return float(scale)


def compose(base_action: np.ndarray, delta: np.ndarray, scale: float) -> np.ndarray:
    """``clip(base + scale * delta, -1, 1)`` in float32 (the one composition rule)."""
    base = np.asarray(base_action, dtype=np.float32)
    out = base + np.float32(scale) * np.asarray(delta, dtype=np.float32)
    return np.clip(out, -1.0, 1.0).astype(np.float32)


def residual_observation_space(
    obs_space: spaces.Box, action_space: spaces.Box, include_base_action: bool
) -> spaces.Box:
    """The learner's observation space of a residual policy (without a threat view)."""
    if not include_base_action:
        return obs_space
    low = np.concatenate([obs_space.low, action_space.low]).astype(np.float32)
    high = np.concatenate([obs_space.high, action_space.high]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class HeldPolicy:
    """Shared bookkeeping: a decision every ``repeat`` calls, held in between."""

    def __init__(self, repeat: int = 1):
        self.repeat = checked_repeat(repeat)
        self._calls = 0
        self._held: np.ndarray | None = None

    def _due(self) -> bool:
        return self._held is None or self._calls % self.repeat == 0

    def _tick(self) -> None:
        self._calls += 1

    def _forget(self) -> None:
        self._calls = 0
        self._held = None

    def _begin(self, observation: np.ndarray, episode_start: np.ndarray | None) -> np.ndarray:
        """Reset at an episode start; the observation as one float32 vector."""
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        return single_observation(observation)

    def reset(self) -> None:
        raise NotImplementedError


def single_observation(observation: np.ndarray) -> np.ndarray:
    """The observation as a float32 vector; stateful policies act on one agent at a time."""
    obs = np.asarray(observation, dtype=np.float32)
    if obs.ndim != 1:
        raise ValueError(f"expected one observation of shape (n,), got shape {obs.shape}")
    return obs


class ResidualPolicy(HeldPolicy):
    """``base`` corrected by ``residual`` (see the module docstring)."""

    def __init__(
        self,
        base: Policy,
        residual: Policy,
        scale: float,
        include_base_action: bool = False,
        repeat: int = 1,
        gate: Callable[[np.ndarray], bool] | None = None,
        view: Any = None,
    ):
        super().__init__(repeat)
        self.gate = gate
        self.view = view
        self.scale = check_scale(scale)
        self.base = base
        self.residual = residual
        self.include_base_action = include_base_action

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = self._begin(observation, episode_start)
        base_action = np.asarray(
            self.base.predict(obs, deterministic=deterministic)[0], dtype=np.float32
        )
        if self._due():
            if self.gate is not None and not self.gate(obs):
                self._held = None  # zero correction; due again at the next call
                return compose(base_action, np.zeros_like(base_action), self.scale), state
            r_obs = self._learner_obs(obs, base_action)
            self._held = np.asarray(
                self.residual.predict(r_obs, deterministic=deterministic)[0], dtype=np.float32
            )
            self._calls = 0  # the hold starts here
        self._tick()
        delta = self._held if self.view is None else self.view.to_world(self._held, obs)
        return compose(base_action, delta, self.scale), state

    def _learner_obs(self, obs: np.ndarray, base_action: np.ndarray) -> np.ndarray:
        if self.view is not None:
            return self.view.observe(obs, base_action)
        return np.concatenate([obs, base_action]) if self.include_base_action else obs

    def reset(self) -> None:
        self._forget()
        self.base.reset()
        self.residual.reset()
