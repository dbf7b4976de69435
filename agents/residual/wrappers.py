"""Gymnasium wrappers that train residuals: composition with a base policy, threat-gated hold.

``ResidualActionWrapper(single_agent_env, base, scale)`` turns the learner's action into a
correction ``delta`` of a base policy (the expert): executed action = ``compose(base(obs),
delta, scale)``. The base sees the wrapped env's observation, i.e. the raw observation when the
order is env -> single agent -> residual -> Monitor -> VecNormalize. The base is called exactly
once per env step, on the observation the action is chosen for, so a stateful base behaves as it
does alone; a zero delta reproduces its actions. With ``include_base_action=True`` the
observation is ``concat(raw_obs, base_action)``: the base's action for that very observation
(the one that will be corrected).

``GatedRepeat(env, gate, repeat)`` turns a ``ThreatGate`` into a semi-MDP for the learner: a
decision is held for ``repeat`` env steps; then, while the gate is closed, the env advances with
a zero correction (the expert's own action) until the gate opens or the episode ends, and the
rewards of all those steps are summed into the decision's reward.
``agents.residual.compose.ResidualPolicy`` applies the same rule at deployment.

Order: env -> SingleAgentEnv -> ResidualActionWrapper -> ActionRepeat or GatedRepeat -> Monitor
-> VecNormalize (the gate reads the residual wrapper's raw observation).
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agents.residual.compose import check_scale, compose, residual_observation_space
from agents.residual.gate import ThreatGate
from hetswarm_marl.wrappers.repeat import ActionRepeat

log = logging.getLogger(__name__)

MAX_RESET_TRIES = 20
"""Resets tried in a row when episodes end before the gate ever opens."""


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
        self.scale = check_scale(scale)
        self.base = base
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
