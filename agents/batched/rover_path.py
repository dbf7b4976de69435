"""RowPaths: ``agents.expert.path.LeaderPath`` for many rows at once (one recorded path per row).

Per row the same breadcrumbs, arc lengths and lookups as ``LeaderPath`` (bit for bit): padded
(B, capacity) arrays of breadcrumbs (arc lengths padded with +inf, so ``bisect_right`` is a
count of entries <= the query), the leader's latest position per row. ``math.hypot`` goes
element by element (``hetswarm_marl.envs.vector.exact``). ``project`` ranks the segments of a
row's window with ``x * x`` where ``LeaderPath`` writes ``x ** 2`` (libm ``pow``, which may
differ in the last bit): a row whose best two segments are within a relative 1e-12 of each
other is re-ranked exactly with ``**``.

Every method takes ``g``: the (n,) int array of the rows concerned, in order.
"""

from __future__ import annotations

import math

import numpy as np

from hetswarm_marl.envs.vector import exact as ex

_TIE = 1e-12
"""Relative gap under which two segments' squared distances are re-ranked exactly."""


class RowPaths:
    """One ``LeaderPath`` (breadcrumb ``spacing`` m) per row of a batch of ``batch_size``."""

    def __init__(self, batch_size: int, spacing: float = 0.05, capacity: int = 256):
        if spacing <= 0:
            raise ValueError("RowPaths spacing must be positive")
        self.spacing = spacing
        self.x = np.zeros((batch_size, capacity))
        self.y = np.zeros((batch_size, capacity))
        self.s = np.full((batch_size, capacity), np.inf)
        self.n = np.zeros(batch_size, np.int64)
        self.tip_x = np.zeros(batch_size)
        self.tip_y = np.zeros(batch_size)

    def reset(self, g: np.ndarray) -> None:
        self.x[g], self.y[g], self.s[g] = 0.0, 0.0, np.inf
        self.n[g], self.tip_x[g], self.tip_y[g] = 0, 0.0, 0.0

    def _grow(self, need: int) -> None:
        cap = self.x.shape[1]
        if need <= cap:
            return
        new = max(need, 2 * cap)
        pad = ((0, 0), (0, new - cap))
        self.x = np.pad(self.x, pad)
        self.y = np.pad(self.y, pad)
        self.s = np.pad(self.s, pad, constant_values=np.inf)

    def add(self, g: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
        """``LeaderPath.add`` per row: a breadcrumb once ``spacing`` from the last."""
        n = self.n[g]
        last = np.maximum(n - 1, 0)
        d = ex.hypot(x - self.x[g, last], y - self.y[g, last])
        empty = n == 0
        app = empty | (d >= self.spacing)
        self.tip_x[g], self.tip_y[g] = x, y
        if not app.any():
            return
        self._grow(int(n.max()) + 1)
        rows, at = g[app], n[app]
        self.x[rows, at], self.y[rows, at] = x[app], y[app]
        self.s[rows, at] = np.where(empty[app], 0.0, self.s[rows, last[app]] + d[app])
        self.n[rows] += 1

    def length(self, g: np.ndarray) -> np.ndarray:
        """Arc length to the leader's latest position (rows with a breadcrumb)."""
        last = self.n[g] - 1
        dx, dy = self.tip_x[g] - self.x[g, last], self.tip_y[g] - self.y[g, last]
        return self.s[g, last] + ex.hypot(dx, dy)

    def bisect(self, g: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``bisect_right(s, v)`` per row."""
        m = int(self.n[g].max())
        return np.count_nonzero(self.s[g, :m] <= v[:, None], axis=1)

    def point(self, g: np.ndarray, s: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, ...]:
        """``LeaderPath.point`` per row: ``(x, y, ux, uy)`` at arc length ``s``; ``length``:
        ``length(g)`` (the path is unchanged since). Rows inside the path (``0 < s <`` the last
        breadcrumb: segments of at least ``spacing``) take the short way; the others (at either
        end) ``_ends``."""
        n = self.n[g]
        i = self.bisect(g, s) - 1
        odd = (i < 0) | (i >= n - 1) | (s <= 0.0)
        i = np.clip(i, 0, np.maximum(n - 2, 0))
        s0, s1 = self.s[g, i], self.s[g, i + 1]
        x0, y0 = self.x[g, i], self.y[g, i]
        dx, dy = self.x[g, i + 1] - x0, self.y[g, i + 1] - y0
        with np.errstate(divide="ignore", invalid="ignore"):
            f = (s - s0) / (s1 - s0)
            nn = ex.hypot(dx, dy)
            out = (x0 + f * dx, y0 + f * dy, dx / nn, dy / nn)
        if odd.any():
            ends = self._ends(g[odd], s[odd], length[odd])
            for arr, end in zip(out, ends, strict=True):
                arr[odd] = end
        return out

    def _ends(self, g: np.ndarray, s: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, ...]:
        """``point`` at either end of the path (or on a single breadcrumb)."""
        n = self.n[g]
        last = n - 1
        prev = np.maximum(n - 2, 0)
        nxt = np.minimum(1, last)
        sl, xl, yl = self.s[g, last], self.x[g, last], self.y[g, last]
        tx, ty = self.tip_x[g], self.tip_y[g]
        tail = s >= sl
        with np.errstate(divide="ignore", invalid="ignore"):
            seg = length - sl
            f_tail = np.where(seg < 1e-9, 1.0, ex.py_min((s - sl) / seg, 1.0))
        # the tail segment ends at the leader, or is the last breadcrumb pair when the leader
        # sits on its last breadcrumb; the head one starts at the first breadcrumb
        back = tail & (seg < 1e-9) & (n > 1)
        x0 = np.where(tail, np.where(back, self.x[g, prev], xl), self.x[g, 0])
        y0 = np.where(tail, np.where(back, self.y[g, prev], yl), self.y[g, 0])
        x1 = np.where(tail & back, xl, np.where(tail | (n < 2), tx, self.x[g, nxt]))
        y1 = np.where(tail & back, yl, np.where(tail | (n < 2), ty, self.y[g, nxt]))
        f = np.where(tail, f_tail, 0.0)
        return _point_on(x0, y0, x1, y1, f, tail & (s >= length), tx, ty)

    def project(
        self,
        g: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        s_lo: np.ndarray,
        s_hi: np.ndarray,
        length: np.ndarray,
    ) -> np.ndarray:
        """``LeaderPath.project`` per row (rows with a breadcrumb)."""
        n = self.n[g]
        lo = np.maximum(self.bisect(g, s_lo) - 1, 0)
        top = np.minimum(self.bisect(g, s_hi), n)
        width = int((top - lo).max())
        if width <= 0:
            return ex.py_min(ex.py_max(s_lo, s_lo), s_hi)
        j = lo[:, None] + np.arange(width)
        live = j < top[:, None]
        j0 = np.minimum(j, (n - 1)[:, None])
        j1 = np.minimum(j + 1, (n - 1)[:, None])
        gg = g[:, None]
        x0, y0, s0 = self.x[gg, j0], self.y[gg, j0], self.s[gg, j0]
        inner = j + 1 < n[:, None]
        x1 = np.where(inner, self.x[gg, j1], self.tip_x[g][:, None])
        y1 = np.where(inner, self.y[gg, j1], self.tip_y[g][:, None])
        s1 = np.where(inner, self.s[gg, j1], length[:, None])
        exx, eyy = x1 - x0, y1 - y0
        ee = exx * exx + eyy * eyy
        xc, yc = x[:, None], y[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = ((xc - x0) * exx + (yc - y0) * eyy) / ee
        f = np.where(ee < 1e-12, 0.0, ex.py_min(ex.py_max(q, 0.0), 1.0))
        dx, dy = x0 + f * exx - xc, y0 + f * eyy - yc
        d = np.where(live, dx * dx + dy * dy, np.inf)
        k = np.argmin(d, axis=1)
        r = np.arange(len(g))
        dmin = d[r, k]
        near = np.count_nonzero(d <= dmin[:, None] * (1.0 + _TIE), axis=1)
        ties = (near > 1) & np.isfinite(dmin)
        for row in np.flatnonzero(ties):
            k[row] = _exact_argmin(dx[row], dy[row], int(top[row] - lo[row]))
        best = s0[r, k] + f[r, k] * (s1[r, k] - s0[r, k])
        best = np.where(live.any(axis=1), best, s_lo)
        return ex.py_min(ex.py_max(best, s_lo), s_hi)


def _exact_argmin(dx: np.ndarray, dy: np.ndarray, count: int) -> int:
    """First index of the least ``dx ** 2 + dy ** 2`` over the first ``count`` entries, with
    Python's ``**`` (as ``LeaderPath.project``)."""
    best, best_d = 0, math.inf
    for i, (a, b) in enumerate(zip(dx[:count].tolist(), dy[:count].tolist(), strict=True)):
        d = a**2 + b**2
        if d < best_d:
            best, best_d = i, d
    return best


def _point_on(x0, y0, x1, y1, f, at_tip, tx, ty) -> tuple[np.ndarray, ...]:
    """The end of ``LeaderPath.point``: position and unit direction on a segment."""
    dx, dy = x1 - x0, y1 - y0
    nn = ex.hypot(dx, dy)
    flat = nn < 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        ux, uy = np.where(flat, 0.0, dx / nn), np.where(flat, 0.0, dy / nn)
    px = np.where(flat, x0, np.where(at_tip, tx, x0 + f * dx))
    py = np.where(flat, y0, np.where(at_tip, ty, y0 + f * dy))
    return px, py, ux, uy
