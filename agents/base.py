"""The one policy protocol that eval, train and MARL examples use.

Same shape as Stable-Baselines3's ``predict``, so SB3 models, the expert, residual compositions
and the CBS tracker are interchangeable.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """Maps one agent's observation to an action in that agent's action space."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return ``(action, state)``; ``action`` is float32 in the agent's ``Box(-1, 1)``."""
        ...

    def reset(self) -> None:
        """Forget internal state (integrators, plans) before a new episode."""
        ...


class ZeroPolicy:
    """Always the zero action (drone: hold still; rover: stop)."""

    def __init__(self, action_dim: int):
        self._zero = np.zeros(action_dim, np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self._zero.copy(), state

    def reset(self) -> None:
        return None


class RandomPolicy:
    """Uniform random actions in ``Box(-1, 1)``, seeded."""

    def __init__(self, action_dim: int, seed: int | None = None):
        self._dim = action_dim
        self._rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self._rng.uniform(-1.0, 1.0, self._dim).astype(np.float32), state

    def reset(self) -> None:
        return None
