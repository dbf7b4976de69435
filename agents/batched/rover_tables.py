"""Obstacle tables of the rover expert over rows: what ``read_obstacles`` and the rover's mates
give, as (B, K) arrays, plus the conservative filters that pick the few (row, entry) pairs
the scalar loops would act on.

``read_table`` reproduces ``agents.expert.follower.read_obstacles`` (entries nearest first, the
first invalid or too far one ends the table, far static ones skipped, centres from the surface
point) bit for bit; ``mates_table`` the other rovers of ``ExpertRoverPolicy._with_mates``. A
``Table`` row turns into the scalar ``Obstacle`` objects (``objects``) only for the rows that go
through the scalar code. The filters (``*_candidates``) may let through entries the scalar
test rejects (they are re-tested exactly) but never drop one it accepts: they bound the
``math.hypot`` distance from ``numpy.sqrt`` with a margin far above their one-ulp difference.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.expert.follower import Obstacle
from hetswarm_marl.envs.vector import exact as ex

_SLACK = 1e-9
"""Margin (m) of the filters: far above the rounding differences they cover."""


@dataclass
class Table:
    """Obstacle entries of ``n`` rows: (n, K) arrays; ``on``: the entries present."""

    cx: np.ndarray
    cy: np.ndarray
    r: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    low: np.ndarray
    on: np.ndarray
    _rows: tuple[list, list] | None = field(default=None, repr=False)

    def objects(self, k: int) -> list[Obstacle]:
        """Row ``k``'s present entries as ``Obstacle`` objects, in order."""
        if self._rows is None:  # one conversion per table, for the rows that need objects
            fields = (self.cx, self.cy, self.r, self.vx, self.vy, self.low)
            self._rows = (np.stack(fields, axis=-1).tolist(), self.on.tolist())
        entries, on = self._rows[0][k], self._rows[1][k]
        return [
            Obstacle(cx, cy, r, vx, vy, low >= 0.5)
            for (cx, cy, r, vx, vy, low), o in zip(entries, on, strict=True)
            if o
        ]

    def moving(self, threshold: float) -> np.ndarray:
        """``abs(vx) + abs(vy) > threshold`` per entry (``follower._moving``)."""
        return np.abs(self.vx) + np.abs(self.vy) > threshold

    def join(self, other: Table) -> Table:
        """This table's entries followed by ``other``'s."""
        pairs = zip(self.fields(), other.fields(), strict=True)
        return Table(*(np.concatenate((a, b), axis=1) for a, b in pairs))

    def fields(self) -> tuple[np.ndarray, ...]:
        return self.cx, self.cy, self.r, self.vx, self.vy, self.low, self.on


