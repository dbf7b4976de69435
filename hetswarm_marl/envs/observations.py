"""Observation builders: a StepContext -> one flat float32 vector per agent, by named layout.

Each builder writes straight into a fresh vector through the layout's named slices (this runs
on every env step), then clips it into the declared bounds.
"""

from __future__ import annotations

import math

import numpy as np

from hetswarm_marl.envs.context import StepContext
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES, ObsLayout

_NF = len(OBSTACLE_FEATURES)


class ObstacleTable:
    """Per-scenario constant obstacle columns, gathered once per reset."""

    def __init__(self, is_low: np.ndarray, bounding_radius: np.ndarray, pad_dist: float, k: int):
        self.is_low = is_low.astype(np.float32)
        self.radius = bounding_radius.astype(np.float32)
        self.tall_idx = np.flatnonzero(~is_low)
        self.all_idx = np.arange(is_low.size)
        self.k = k
        self.pad = np.zeros((k, _NF), np.float32)
        self.pad[:, 2] = pad_dist

    def rows(self, ctx: StepContext, i: int, idx: np.ndarray) -> np.ndarray:
        """The ``k`` nearest obstacles among ``idx`` for agent ``i``: (k, 8), padded."""
        rows = self.pad.copy()
        if idx.size:
            sel = idx[np.argsort(ctx.dist[i, idx], kind="stable")[: self.k]]
            n = sel.size
            rows[:n, 0:2] = ctx.near[i, sel]
            rows[:n, 2] = ctx.dist[i, sel]
            rows[:n, 3:5] = ctx.obstacle_vel[sel]
            rows[:n, 5] = self.radius[sel]
            rows[:n, 6] = self.is_low[sel]
            rows[:n, 7] = 1.0
        return rows


def mate_rows(ctx: StepContext, i: int, mates: list[int], n_rows: int, dims: int) -> np.ndarray:
    """Other agents of the same kind, nearest first: (n_rows, 2*dims + 1) [d..., v..., valid]."""
    rows = np.zeros((n_rows, 2 * dims + 1), np.float32)
    if mates:
        rel = ctx.pos[mates, :dims] - ctx.pos[i, :dims]
        order = np.argsort(np.einsum("ij,ij->i", rel, rel), kind="stable")[:n_rows]
        m = np.asarray(mates)[order]
        n = m.size
        rows[:n, :dims] = rel[order]
        rows[:n, dims : 2 * dims] = ctx.vel[m, :dims]
        rows[:n, -1] = 1.0
    return rows


def drone_obs(
    layout: ObsLayout,
    ctx: StepContext,
    i: int,
    goal: np.ndarray,
    obstacles: np.ndarray,
    mates: np.ndarray,
    time_left: float,
) -> np.ndarray:
    s = layout.slices
    out = np.empty(layout.size, np.float32)
    out[s["position"]] = ctx.pos[i]
    out[s["velocity"]] = ctx.vel[i]
    out[s["goal_rel"]] = goal - ctx.pos[i]
    out[s["obstacles"]] = obstacles.ravel()
    out[s["teammates"]] = mates.ravel()
    out[s["time_left_frac"]] = time_left
    return np.clip(out, layout.space.low, layout.space.high, out=out)


def rover_obs(
    layout: ObsLayout,
    ctx: StepContext,
    i: int,
    leader: int,
    goal: np.ndarray,
    obstacles: np.ndarray,
    mates: np.ndarray,
    time_left: float,
) -> np.ndarray:
    s = layout.slices
    yaw = float(ctx.yaw[i])
    c, sn = math.cos(yaw), math.sin(yaw)
    pos, vel = ctx.pos[i], ctx.vel[i]
    out = np.empty(layout.size, np.float32)
    out[s["position"]] = pos[:2]
    out[s["heading"]] = (c, sn)
    out[s["velocity"]] = vel[:2]
    out[s["speed"]] = vel[0] * c + vel[1] * sn
    out[s["yaw_rate"]] = ctx.yaw_rate[i]
    out[s["goal_rel"]] = goal[:2] - pos[:2]
    out[s["leader_rel"]] = ctx.pos[leader] - pos
    out[s["leader_vel"]] = ctx.vel[leader]
    out[s["obstacles"]] = obstacles.ravel()
    out[s["teammates"]] = mates.ravel()
    out[s["time_left_frac"]] = time_left
    return np.clip(out, layout.space.low, layout.space.high, out=out)
