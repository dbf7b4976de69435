"""Path post-processing: collinear pruning, line-of-sight shortcutting on a grid, and polyline
geometry (arc length, projection, point at arc length) for the tracker."""

from __future__ import annotations

import math

import numpy as np

from agents.cbs.grid import OccupancyGrid


def line_of_sight(
    grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, step_frac: float = 0.25
) -> bool:
    """``True`` if every point of segment ``a -> b`` (sampled every ``step_frac`` cells) lies in
    a free cell of ``grid``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(2, math.ceil(float(np.linalg.norm(b[:2] - a[:2])) / (grid.resolution * step_frac)) + 1)
    f = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + f * (b - a)
    ij = np.floor((pts[:, :2] - np.asarray(grid.origin)) / grid.resolution).astype(int)
    nx, ny = grid.shape[:2]
    if (ij < 0).any() or (ij[:, 0] >= nx).any() or (ij[:, 1] >= ny).any():
        return False
    if grid.ndim == 2:
        return not grid.occupied[ij[:, 0], ij[:, 1]].any()
    levels = np.asarray(grid.z_levels)
    iz = np.argmin(np.abs(pts[:, 2:3] - levels[None, :]), axis=1)
    return not grid.occupied[ij[:, 0], ij[:, 1], iz].any()


def dedupe(points: list[tuple[float, ...]]) -> list[np.ndarray]:
    """Drop repeated consecutive points (waits) and interior points on straight runs."""
    pts = [np.asarray(points[0], float)]
    for p in points[1:]:
        q = np.asarray(p, float)
        if not np.allclose(q, pts[-1]):
            pts.append(q)
    out = [pts[0]]
    for k in range(1, len(pts) - 1):
        d1, d2 = pts[k] - out[-1], pts[k + 1] - pts[k]
        cross = (
            np.linalg.norm(np.cross(d1, d2)) if len(d1) == 3 else abs(d1[0] * d2[1] - d1[1] * d2[0])
        )
        if cross > 1e-9 or float(np.dot(d1, d2)) < 0:
            out.append(pts[k])
    if len(pts) > 1:
        out.append(pts[-1])
    return out


def shortcut(grid: OccupancyGrid, points: list[tuple[float, ...]]) -> list[np.ndarray]:
    """Greedy line-of-sight shortcutting: from each kept waypoint jump to the farthest later
    waypoint visible on ``grid``. Consecutive waypoints are always kept connected."""
    pts = dedupe(points)
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not line_of_sight(grid, pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return out


def path_length(points: list[np.ndarray] | np.ndarray) -> float:
    """Total length of a polyline (m)."""
    p = np.asarray(points, float)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


class Polyline:
    """A polyline with arc-length queries."""

    def __init__(self, points: list[np.ndarray] | np.ndarray):
        self.points = np.asarray(points, float)
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1) if len(self.points) > 1 else []
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.cum[-1])

    def at(self, s: float) -> np.ndarray:
        """Point at arc length ``s`` (clamped to the ends)."""
        if len(self.points) == 1 or s <= 0.0:
            return self.points[0].copy()
        if s >= self.length:
            return self.points[-1].copy()
        k = int(np.searchsorted(self.cum, s, side="right")) - 1
        seg = self.cum[k + 1] - self.cum[k]
        f = (s - self.cum[k]) / seg if seg > 0 else 0.0
        return self.points[k] + f * (self.points[k + 1] - self.points[k])

    def project(self, p: np.ndarray, s_min: float = 0.0, window: float = math.inf) -> float:
        """Arc length of the point of the polyline nearest to ``p`` among arc lengths in
        ``[s_min, s_min + window]`` (m)."""
        if len(self.points) == 1:
            return 0.0
        p = np.asarray(p, float)[: self.points.shape[1]]
        a, b = self.points[:-1], self.points[1:]
        ab = b - a
        den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
        f = np.clip(np.einsum("ij,ij->i", p - a, ab) / den, 0.0, 1.0)
        s = self.cum[:-1] + f * np.sqrt(den)
        s = np.clip(s, s_min, s_min + window)
        pts = np.array([self.at(v) for v in s])
        d = np.linalg.norm(pts - p, axis=1)
        return float(s[int(np.argmin(d))])