def read_table(
    vals: np.ndarray,
    start: int,
    count: int,
    cols: Any,
    px: np.ndarray,
    py: np.ndarray,
    static_range: float,
    moving_range: float,
) -> Table:
    """``read_obstacles`` over rows (``vals``: (n, obs_dim) float64)."""
    t = vals[:, start : start + cols.stride * count].reshape(len(vals), count, cols.stride)
    dist, vx, vy, r = (t[..., cols[name]] for name in ("dist", "vx", "vy", "radius"))
    alive = np.logical_and.accumulate((t[..., cols["valid"]] >= 0.5) & ~(dist > moving_range), 1)
    on = alive & ~((dist > static_range) & (np.abs(vx) + np.abs(vy) < 1e-3))
    nx, ny = t[..., cols["near_dx"]], t[..., cols["near_dy"]]
    norm = np.ones_like(dist)
    norm[on] = ex.hypot(nx[on], ny[on])
    flat = norm < 1e-9
    ahead = dist >= 0.0
    reach = np.where(ahead, dist + r, r + dist)
    sign = np.where(ahead, 1.0, -1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        cx = np.where(flat, px[:, None], px[:, None] + sign * nx / norm * reach)
        cy = np.where(flat, py[:, None], py[:, None] + sign * ny / norm * reach)
    return Table(cx, cy, r, vx, vy, t[..., cols["is_low"]] >= 0.5, on)


def mates_table(
    vals: np.ndarray,
    start: int,
    count: int,
    cols: Any,
    px: np.ndarray,
    py: np.ndarray,
    radius: float,
    reach: float,
) -> Table:
    """The other rovers as obstacles of ``radius`` (``_with_mates``): present when valid and
    nearer than ``reach``, in rows whose first teammate entry is valid."""
    t = vals[:, start : start + cols.stride * count].reshape(len(vals), count, cols.stride)
    dx, dy = t[..., cols["dx"]], t[..., cols["dy"]]
    valid = t[..., cols["valid"]] >= 0.5
    on = valid & valid[:, :1] & (dx * dx + dy * dy < reach * reach)
    return Table(
        px[:, None] + dx,
        py[:, None] + dy,
        np.full_like(dx, radius),
        t[..., cols["vx"]],
        t[..., cols["vy"]],
        np.zeros_like(on),
        on,
    )


def _distance_floor(tab: Table, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """A lower bound (m) of each entry's ``math.hypot`` centre distance from the rover."""
    dx, dy = tab.cx - px[:, None], tab.cy - py[:, None]
    return np.sqrt(dx * dx + dy * dy) * (1.0 - 1e-12) - _SLACK


def link_candidates(
    tab: Table, p: Any, px: np.ndarray, py: np.ndarray, vx: np.ndarray, vy: np.ndarray
) -> np.ndarray:
    """(n,) rows (without links) where an entry may come within the link radius
    (``ObstacleLinks._reach`` < ``enter_radius``, eligible kinds only)."""
    moving = tab.moving(p.moving_speed)
    eligible = tab.on & (tab.low | p.tall | (p.moving_tall & moving))
    reach = _distance_floor(tab, px, py)
    if p.react_time > 0.0:
        closing = np.abs(tab.vx - vx[:, None]) + np.abs(tab.vy - vy[:, None])
        reach = reach - np.where(moving, closing * p.react_time, 0.0)
    return (eligible & (reach < p.enter_radius)).any(axis=1)


def brake_candidates(
    tab: Table,
    p: Any,
    px: np.ndarray,
    py: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    v: np.ndarray,
) -> np.ndarray:
    """(n, K) entries ``avoidance.brake`` may slow the rover for (static, ahead in the
    direction of travel, in the corridor, near enough for the allowed speed to bind)."""
    dx, dy = tab.cx - px[:, None], tab.cy - py[:, None]
    cc, ss = c[:, None], s[:, None]
    sign = np.where(v > 0.0, 1.0, -1.0)[:, None]
    ahead = (cc * dx + ss * dy) * sign > 0.0
    inline = ~(np.abs(cc * dy - ss * dx) > tab.r + p.corridor)
    near = _distance_floor(tab, px, py) < (
        tab.r + p.stop_distance + np.abs(v)[:, None] * 1.01 / p.gain + _SLACK
    )
    return tab.on & ~tab.moving(p.moving_speed) & ahead & inline & near


def guard_candidates(tab: Table, p: Any, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """(n, K) static entries within ``turn_clearance`` of the rover (``turn_guard``)."""
    near = _distance_floor(tab, px, py) - tab.r < p.turn_clearance + _SLACK
    return tab.on & ~tab.moving(p.moving_speed) & near


def relevant_moving(tab: Table, p: Any, vmax: float, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """(n, K) moving entries ``MovingObstacleCheck._relevant`` keeps (the same float
    operations: squared distances, no square root)."""
    sp = np.abs(tab.vx) + np.abs(tab.vy)
    moving = sp > p.moving_speed
    reach = np.where(
        moving,
        (vmax + sp) * p.horizon_s + tab.r + p.clearance,
        vmax * p.static_horizon_s + tab.r + p.static_clearance,
    )
    dx, dy = tab.cx - px[:, None], tab.cy - py[:, None]
    return tab.on & moving & (dx * dx + dy * dy < reach * reach)


def nominal_clear(
    tab: Table,
    movers: np.ndarray,
    p: Any,
    times: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
) -> np.ndarray:
    """(n,) rows whose nominal command ``(v, w)`` surely keeps clear of the ``movers`` (the
    moving-obstacle check's first test passes: ``margin(..., moving_only=True) >= 0``). The
    arcs and distances come from numpy (not bit-exact), with a margin: a row it cannot clear
    goes through the scalar check."""
    wc, tt = w[:, None], times[None, :]
    straight = np.abs(wc) < 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        k = v[:, None] / wc
        bx = np.where(straight, v[:, None] * tt, k * np.sin(wc * tt))
        by = np.where(straight, 0.0, k * (1.0 - np.cos(wc * tt)))
    # (n, K, samples): the rover relative to each obstacle at each sample
    rx, ry = (px[:, None] - tab.cx)[..., None], (py[:, None] - tab.cy)[..., None]
    cc, ss = c[:, None, None], s[:, None, None]
    bx, by = bx[:, None, :], by[:, None, :]
    dx = rx + cc * bx - ss * by - tab.vx[..., None] * tt
    dy = ry + ss * bx + cc * by - tab.vy[..., None] * tt
    ax = np.concatenate((rx, dx[..., :-1]), axis=-1)
    ay = np.concatenate((ry, dy[..., :-1]), axis=-1)
    exx, eyy = dx - ax, dy - ay
    ee = exx * exx + eyy * eyy
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(ee > 1e-12, -(ax * exx + ay * eyy) / ee, 0.0)
    f = np.clip(f, 0.0, 1.0)
    qx, qy = ax + f * exx, ay + f * eyy
    dist = np.sqrt(qx * qx + qy * qy)
    d0 = np.sqrt(rx * rx + ry * ry)
    need = (tab.r + p.clearance)[..., None]
    slack = 1e-7
    unsafe = (dist < need + slack) & (dist < d0 - 0.01 + slack)
    return ~(unsafe.any(axis=-1) & movers).any(axis=1)
