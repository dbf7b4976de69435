"""Observations of every agent in every world from a batched snapshot.

``hetswarm_marl.envs.observations`` over worlds: the K nearest obstacles per agent (a stable
sort of the masked distances, so ties and padding come out in the scalar order), teammates
nearest first, and the drone and rover vectors written through the agent's ``ObsLayout``
slices into a (W, size) float32 array, then clipped to the space's bounds.
"""

from __future__ import annotations

import numpy as np

from hetswarm_marl.envs.layout import OBSTACLE_FEATURES, ObsLayout
from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.envs.vector.snapshot import Snapshot
from hetswarm_marl.envs.vector.worlds import TableRows, WorldTables

_NF = len(OBSTACLE_FEATURES)


def obstacle_rows(
    snap: Snapshot, tables: WorldTables | TableRows, k: int, pad_dist: float
) -> np.ndarray:
    """``ObstacleTable.rows`` of every agent in every world: (W, A, k, 8) float32. Every
    (agent, obstacle) pair's row is written once, the pairs the agent does not see become
    padding rows, and a stable sort of the masked distances picks the k nearest (ties and
    padding in the scalar order)."""
    w, a, n = snap.must_avoid.shape
    pad = np.zeros(_NF, np.float32)
    pad[2] = pad_dist
    if not n:
        return np.broadcast_to(pad, (w, a, k, _NF)).copy()
    feats = np.empty((w, a, n, _NF), np.float32)
    feats[..., 0:2] = snap.near
    feats[..., 2] = snap.dist
    feats[..., 3:5] = tables.velocities[:, None]
    feats[..., 5] = tables.radius32[:, None]
    feats[..., 6] = tables.low32[:, None]
    feats[..., 7] = 1.0
    hidden = ~snap.must_avoid
    feats[hidden] = pad
    sel = np.argsort(np.where(hidden, np.inf, snap.dist), axis=-1, kind="stable")[..., :k]
    rows = np.take_along_axis(feats, sel[..., None], axis=2)
    if rows.shape[2] < k:
        rows = np.concatenate([rows, np.broadcast_to(pad, (w, a, k - n, _NF))], axis=2)
    return rows


def mate_rows(snap: Snapshot, i: int, mates: list[int], n_rows: int, dims: int) -> np.ndarray:
    """``observations.mate_rows`` in every world: (W, n_rows, 2 * dims + 1) float32."""
    w = snap.pos.shape[0]
    rows = np.zeros((w, n_rows, 2 * dims + 1), np.float32)
    if not mates:
        return rows
    m = np.asarray(mates, np.intp)
    rel = snap.pos[:, m, :dims] - snap.pos[:, i : i + 1, :dims]
    order = np.argsort(np.einsum("wij,wij->wi", rel, rel), axis=1, kind="stable")[:, :n_rows]
    n = order.shape[1]
    wi = np.arange(w)[:, None]
    rows[:, :n, :dims] = rel[wi, order]
    rows[:, :n, dims : 2 * dims] = snap.vel[wi, m[order], :dims]
    rows[:, :n, -1] = 1.0
    return rows


def drone_obs(
    layout: ObsLayout,
    snap: Snapshot,
    i: int,
    goals: np.ndarray,
    obstacles: np.ndarray,
    mates: np.ndarray,
    time_left: np.ndarray,
) -> np.ndarray:
    s = layout.slices
    pos = snap.pos[:, i]
    out = np.empty((pos.shape[0], layout.size), np.float32)
    out[:, s["position"]] = pos
    out[:, s["velocity"]] = snap.vel[:, i]
    out[:, s["goal_rel"]] = goals[:, i] - pos
    out[:, s["obstacles"]] = obstacles.reshape(pos.shape[0], -1)
    out[:, s["teammates"]] = mates.reshape(pos.shape[0], -1)
    out[:, s["time_left_frac"]] = time_left[:, None]
    return np.clip(out, layout.space.low, layout.space.high, out=out)


def rover_obs(
    layout: ObsLayout,
    snap: Snapshot,
    i: int,
    j: int,
    leader: int,
    goals: np.ndarray,
    obstacles: np.ndarray,
    mates: np.ndarray,
    time_left: np.ndarray,
) -> np.ndarray:
    """Rover ``j`` (agent index ``i``) following agent ``leader``, in every world."""
    s = layout.slices
    pos, vel = snap.pos[:, i], snap.vel[:, i]
    c, sn = snap.rover_cs[:, j, 0], snap.rover_cs[:, j, 1]
    w = pos.shape[0]
    out = np.empty((w, layout.size), np.float32)
    out[:, s["position"]] = pos[:, :2]
    out[:, s["heading"]] = snap.rover_cs[:, j]
    out[:, s["velocity"]] = vel[:, :2]
    out[:, s["speed"]] = (vel[:, 0] * c + vel[:, 1] * sn)[:, None]
    out[:, s["yaw_rate"]] = snap.ang[:, i, 2:3]
    out[:, s["goal_rel"]] = goals[:, i, :2] - pos[:, :2]
    out[:, s["leader_rel"]] = snap.pos[:, leader] - pos
    out[:, s["leader_vel"]] = snap.vel[:, leader]
    out[:, s["obstacles"]] = obstacles.reshape(w, -1)
    out[:, s["teammates"]] = mates.reshape(w, -1)
    out[:, s["time_left_frac"]] = time_left[:, None]
    return np.clip(out, layout.space.low, layout.space.high, out=out)


def time_left(tables: WorldTables | TableRows) -> np.ndarray:
    """``max(0.0, 1.0 - steps / max_steps)`` per world."""
    return ex.py_max(0.0, 1.0 - tables.steps / tables.max_steps)
