"""PerRowPolicy: any scalar policies behind the batched interface, one policy per row.

Row ``i`` of ``predict`` is ``policies[i].predict(observation[i])``: exactly the scalar
policy fed that row's observations. For stateful policies that cannot be vectorised (the
rover expert) or are loaded per world (trained partners).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hetswarm_marl.envs.actions import numeric_array
from hetswarm_marl.envs.vector.env import MAX_NUM_ENVS


def checked_batch_size(batch_size: Any) -> int:
    """``batch_size`` as an int: an integer (numpy integers too) in [1, ``MAX_NUM_ENVS``], one
    row per world of a vector env; ``ValueError`` naming it otherwise (before any row's
    policy is built, so a huge count does not exhaust memory)."""
    if isinstance(batch_size, bool) or not isinstance(batch_size, int | np.integer):
        raise ValueError(f"batch_size must be an integer >= 1, got {batch_size!r}")
    if not 1 <= batch_size <= MAX_NUM_ENVS:
        raise ValueError(
            f"batch_size must be an integer in [1, {MAX_NUM_ENVS}] (a row per world of a vector "
            f"env), got {batch_size!r}"
        )
    return int(batch_size)


def checked_rows(rows: Any, batch_size: int) -> list[int] | None:
    """``predict``'s ``rows`` as a list of distinct row indices in [0, batch_size) (None stays
    None); ``ValueError`` otherwise. A bool mask is refused (``np.flatnonzero(mask)`` gives
    its indices): numpy would read it as the rows 0 and 1."""
    if rows is None:
        return None
    arr = np.asarray(rows)
    if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iu"):
        raise ValueError(
            f"rows must be a 1-D array of integer row indices, got {arr.dtype} {arr.shape}"
            + (" (for a bool mask pass np.flatnonzero(mask))" if arr.dtype == bool else "")
        )
    idx = arr.astype(np.int64).tolist()
    bad = [i for i in idx if not 0 <= i < batch_size]
    if bad:
        raise ValueError(f"rows {bad[:5]} are outside [0, {batch_size}) (the batch's rows)")
    if len(set(idx)) != len(idx):
        raise ValueError("rows must be distinct: a row is one world and steps once per call")
    return idx


def checked_reset_rows(rows: Any, batch_size: int) -> np.ndarray | None:
    """``reset``'s ``rows``: a bool mask of shape (batch_size,) or row indices (as
    ``checked_rows``), as an int index array (None stays None); ``ValueError`` otherwise."""
    if rows is None:
        return None
    arr = np.asarray(rows)
    if arr.dtype == bool:
        if arr.shape != (batch_size,):
            raise ValueError(
                f"rows as a bool mask must have shape ({batch_size},), got {arr.shape}"
            )
        return np.flatnonzero(arr)
    return np.array(checked_rows(arr, batch_size), np.int64)


def checked_batch(
    observation: Any, size: int, n_rows: int, episode_start: Any
) -> tuple[np.ndarray, np.ndarray]:
    """``observation`` as an (n_rows, size) array of finite numbers and ``episode_start`` as
    (n_rows,) bool (all False when None); a wrong shape, non-numbers (strings, complex) or
    NaN/inf are refused (``ValueError`` naming the argument, the shapes or the rows)."""
    obs = numeric_array(observation, "observation")
    if obs.shape != (n_rows, size):
        raise ValueError(
            f"observation has shape {obs.shape}; expected {(n_rows, size)} "
            "(rows x observation size)"
        )
    bad = ~np.isfinite(obs).all(axis=1)
    if bad.any():
        raise ValueError(
            f"observation contains NaN or inf in row(s) {np.flatnonzero(bad)[:10].tolist()}"
        )
    if episode_start is None:
        return obs, np.zeros(n_rows, bool)
    starts = numeric_array(episode_start, "episode_start")
    if starts.size != n_rows:
        raise ValueError(
            f"episode_start has shape {starts.shape}; expected ({n_rows},) (one flag per row)"
        )
    return obs, starts.astype(bool).reshape(n_rows)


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
        picked = checked_reset_rows(rows, self.batch_size)
        idx = range(self.batch_size) if picked is None else picked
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
        picked = checked_rows(rows, self.batch_size)
        idx = range(self.batch_size) if picked is None else picked
        obs, starts = checked_batch(observation, self.size, len(idx), episode_start)
        out = np.empty((len(idx), self.action_dim), np.float32)
        for k, (i, row) in enumerate(zip(idx, obs, strict=True)):
            if starts[k]:
                self.policies[i].reset()
            out[k] = self.policies[i].predict(row, deterministic=deterministic)[0]
        return out, state
