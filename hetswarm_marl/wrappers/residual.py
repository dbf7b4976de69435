"""Residual action composition: executed action = clip(base(obs) + scale * delta, -1, 1).

``ResidualActionWrapper(single_agent_env, base, scale)`` turns the learner's action into a
correction ``delta`` of a base policy (the expert). The base sees the wrapped env's observation,
i.e. the raw observation when the order is env -> single agent -> residual -> Monitor ->
VecNormalize. The base is called exactly once per env step, on the observation the action is
chosen for, so a stateful base behaves as it does alone; a zero delta reproduces its actions.

With ``include_base_action=True`` the observation is ``concat(raw_obs, base_action)``: the base's
action for that very observation (the one that will be corrected).
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

log = logging.getLogger(__name__)


def compose(base_action: np.ndarray, delta: np.ndarray, scale: float) -> np.ndarray:
    """``clip(base + scale * delta, -1, 1)`` in float32 (the one composition rule)."""
    base = np.asarray(base_action, dtype=np.float32)
    out = base + np.float32(scale) * np.asarray(delta, dtype=np.float32)
    return np.clip(out, -1.0, 1.0).astype(np.float32)


def residual_observation_space(
    obs_space: spaces.Box, action_space: spaces.Box, include_base_action: bool
) -> spaces.Box:
    """The learner's observation space of a residual policy."""
    if not include_base_action:
        return obs_space
    low = np.concatenate([obs_space.low, action_space.low]).astype(np.float32)
    high = np.concatenate([obs_space.high, action_space.high]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class ResidualActionWrapper(gym.Wrapper):
    """Learner action = correction of ``base``'s action (see the module docstring)."""

    def __init__(
        self,
        env: gym.Env,
        base: Any,
        scale: float = 0.5,
        include_base_action: bool = False,
        view: Any = None,
    ):
        """``view``: optional ``ThreatView``; the learner then observes ``view.observe(obs,
        base_action)`` and its correction is ``view.to_world(delta, obs)``."""
        super().__init__(env)
        if not isinstance(env.action_space, spaces.Box):
            raise TypeError("ResidualActionWrapper needs a Box action space")
        if not scale > 0:
            raise ValueError(f"residual scale must be > 0, got {scale}")
        self.base = base
        self.scale = float(scale)
        self.include_base_action = include_base_action
        inner = env.action_space
        self.action_space = spaces.Box(-1.0, 1.0, inner.shape, dtype=np.float32)
        self.view = view
        if view is not None:
            self.observation_space = view.observation_space
        else:
            self.observation_space = residual_observation_space(
                env.observation_space, inner, include_base_action
            )
        self._base_action: np.ndarray | None = None
        self.last_raw_observation: np.ndarray | None = None
        """The env's (raw) observation behind the learner's last one."""

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        self.last_raw_observation = obs
        self._base_action = np.asarray(self.base.predict(obs)[0], dtype=np.float32)
        if self.view is not None:
            return self.view.observe(obs, self._base_action)
        if not self.include_base_action:
            return obs
        return np.concatenate([obs, self._base_action]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.base.reset()
        return self._observe(obs), info

    def step(self, action: np.ndarray):
        if self._base_action is None:
            raise RuntimeError("step() called before reset(); call reset()")
        base_action = self._base_action
        if self.view is not None:
            action = self.view.to_world(action, self.last_raw_observation)
        executed = compose(base_action, action, self.scale)
        obs, reward, terminated, truncated, info = self.env.step(executed)
        info = dict(info)
        info["base_action"] = base_action
        info["executed_action"] = executed
        return self._observe(obs), reward, terminated, truncated, info
