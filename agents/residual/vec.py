"""ResidualVecAdapter: ``ResidualActionWrapper`` for the rows of a batched single-agent env
(``hetswarm_marl.wrappers.vec_single_agent.SingleAgentVecEnv``).

The base (a batched expert, ``agents.batched``) is called once per env step on the rows that
step, on their raw observations; the learner sees ``concat(raw, base_action)`` with
``include_base_action`` and its held correction is composed with the base action of every
step (``compose``, the one rule). Threat views and gates are not supported here (use
``num_envs: 1`` for them).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from agents.residual.compose import check_scale, compose, residual_observation_space


class ResidualVecAdapter:
    """Learner action = correction of ``base``'s action, for ``n`` rows."""

    def __init__(
        self,
        base: Any,
        n: int,
        obs_space: spaces.Box,
        act_space: spaces.Box,
        scale: float = 0.5,
        include_base_action: bool = False,
    ):
        self.base, self.scale = base, check_scale(scale)
        self.include_base_action = include_base_action
        self.observation_space = residual_observation_space(
            obs_space, act_space, include_base_action
        )
        self.action_space = spaces.Box(-1.0, 1.0, act_space.shape, dtype=np.float32)
        self._base_action = np.zeros((n, *act_space.shape), np.float32)

    def observe(self, raw: np.ndarray, rows: np.ndarray) -> np.ndarray:
        act = np.asarray(self.base.predict(raw, rows=rows)[0], dtype=np.float32)
        self._base_action[rows] = act
        if not self.include_base_action:
            return raw
        return np.concatenate([raw, act], axis=1).astype(np.float32)

    def act(self, action: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return compose(self._base_action[rows], action, self.scale)

    def reset(self, rows: np.ndarray) -> None:
        self.base.reset(rows)
