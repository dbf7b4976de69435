"""The batched ``StepContext``: one snapshot of every world per control step.

``take_snapshot`` is ``HetSwarmParallelEnv._snapshot`` over (worlds, agents, obstacles):
moving obstacles at each world's time, surface vectors and distances of every agent to every
obstacle (``ObstacleField.surface_vectors``), goal distances, arena checks, clearances and
link lengths, with the same numpy operations (padding obstacles are masked out). It reads
a ``WorldTables`` (every world) or a ``TableRows`` (some worlds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.envs.vector.worlds import TableRows, WorldTables


@dataclass
class Snapshot:
    """World snapshots after a control step, (W, A, ...) arrays (drones first)."""

    pos: np.ndarray
    quat: np.ndarray
    vel: np.ndarray
    ang: np.ndarray
    yaw: np.ndarray
    rover_cs: np.ndarray
    """(W, R, 2) cos and sin of each rover's yaw (``math``, as the scalar code)."""
    near: np.ndarray
    dist: np.ndarray
    must_avoid: np.ndarray
    collided: np.ndarray
    """(W, A) ``collided_with`` codes (0: nothing)."""
    goal_dist: np.ndarray
    at_goal: np.ndarray
    out_of_arena: np.ndarray
    min_clearance: np.ndarray
    link_length: np.ndarray

    @property
    def state(self) -> tuple[np.ndarray, ...]:
        return self.pos, self.quat, self.vel, self.ang


def _norm2(d: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(d, axis=-1)`` of 2-vectors: ``sqrt(add.reduce(d * d, -1))``, which for
    two terms is their sum in either order."""
    sq = d * d
    return np.sqrt(sq[..., 0] + sq[..., 1])


def surface_vectors(
    tables: WorldTables | TableRows, xy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``ObstacleField.surface_vectors`` for agent positions ``xy`` (W, A, 2): vectors to each
    obstacle's nearest surface point (W, A, O, 2) and signed distances (W, A, O)."""
    d = tables.centres[:, None, :, :] - xy[:, :, None, :]
    n = _norm2(d)
    safe = np.maximum(n, 1e-9)
    dist = n - tables.radius[:, None, :]
    near = d * (dist / safe)[..., None]
    if tables.is_box.any():
        box = tables.is_box[:, None, :]
        half = tables.half[:, None, :, :]
        q = np.abs(d) - half
        outside = _norm2(np.maximum(q, 0.0))
        inside = np.minimum(q.max(axis=-1), 0.0)
        dist = np.where(box, outside + inside, dist)
        near = np.where(box[..., None], d + np.clip(-d, -half, half), near)
    return near, dist


def take_snapshot(tables: WorldTables | TableRows, states: tuple, leaders: list[int]) -> Snapshot:
    """The snapshot of the worlds of ``tables`` (all, or some rows) from the states read after
    the step; the moving obstacles' centres and velocities are already at the step's time."""
    pos, quat, vel, ang, collided = states
    nd = tables.n_drones
    near, dist = surface_vectors(tables, pos[..., :2])
    rel = pos[..., :2] - tables.goals[..., :2]
    goal_dist = np.sqrt(np.einsum("wij,wij->wi", rel, rel))
    ar = tables.arena[:, None, :]
    x, y, z = pos[..., 0], pos[..., 1], pos[..., 2]
    inside = (ar[..., 0] <= x) & (x <= ar[..., 1]) & (ar[..., 2] <= y) & (y <= ar[..., 3])
    out = ~inside | (z > ar[..., 4])
    avoid = tables.must_avoid
    if dist.shape[-1]:
        min_clear = np.where(avoid, dist, np.inf).min(axis=-1)
    else:
        min_clear = np.full(pos.shape[:2], np.inf)
    link = np.full(pos.shape[:2], np.nan)
    lead = np.array(leaders, np.intp)
    rov = pos[:, nd:]
    link[:, nd:] = ex.hypot(rov[..., 0] - pos[:, lead, 0], rov[..., 1] - pos[:, lead, 1])
    yaw = ex.yaw_of(quat)
    return Snapshot(
        pos=pos,
        quat=quat,
        vel=vel,
        ang=ang,
        yaw=yaw,
        rover_cs=ex.cos_sin(yaw[:, nd:]),
        near=near,
        dist=dist,
        must_avoid=avoid,
        collided=collided,
        goal_dist=goal_dist,
        at_goal=goal_dist < tables.goal_tol[:, None],
        out_of_arena=out,
        min_clearance=min_clear,
        link_length=link,
    )
