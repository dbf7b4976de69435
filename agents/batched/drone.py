"""BatchedDronePolicy: ``ExpertDronePolicy`` (APF, paper eq. 1) over a batch of observations.

Each row of a (B, obs_dim) batch is its own episode (one world of a vector env): the stall
escape keeps per-row state arrays, and ``episode_start`` (B,) resets the rows that begin a new
episode. Row ``i`` of ``predict`` equals what an ``ExpertDronePolicy`` fed row ``i``'s
observations alone returns, bit for bit (``tests/vector/test_batched_expert.py``): the same
float64 operations in the same order, numpy over rows; the few ``math.hypot`` calls go element
by element (``hetswarm_marl.envs.vector.exact``), and only for the entries that exert a force.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.batched.rows import (
    checked_batch,
    checked_batch_size,
    checked_reset_rows,
    checked_rows,
)
from agents.expert.apf import APFParams
from agents.expert.columns import DRONE_MATE_COLUMNS, OBSTACLE_COLUMNS, TableColumns
from agents.expert.expert import ExpertDronePolicy
from hetswarm_marl.envs.vector import exact as ex


class BatchedDronePolicy:
    """The drone expert for ``batch_size`` rows at once (see the module docstring)."""

    def __init__(
        self,
        layout: Any,
        batch_size: int,
        params: APFParams | None = None,
        max_speed_xy: float = 1.0,
        max_speed_z: float = 0.5,
        dt: float = 1.0 / 48.0,
    ):
        batch_size = checked_batch_size(batch_size)
        self.params = params or APFParams()
        self.size = layout.size
        self.batch_size = batch_size
        s = layout.slices
        self._goal = s["goal_rel"].start
        self._obs = (s["obstacles"].start, s["obstacles"].stop, layout.shapes["obstacles"])
        self._mates = (s["teammates"].start, s["teammates"].stop, layout.shapes["teammates"])
        self._ocols = TableColumns.of(layout, "obstacles", OBSTACLE_COLUMNS)
        self._mcols = TableColumns.of(layout, "teammates", DRONE_MATE_COLUMNS)
        self._vmax_xy, self._vmax_z, self._dt = max_speed_xy, max_speed_z, dt
        self.reset()

    @classmethod
    def like(cls, expert: ExpertDronePolicy, layout: Any, batch_size: int) -> BatchedDronePolicy:
        """The batched twin of ``expert`` (same parameters, limits and period)."""
        return cls(layout, batch_size, expert.params, expert._vmax_xy, expert._vmax_z, expert._dt)

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Forget the escape state of ``rows`` (bool mask or indices; None: every row)."""
        if rows is None:
            n = self.batch_size
            self._state = {
                "ref_dist": np.full(n, np.inf),
                "ref_age": np.zeros(n),
                "hold": np.zeros(n),
                "side": np.zeros(n),
            }
            return
        idx = checked_reset_rows(rows, self.batch_size)
        for name, value in (("ref_dist", np.inf), ("ref_age", 0.0), ("hold", 0.0), ("side", 0.0)):
            self._state[name][idx] = value

    @property
    def escaping(self) -> np.ndarray:
        """(B,) bool: rows whose stall escape is engaged."""
        return self._state["hold"] > 0.0

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """Actions (B, 3) float32 for observations (B, obs_dim); ``episode_start`` (B,) bool
        resets those rows first. ``rows``: an index array; then ``observation`` holds those
        rows only (the others keep their state untouched)."""
        picked = checked_rows(rows, self.batch_size)
        rows = None if picked is None else np.array(picked, np.int64)
        n = self.batch_size if rows is None else len(rows)
        obs, starts = checked_batch(observation, self.size, n, episode_start)
        if starts.any():
            self.reset(starts if rows is None else rows[starts])
        if rows is None:
            return self._act(obs.astype(np.float64), self._state).astype(np.float32), state
        part = {k: v[rows] for k, v in self._state.items()}
        out = self._act(obs.astype(np.float64), part).astype(np.float32)
        for k, v in part.items():
            self._state[k][rows] = v
        return out, state

    # ------------------------------------------------------------------ APF
    def _act(self, vals: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        if not len(vals):  # no rows asked for
            return np.zeros((0, 3))
        p, g = self.params, self._goal
        gx, gy, gz = vals[:, g], vals[:, g + 1], vals[:, g + 2]
        dg = ex.hypot(gx, gy)
        ax, ay = _attraction(gx, gy, dg, p)
        rx, ry = self._obstacle_repulsion(vals, p)
        mx, my = self._mate_repulsion(vals, p)
        rx, ry = rx + mx, ry + my
        fx, fy = ax + rx, ay + ry
        if p.escape:
            tx, ty = _escape(st, p, self._dt, dg, rx, ry, ax, ay)
            fx, fy = fx + tx, fy + ty
        n = ex.hypot(fx, fy)
        over = n > p.force_clip
        if over.any():
            s = p.force_clip / n[over]
            fx[over], fy[over] = fx[over] * s, fy[over] * s
        gain = p.cruise_speed / p.k_att
        out = np.empty((vals.shape[0], 3))
        np.multiply(fx, gain, out=out[:, 0])
        np.multiply(fy, gain, out=out[:, 1])
        climb = gz > p.climb_first_m
        if climb.any():
            out[climb, :2] = 0.0
        out[:, :2] /= self._vmax_xy
        np.multiply(gz, p.kz, out=out[:, 2])
        out[:, 2] /= self._vmax_z
        return np.maximum(np.minimum(out, 1.0, out=out), -1.0, out=out)

    def _obstacle_repulsion(self, vals: np.ndarray, p: APFParams) -> tuple[np.ndarray, ...]:
        """``apf.obstacle_repulsion``: entries nearest first, the first invalid one ends it;
        only entries within ``d_safe`` (the others exert no force) are worked out."""
        start, stop, shape = self._obs
        c = self._ocols
        table = vals[:, start:stop].reshape(-1, shape[0], c.stride)
        dist = table[..., c["dist"]]
        near = dist <= p.d_safe
        if not near.any():
            return np.zeros(len(vals)), np.zeros(len(vals))
        live = np.logical_and.accumulate(table[..., c["valid"]] >= 0.5, axis=1) & near
        rows, cols = np.nonzero(live)
        d = dist[rows, cols]
        mag = _magnitude(d, p)
        mag = np.where(d < 0.0, -mag, mag)
        nx, ny = table[rows, cols, c["near_dx"]], table[rows, cols, c["near_dy"]]
        return _accumulate(len(vals), rows, cols, mag, nx, ny)

    def _mate_repulsion(self, vals: np.ndarray, p: APFParams) -> tuple[np.ndarray, ...]:
        """``apf.mate_repulsion``: other drones as spheres of ``mate_radius``."""
        start, stop, shape = self._mates
        c = self._mcols
        table = vals[:, start:stop].reshape(-1, shape[0], c.stride)
        valid = table[..., c["valid"]] >= 0.5
        if not valid.any():  # no teammate (a lone drone's row is padding)
            return np.zeros(len(vals)), np.zeros(len(vals))
        dx, dy, dz = table[..., c["dx"]], table[..., c["dy"]], table[..., c["dz"]]
        r = np.sqrt((dx * dx + dy * dy) + dz * dz)
        mag = _magnitude(r - p.mate_radius, p)
        rows, cols = np.nonzero(valid)
        return _accumulate(len(vals), rows, cols, mag[rows, cols], dx[rows, cols], dy[rows, cols])


def _escape(st: dict, p: APFParams, dt: float, dg, rx, ry, ax, ay) -> tuple[np.ndarray, ...]:
    """``apf.StallEscape.update`` with one state per row (``st``'s arrays, updated in place)."""
    ref_dist, ref_age, hold, side = st["ref_dist"], st["ref_age"], st["hold"], st["side"]
    progress = dg < ref_dist - p.stall_progress_m
    np.copyto(ref_dist, dg, where=progress)
    ref_age += dt
    np.copyto(ref_age, 0.0, where=progress)
    tx, ty = np.zeros(len(dg)), np.zeros(len(dg))
    idle = hold <= 0.0
    due = idle & (ref_age >= p.stall_window_s)
    if idle.all() and not due.any():  # no row engages or holds: no force, no hypot
        return tx, ty
    rn = ex.hypot(rx, ry)
    engage = due & (rn > 1e-6)
    if engage.any():
        cross = rx[engage] * ay[engage] - ry[engage] * ax[engage]
        side[engage] = np.where(cross >= 0.0, 1.0, -1.0)
        hold[engage] = p.escape_hold_s
        ref_dist[engage] = dg[engage]
        ref_age[engage] = 0.0
    held = hold > 0.0
    if not held.any():
        return tx, ty
    hold[held] -= dt
    on = held & (rn >= 1e-6)
    s = side[on] * p.k_tan / rn[on]
    tx[on], ty[on] = -ry[on] * s, rx[on] * s
    return tx, ty


def _attraction(gx, gy, dg, p: APFParams) -> tuple[np.ndarray, np.ndarray]:
    """``apf.attraction`` for goal offsets with planar distances ``dg``."""
    nearest = dg.min()
    if nearest >= 1e-9 and nearest >= p.goal_slow_radius:  # every row: the plain pull
        scale = p.k_att / dg
        return gx * scale, gy * scale
    ok = dg >= 1e-9
    safe = np.where(ok, dg, 1.0)
    scale = p.k_att / safe
    scale = np.where(safe < p.goal_slow_radius, scale * (safe / p.goal_slow_radius), scale)
    return np.where(ok, gx * scale, 0.0), np.where(ok, gy * scale, 0.0)


def _magnitude(d: np.ndarray, p: APFParams) -> np.ndarray:
    """``apf.repulsion_magnitude`` elementwise."""
    floor = np.where(d > p.d_min, d, p.d_min)
    return np.where(d > p.d_safe, 0.0, p.k_rep * (1.0 / floor - 1.0 / p.d_safe))


def _accumulate(b, rows, cols, mag, nx, ny) -> tuple[np.ndarray, np.ndarray]:
    """``f -= mag * n / |n|`` over the table entries ``(rows, cols)`` (row-major, as
    ``np.nonzero`` gives them) in column order, skipping those of zero ``mag`` or degenerate
    direction ``(nx, ny)`` (``math.hypot`` per entry); ``b`` rows."""
    fx, fy = np.zeros(b), np.zeros(b)
    keep = mag != 0.0
    if not keep.any():
        return fx, fy
    rows, cols, mag, nx, ny = rows[keep], cols[keep], mag[keep], nx[keep], ny[keep]
    n = ex.hypot(nx, ny)
    keep = n >= 1e-9
    rows, cols, n, mag, nx, ny = rows[keep], cols[keep], n[keep], mag[keep], nx[keep], ny[keep]
    if not rows.size:
        return fx, fy
    width = int(cols.max()) + 1
    tx = np.zeros((b, width))
    ty = np.zeros((b, width))
    tx[rows, cols] = mag * nx / n
    ty[rows, cols] = mag * ny / n
    for k in range(width):
        fx = fx - tx[:, k]
        fy = fy - ty[:, k]
    return fx, fy
