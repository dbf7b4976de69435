"""Conflicts between the agents' timed paths.

Point agents (``separation == 0``): a *vertex* conflict is two agents on the same vertex at the
same step; an *edge* conflict is two agents swapping vertices between two steps. Large agents
(``separation > 0``): two agents closer than ``separation`` (m) at the same step also conflict.
An agent stays at its goal after its path ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.cbs.graph import GridGraph


@dataclass(frozen=True)
class Conflict:
    """The first conflict of a pair of agents."""

    i: int
    """Index of the first agent."""
    j: int
    """Index of the second agent."""
    t: int
    """Time step at which the conflict happens (arrival step for an edge conflict)."""
    vi: int
    """Vertex of agent ``i`` at step ``t``."""
    vj: int
    """Vertex of agent ``j`` at step ``t``."""
    edge: bool = False
    """``True`` for a swap between steps ``t - 1`` and ``t`` (then ``vi`` is ``j``'s previous
    vertex and ``vj`` is ``i``'s previous vertex)."""
    until: int = -1
    """Large agents: last step of the run of consecutive too-close steps starting at ``t``."""
    steps: int = 1
    """How many steps of the pair's paths conflict in all (for ranking nodes)."""


def at(path: list[int], t: int) -> int:
    """Vertex of ``path`` at step ``t`` (the goal after the path ends)."""
    return path[t] if t < len(path) else path[-1]


def find_conflicts(graph: GridGraph, paths: list[list[int]], separation: float) -> list[Conflict]:
    """The earliest conflict of every conflicting pair, earliest first."""
    out = []
    pos = _positions(graph, paths) if separation > 0 else None
    for i in range(len(paths)):
        for j in range(i + 1, len(paths)):
            c = _pair_conflict(paths, i, j, pos, separation)
            if c is not None:
                out.append(c)
    out.sort(key=lambda c: c.t)
    return out


def _pair_conflict(paths, i, j, pos, separation) -> Conflict | None:
    pi, pj = paths[i], paths[j]
    close = _close_run(pos[i], pos[j], separation) if pos is not None else None
    for t in range(max(len(pi), len(pj))):
        if close is not None and t >= close[0]:
            t0, t1, n = close
            return Conflict(i, j, t0, at(pi, t0), at(pj, t0), until=t1, steps=n)
        a, b = at(pi, t), at(pj, t)
        if a == b:
            return Conflict(i, j, t, a, b)
        if t and a == at(pj, t - 1) and b == at(pi, t - 1):
            return Conflict(i, j, t, a, b, edge=True)
    return None


def _close_run(pi: np.ndarray, pj: np.ndarray, separation: float) -> tuple[int, int, int] | None:
    """(first too-close step, last step of that run, number of too-close steps) or ``None``."""
    close = np.linalg.norm(pi - pj, axis=1) < separation - 1e-9
    hits = np.flatnonzero(close)
    if not len(hits):
        return None
    t0 = int(hits[0])
    gaps = np.flatnonzero(~close[t0:])
    t1 = t0 + int(gaps[0]) - 1 if len(gaps) else len(close) - 1
    return t0, t1, len(hits)


def _positions(graph: GridGraph, paths: list[list[int]]) -> np.ndarray:
    """Metric positions, shape (agents, steps, dims), padded with each agent's goal."""
    horizon = max(len(p) for p in paths)
    out = np.empty((len(paths), horizon, graph.ndim))
    for k, p in enumerate(paths):
        pts = np.array([graph.metric(v) for v in p])
        out[k, : len(p)] = pts
        out[k, len(p) :] = pts[-1]
    return out


def disc(graph: GridGraph, centre: int, radius: float) -> list[int]:
    """Free vertices whose centres lie closer than ``radius`` (m) to vertex ``centre``."""
    c = graph.metric(centre)
    out = []
    for delta in _offsets(graph, radius):
        v = centre + delta
        if 0 <= v < graph.size and graph.free[v]:
            m = graph.metric(v)
            if sum((a - b) ** 2 for a, b in zip(m, c, strict=True)) < radius * radius - 1e-9:
                out.append(v)
    return out


def _offsets(graph: GridGraph, radius: float) -> list[int]:
    shape = graph.padded_shape
    strides = np.cumprod((1, *shape[::-1]))[:-1][::-1]
    reach = [int(radius // s) + 1 for s in graph.spacing]
    grids = np.meshgrid(*[np.arange(-r, r + 1) for r in reach], indexing="ij")
    flat = sum(g.ravel() * int(s) for g, s in zip(grids, strides, strict=True))
    return [int(v) for v in flat]
