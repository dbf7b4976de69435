"""The search graph of an occupancy grid: flat cell indices, moves with metric costs.

The grid is padded with one ring of occupied cells, so the hot loop needs no bounds checks.
Vertices are plain ``int`` flat indices into the padded grid. Move costs are Euclidean lengths
in metres (the air layer's vertical spacing may differ from its horizontal resolution).
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from agents.cbs.grid import OccupancyGrid

CONNECTIVITY_2D = (4, 8)
CONNECTIVITY_3D = (6, 10, 26)


class GridGraph:
    """8- or 4-connected (2D), 26-, 10- or 6-connected (3D) moves on a padded occupancy grid."""

    def __init__(
        self,
        grid: OccupancyGrid,
        connectivity_3d: int = 26,
        corner_cutting: bool = False,
        connectivity_2d: int = 8,
    ):
        if grid.ndim == 3 and connectivity_3d not in CONNECTIVITY_3D:
            raise ValueError(
                f"connectivity_3d must be one of {CONNECTIVITY_3D}, got {connectivity_3d}"
            )
        if grid.ndim == 2 and connectivity_2d not in CONNECTIVITY_2D:
            raise ValueError(
                f"connectivity_2d must be one of {CONNECTIVITY_2D}, got {connectivity_2d}"
            )
        self.grid = grid
        self.ndim = grid.ndim
        self.connectivity = connectivity_2d if grid.ndim == 2 else connectivity_3d
        padded = np.pad(grid.occupied, 1, constant_values=True)
        self.padded_shape = tuple(int(n) for n in padded.shape)
        self.size = int(padded.size)
        self.free: list[bool] = (~padded).ravel().tolist()
        self.spacing = (grid.resolution, grid.resolution) + (
            (_z_spacing(grid.z_levels),) if grid.ndim == 3 else ()
        )
        self.corner_cutting = corner_cutting
        self.moves = self._moves()
        self._adjacent: dict[int, list[tuple[int, float]]] = {}
        self._h_cache: dict[int, list[float]] = {}
        self._plane: GridGraph | None = None
        self._column: np.ndarray | None = None
        coords = np.unravel_index(np.arange(self.size), self.padded_shape)
        self._coords = [
            (c.astype(float) * s).tolist() for c, s in zip(coords, self.spacing, strict=True)
        ]

    def _moves(self) -> list[tuple[int, float, tuple[int, ...]]]:
        """``(delta, cost, deltas that must also be free)`` per move; without corner cutting a
        diagonal move needs every axis-aligned part of it free."""
        strides = [int(s) for s in np.cumprod((1, *self.padded_shape[::-1]))[:-1][::-1]]
        out = []
        for d in itertools.product((-1, 0, 1), repeat=self.ndim):
            if not any(d):
                continue
            if self.connectivity in (4, 6) and sum(map(abs, d)) > 1:
                continue
            if self.connectivity == 10 and d[2] != 0 and (d[0] or d[1]):
                continue
            delta = sum(s * k for s, k in zip(strides, d, strict=True))
            cost = math.sqrt(sum((k * s) ** 2 for k, s in zip(d, self.spacing, strict=True)))
            parts = (
                ()
                if self.corner_cutting
                else tuple(
                    s * k for s, k in zip(strides, d, strict=True) if k and sum(map(abs, d)) > 1
                )
            )
            out.append((delta, cost, parts))
        return out

    def neighbours(self, v: int) -> list[tuple[int, float]]:
        """Free vertices one move from ``v`` and the moves' costs (m); cached."""
        adj = self._adjacent.get(v)
        if adj is None:
            free = self.free
            adj = [
                (v + d, c)
                for d, c, parts in self.moves
                if free[v + d] and all(free[v + p] for p in parts)
            ]
            self._adjacent[v] = adj
        return adj

    def index(self, cell: tuple[int, ...]) -> int:
        """Flat padded index of an (unpadded) grid cell."""
        return int(np.ravel_multi_index(tuple(c + 1 for c in cell), self.padded_shape))

    def cell(self, index: int) -> tuple[int, ...]:
        """(Unpadded) grid cell of a flat padded index."""
        return tuple(int(c) - 1 for c in np.unravel_index(index, self.padded_shape))

    def position(self, index: int) -> tuple[float, ...]:
        """World coordinates of a vertex's cell centre (m)."""
        return self.grid.cell_to_world(self.cell(index))

    def metric(self, index: int) -> tuple[float, ...]:
        """Grid-frame metric coordinates (m) of a vertex, for distances and heuristics."""
        return tuple(c[index] for c in self._coords)

    def heuristic(self, goal: int) -> list[float]:
        """Admissible, consistent cost-to-go to ``goal`` (m) for every vertex (cached). 2D: the
        exact obstacle-aware distance (Dijkstra). 3D: the larger of the straight-line distance
        and the planar distance on the grid's projection (a column is free if any level is)."""
        h = self._h_cache.get(goal)
        if h is None:
            h = self.distances_to(goal) if self.ndim == 2 else self._heuristic_3d(goal)
            self._h_cache[goal] = h
        return h

    def distances_to(self, goal: int) -> list[float]:
        """Shortest-path cost (m) from every vertex to ``goal`` (``inf`` if unreachable)."""
        dist = [math.inf] * self.size
        if not self.free[goal]:
            return dist
        dist[goal] = 0.0
        heap = [(0.0, goal)]
        neighbours = self.neighbours
        while heap:
            d, v = heapq.heappop(heap)
            if d > dist[v]:
                continue
            for u, cost in neighbours(v):  # moves are symmetric
                nd = d + cost
                if nd < dist[u]:
                    dist[u] = nd
                    heapq.heappush(heap, (nd, u))
        return dist

    def _heuristic_3d(self, goal: int) -> list[float]:
        if self._plane is None:
            flat = OccupancyGrid(
                self.grid.occupied.all(axis=2),
                self.grid.origin,
                self.grid.resolution,
                self.grid.inflation,
            )
            planar = 4 if self.connectivity == 6 else 8
            self._plane = GridGraph(
                flat, corner_cutting=self.corner_cutting, connectivity_2d=planar
            )
            idx = np.unravel_index(np.arange(self.size), self.padded_shape)
            self._column = idx[0] * self.padded_shape[1] + idx[1]
        gx, gy, _ = self.cell(goal)
        planar = np.asarray(self._plane.distances_to(self._plane.index((gx, gy))))[self._column]
        coords = np.asarray(self._coords)
        straight = np.linalg.norm(coords - coords[:, goal : goal + 1], axis=0)
        return np.maximum(planar, straight).tolist()

    def reachable(self, start: int) -> np.ndarray:
        """Boolean mask (padded shape) of the vertices connected to ``start`` (numpy flood fill)."""
        free = np.asarray(self.free, bool).reshape(self.padded_shape)
        mask = np.zeros_like(free)
        mask.flat[start] = free.flat[start]
        for _ in range(self.size):
            grown = self._dilate(mask) & free
            if np.array_equal(grown, mask):
                return mask
            mask = grown
        return mask

    def _dilate(self, m: np.ndarray) -> np.ndarray:
        """One flood-fill step. Without corner cutting (or without diagonal moves), diagonal
        moves connect exactly what face-neighbour moves connect, so a cross-shaped step
        suffices."""
        if not self.corner_cutting or self.connectivity in (4, 6):
            out = m.copy()
            for ax in range(self.ndim):
                out |= _shift_or(m, ax)
            return out
        out = m.copy()
        for ax in range(2 if self.connectivity == 10 else self.ndim):
            out = _shift_or(out, ax)
        if self.connectivity == 10:
            out |= _shift_or(m, 2)
        return out


def _shift_or(m: np.ndarray, axis: int) -> np.ndarray:
    out = m.copy()
    lo = [slice(None)] * m.ndim
    hi = [slice(None)] * m.ndim
    lo[axis], hi[axis] = slice(0, -1), slice(1, None)
    out[tuple(lo)] |= m[tuple(hi)]
    out[tuple(hi)] |= m[tuple(lo)]
    return out


def _z_spacing(levels: tuple[float, ...]) -> float:
    if len(levels) < 2:
        return 1.0
    return float(levels[1] - levels[0])
