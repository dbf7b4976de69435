"""The leader's flown path as the rover records it (its observation gives the leader's position).

``LeaderPath`` keeps planar breadcrumbs at least ``spacing`` apart with their cumulative arc
length, so the rover can take a point a given distance behind the leader along its path (the
paper's rover "follows the drone's path"), the path's direction there, and move a point along
the path on its own while it is disconnected from the leader. Lookups are binary searches.
"""

from __future__ import annotations

import bisect
import math


class LeaderPath:
    """Polyline of the leader's planar positions, one breadcrumb per ``spacing`` metres."""

    def __init__(self, spacing: float = 0.05):
        if spacing <= 0:
            raise ValueError("LeaderPath spacing must be positive")
        self.spacing = spacing
        self.reset()

    def reset(self) -> None:
        self.xs: list[float] = []
        self.ys: list[float] = []
        self.s: list[float] = []
        self._tip_x = self._tip_y = 0.0

    @property
    def empty(self) -> bool:
        return not self.xs

    @property
    def length(self) -> float:
        """Arc length (m) from the first breadcrumb to the leader's latest position."""
        if not self.xs:
            return 0.0
        return self.s[-1] + math.hypot(self._tip_x - self.xs[-1], self._tip_y - self.ys[-1])

    def add(self, x: float, y: float) -> None:
        """Record the leader at ``(x, y)`` (a breadcrumb once it is ``spacing`` from the last)."""
        self._tip_x, self._tip_y = x, y
        if not self.xs:
            self.xs.append(x)
            self.ys.append(y)
            self.s.append(0.0)
            return
        d = math.hypot(x - self.xs[-1], y - self.ys[-1])
        if d >= self.spacing:
            self.xs.append(x)
            self.ys.append(y)
            self.s.append(self.s[-1] + d)

    def _segment(self, s: float) -> tuple[float, float, float, float, float]:
        """``(x0, y0, x1, y1, f)``: the segment holding arc length ``s`` (clamped to the path,
        the last segment ending at the leader) and the fraction along it."""
        xs, ys, arc = self.xs, self.ys, self.s
        if s >= arc[-1]:
            x0, y0, x1, y1 = xs[-1], ys[-1], self._tip_x, self._tip_y
            seg = self.length - arc[-1]
            f = 1.0 if seg < 1e-9 else min((s - arc[-1]) / seg, 1.0)
            if seg < 1e-9 and len(xs) > 1:  # the leader sits on its last breadcrumb
                x0, y0, x1, y1 = xs[-2], ys[-2], xs[-1], ys[-1]
            return x0, y0, x1, y1, f
        if s <= 0.0:
            if len(xs) > 1:
                return xs[0], ys[0], xs[1], ys[1], 0.0
            return xs[0], ys[0], self._tip_x, self._tip_y, 0.0
        i = bisect.bisect_right(arc, s) - 1
        f = (s - arc[i]) / (arc[i + 1] - arc[i])
        return xs[i], ys[i], xs[i + 1], ys[i + 1], f

    def point(self, s: float) -> tuple[float, float, float, float]:
        """Position and unit direction ``(x, y, ux, uy)`` at arc length ``s`` (clamped to the
        path; direction (0, 0) while the path is a single point)."""
        x0, y0, x1, y1, f = self._segment(s)
        dx, dy = x1 - x0, y1 - y0
        n = math.hypot(dx, dy)
        if n < 1e-9:
            return x0, y0, 0.0, 0.0
        if s >= self.s[-1] and s >= self.length:
            return self._tip_x, self._tip_y, dx / n, dy / n
        return x0 + f * dx, y0 + f * dy, dx / n, dy / n

    def project(self, x: float, y: float, s_lo: float, s_hi: float) -> float:
        """Arc length in ``[s_lo, s_hi]`` of the path point nearest ``(x, y)`` (the segments
        overlapping that stretch are searched)."""
        if not self.xs:
            return 0.0
        lo = max(bisect.bisect_right(self.s, s_lo) - 1, 0)
        hi = bisect.bisect_right(self.s, s_hi)
        best_s, best_d = s_lo, math.inf
        n = len(self.xs)
        for i in range(lo, min(hi, n)):
            x0, y0 = self.xs[i], self.ys[i]
            if i + 1 < n:
                x1, y1, s1 = self.xs[i + 1], self.ys[i + 1], self.s[i + 1]
            else:
                x1, y1, s1 = self._tip_x, self._tip_y, self.length
            ex, ey = x1 - x0, y1 - y0
            ee = ex * ex + ey * ey
            f = 0.0 if ee < 1e-12 else min(max(((x - x0) * ex + (y - y0) * ey) / ee, 0.0), 1.0)
            d = (x0 + f * ex - x) ** 2 + (y0 + f * ey - y) ** 2
            if d < best_d:
                best_d, best_s = d, self.s[i] + f * (s1 - self.s[i])
        return min(max(best_s, s_lo), s_hi)
