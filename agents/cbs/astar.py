"""Low-level search of CBS: space-time A* under vertex and edge constraints.

Every move (or wait) takes one time step. A path is a list of vertices, one per time step, from
the start (t = 0) to the arrival at the goal, after which the agent stays at the goal. Beyond the
last constrained time step, time no longer matters, so states collapse to their cell and the
search is a plain A* there (no waits).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

from agents.cbs.errors import PlanningBudgetError
from agents.cbs.graph import GridGraph


@dataclass(frozen=True)
class Constraints:
    """What one agent may not do."""

    vertex: frozenset[tuple[int, int]] = field(default_factory=frozenset)
    """``(vertex, t)``: not at ``vertex`` at time step ``t``."""
    edge: frozenset[tuple[int, int, int]] = field(default_factory=frozenset)
    """``(u, v, t)``: not moving from ``u`` to ``v`` arriving at time step ``t``."""

    def with_vertices(self, items: list[tuple[int, int]]) -> Constraints:
        return Constraints(self.vertex | frozenset(items), self.edge)

    def with_edge(self, item: tuple[int, int, int]) -> Constraints:
        return Constraints(self.vertex, self.edge | {item})

    @property
    def horizon(self) -> int:
        """Last constrained time step (-1 if none)."""
        times = [t for _, t in self.vertex] + [t for _, _, t in self.edge]
        return max(times, default=-1)

    def last_at(self, v: int) -> int:
        """Last time step at which ``v`` is forbidden (-1 if never)."""
        return max((t for u, t in self.vertex if u == v), default=-1)


@dataclass
class SearchStats:
    """Counters shared by the searches of one planning call."""

    expansions: int = 0
    """Low-level states expanded (all searches)."""
    deadline: float = float("inf")
    """``time.monotonic()`` value after which the search gives up."""


def space_time_astar(
    graph: GridGraph,
    start: int,
    goal: int,
    cons: Constraints,
    wait_cost: float,
    max_expansions: int,
    stats: SearchStats,
    agent: str = "agent",
) -> tuple[list[int], float] | None:
    """Cheapest path ``start -> goal`` obeying ``cons``: ``(vertices per step, cost in m)``, or
    ``None`` if the constraints leave none. Raises ``PlanningBudgetError`` past the budgets."""
    horizon = cons.horizon
    t_min_goal = cons.last_at(goal) + 1
    vcons, econs = cons.vertex, cons.edge
    neighbours, h = graph.neighbours, graph.heuristic(goal)
    n = graph.size
    slab = (horizon + 1) * n
    start_key = start if horizon >= 0 else slab + start
    g_best = {start_key: 0.0}
    parent: dict[int, int] = {}
    node_of: dict[int, int] = {start_key: start}
    heap = [(h[start], 0.0, 0, start, start_key)]
    count = 0
    while heap:
        _, neg_g, t, v, key = heapq.heappop(heap)
        g = -neg_g
        if g > g_best[key]:
            continue
        if v == goal and t >= t_min_goal:
            stats.expansions += count
            return _unwind(parent, node_of, key), g
        count += 1
        if count > max_expansions or (count & 1023 == 0 and time.monotonic() > stats.deadline):
            stats.expansions += count
            raise PlanningBudgetError(
                f"CBS low-level search for {agent!r} exceeded its budget "
                f"({count - 1} expansions, max_expansions={max_expansions} or time budget)"
            )
        t1 = t + 1
        for u, cost in neighbours(v):
            if (u, t1) in vcons or (v, u, t1) in econs:
                continue
            _push(heap, g_best, parent, node_of, key, u, t1, g + cost, h, n, horizon, slab)
        if t <= horizon and (v, t1) not in vcons:
            _push(heap, g_best, parent, node_of, key, v, t1, g + wait_cost, h, n, horizon, slab)
    stats.expansions += count
    return None


def _push(heap, g_best, parent, node_of, key, u, t1, g1, h, n, horizon, slab) -> None:
    ukey = t1 * n + u if t1 <= horizon else slab + u
    if g1 < g_best.get(ukey, float("inf")):
        g_best[ukey] = g1
        parent[ukey] = key
        node_of[ukey] = u
        heapq.heappush(heap, (g1 + h[u], -g1, t1, u, ukey))


def _unwind(parent: dict[int, int], node_of: dict[int, int], key: int) -> list[int]:
    path = [node_of[key]]
    while key in parent:
        key = parent[key]
        path.append(node_of[key])
    path.reverse()
    return path
