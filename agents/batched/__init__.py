"""Expert policies for batches of observations (one row per world of a vector env).

- ``BatchedDronePolicy``: the drone APF expert vectorised over rows (per-row escape state),
  bit-identical to ``ExpertDronePolicy`` row by row.
- ``BatchedRoverPolicy``: ``ExpertRoverPolicy`` row by row, bit-identical; from
  ``VECTOR_MIN_ROWS`` rows vectorised (``rover_vec.VectorRover``: numpy over rows, the
  obstacle links and evasions per row where they act), below that (or for a world-frame
  formation) one scalar expert per row; ``PerRowPolicy`` runs any scalar policies per row
  (e.g. trained partners).
- ``make_batched_expert_team(env, batch_size, profile, overrides)``.

``predict(obs (B, n), state=None, episode_start=(B,) bool, rows=None) -> (actions (B, m),
state)`` (``rows``: an index array, ``obs`` then holds those rows only); ``reset(rows=None)``.
"""

from agents.batched.drone import BatchedDronePolicy
from agents.batched.rover import BatchedRoverPolicy
from agents.batched.rows import PerRowPolicy
from agents.batched.team import make_batched_expert_team

__all__ = ["BatchedDronePolicy", "BatchedRoverPolicy", "PerRowPolicy", "make_batched_expert_team"]
