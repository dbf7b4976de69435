"""PerRowPolicy: any scalar policies behind the batched interface, one policy per row.

Row ``i`` of ``predict`` is ``policies[i].predict(observation[i])``: exactly the scalar
policy fed that row's observations. For stateful policies that cannot be vectorised (the
rover expert) or are loaded per world (trained partners).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def checked_batch(
    observation: Any, size: int, n_rows: int, episode_start: Any
) -> tuple[np.ndarray, np.ndarray]:
    """``observation`` as an (n_rows, size) array and ``episode_start`` as (n_rows,) bool (all
    False when None); a wrong shape is refused, naming both shapes."""
    obs = np.asarray(observation)
    if obs.shape != (n_rows, size):
        raise ValueError(
            f"observation has shape {obs.shape}; expected {(n_rows, size)} "
            "(rows x observation size)"
        )
    if episode_start is None:
        return obs, np.zeros(n_rows, bool)
    return obs, np.asarray(episode_start, bool).reshape(n_rows)


class PerRowPolicy:
    """``len(policies)`` scalar policies, one per row (see the module docstring)."""

    def __init__(self, policies: Sequence[Any], action_dim: int, obs_size: int):
        if not policies:
            raise ValueError(f"{type(self).__name__} needs at least one policy (one per row)")
        self.policies = list(policies)
        self.batch_size = len(self.policies)
        self.action_dim, self.size = action_dim, obs_size

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Reset the policies of ``rows`` (bool mask or indices; None: every row)."""
        idx = range(self.batch_size) if rows is None else np.arange(self.batch_size)[rows]
        for i in idx:
            self.policies[int(i)].reset()

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """Actions (B, action_dim) float32 for observations (B, obs_dim); ``episode_start``
        (B,) bool resets those rows first. ``rows``: an index array; then ``observation``
        holds those rows only (the other policies are not called)."""
        idx = range(self.batch_size) if rows is None else [int(i) for i in rows]
        obs, starts = checked_batch(observation, self.size, len(idx), episode_start)
        out = np.empty((len(idx), self.action_dim), np.float32)
        for k, (i, row) in enumerate(zip(idx, obs, strict=True)):
            if starts[k]:
                self.policies[i].reset()
            out[k] = self.policies[i].predict(row, deterministic=deterministic)[0]
        return out, state
