"""BatchedRoverPolicy: ``ExpertRoverPolicy`` behind the batched interface.

Row ``i`` of ``predict`` equals what an ``ExpertRoverPolicy`` fed row ``i``'s observations
alone returns, bit for bit (``tests/vector/test_batched_expert.py``). For the configurations
``agents.batched.rover_vec.VectorRover`` covers (the path-frame formation with the paper-mode
impedance link: both profiles) and at least ``VECTOR_MIN_ROWS`` rows, the rows are computed
together, numpy over rows with the branchy parts (obstacle links, the moving-obstacle check)
per row where they act. Otherwise (fewer rows, world-frame formation, reference-mode link) one
scalar expert per row (``_ScalarRows``: their ``_act`` on plain lists, without diagnostics).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.batched.rover_vec import VectorRover, supported
from agents.batched.rows import PerRowPolicy, checked_batch, checked_reset_rows, checked_rows
from agents.expert.expert import ExpertRoverPolicy

VECTOR_MIN_ROWS = 24
"""Batches of fewer rows run one scalar expert per row: below this, numpy's per-call cost
over the few rows outweighs the Python loop (measured on the dense dynamic scenario)."""


class _ScalarRows(PerRowPolicy):
    """``PerRowPolicy`` over rover experts, calling their ``_act`` on plain lists (one
    ``tolist`` per batch, one float32 conversion at the end) without refreshing their
    ``diagnostics``: the same actions, less per-row overhead."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        picked = checked_rows(rows, self.batch_size)
        idx = range(self.batch_size) if picked is None else picked
        obs, starts = checked_batch(observation, self.size, len(idx), episode_start)
        out = []
        for i, row, start in zip(idx, obs.tolist(), starts.tolist(), strict=True):
            expert = self.policies[i]
            if start:
                expert.reset()
            expert._single = False
            out.append(expert._act(row))
        return np.array(out, dtype=np.float32).reshape(len(idx), self.action_dim), state


class BatchedRoverPolicy:
    """``len(experts)`` rover experts, one per row (see the module docstring); ``experts``
    gives the parameters (all rows must be configured alike, as in
    ``make_batched_expert_team``)."""

    def __init__(self, experts: Sequence[ExpertRoverPolicy]):
        if not experts:
            raise ValueError("BatchedRoverPolicy needs at least one expert (one per row)")
        self._experts = list(experts)
        self.batch_size = len(self._experts)
        self.action_dim, self.size = 2, self._experts[0].size
        self._rows: _ScalarRows | None = None
        self._vec: VectorRover | None = None
        if supported(self._experts[0]) and self.batch_size >= VECTOR_MIN_ROWS:
            self._vec = VectorRover(self._experts[0], self.batch_size)
        else:
            self._rows = _ScalarRows(self._experts, 2, self.size)

    @property
    def experts(self) -> list[ExpertRoverPolicy]:
        """The scalar experts: one per row when they run per row (``vectorised`` False);
        else only the parameters' source (their own state is not advanced)."""
        return self._experts

    @property
    def vectorised(self) -> bool:
        """Whether the rows are computed together (``VectorRover``)."""
        return self._vec is not None

    @property
    def core(self) -> VectorRover | None:
        """The vectorised rows (their link, disconnection and evasion state), if vectorised."""
        return self._vec

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Reset ``rows`` (bool mask or indices; None: every row)."""
        if self._rows is not None:
            self._rows.reset(rows)
            return
        picked = checked_reset_rows(rows, self.batch_size)
        self._vec.reset(np.arange(self.batch_size) if picked is None else picked)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """Actions (B, 2) float32 for observations (B, obs_dim); ``episode_start`` (B,) bool
        resets those rows first. ``rows``: an index array; then ``observation`` holds those
        rows only (the other rows keep their state untouched)."""
        if self._rows is not None:
            return self._rows.predict(observation, state, episode_start, deterministic, rows)
        picked = checked_rows(rows, self.batch_size)
        g = np.arange(self.batch_size) if picked is None else np.array(picked, np.int64)
        obs, starts = checked_batch(observation, self.size, len(g), episode_start)
        if starts.any():
            self._vec.reset(g[starts])
        return self._vec.act(obs.astype(np.float64), g).astype(np.float32), state
