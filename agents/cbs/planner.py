"""Conflict-Based Search (CBS) for agents sharing one occupancy grid.

High level: a best-first search over a constraint tree ordered by the sum of the agents' path
costs (ties: fewer conflicting pairs first). Each node holds per-agent constraints and paths; the
earliest conflict is split into two children, each forbidding it for one of the two agents.
Low level: space-time A* (``agents.cbs.astar``).

For point agents (``separation_m == 0``) this is classic CBS with vertex and edge conflicts,
optimal for the sum of costs. With ``separation_m > 0`` (robot bodies), a conflict is a run of
consecutive steps at which two agents are closer than the separation; each child keeps one of
the two out of discs of that radius around the other's positions for the whole run. The result
is conflict-free, but optimality and completeness are no longer guaranteed.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import time
from dataclasses import dataclass, field

from agents.cbs.astar import Constraints, SearchStats, space_time_astar
from agents.cbs.conflicts import Conflict, at, disc, find_conflicts
from agents.cbs.errors import PlanningBudgetError, PlanningError
from agents.cbs.graph import CONNECTIVITY_2D, CONNECTIVITY_3D, GridGraph
from agents.cbs.grid import OccupancyGrid
from hetswarm_marl.scenarios.spec import is_integer, short_repr

log = logging.getLogger(__name__)


MAX_NODES = 1_000_000
"""Largest ``CBSParams.max_nodes`` (the default is 2,000)."""
MAX_EXPANSIONS = 100_000_000
"""Largest ``CBSParams.max_expansions`` (the default is 300,000)."""
MAX_TIME_BUDGET_S = 3600.0
"""Largest ``CBSParams.time_budget_s``: the search is bounded in time whatever the caps."""


@dataclass(frozen=True)
class CBSParams:
    """Search settings."""

    separation_m: float = 0.0
    """Minimum distance between two agents' centres at every step (m); 0: point agents."""
    wait_cost_m: float | None = None
    """Cost of one wait step (m); ``None``: one cell (the grid resolution)."""
    connectivity_2d: int = 8
    """Moves on a 2D grid: 8 (with diagonals) or 4 (axis-aligned only)."""
    connectivity_3d: int = 26
    """Moves on a 3D grid: 26 (all neighbours), 10 (8 planar + up + down) or 6 (axis-aligned
    only)."""
    corner_cutting: bool = False
    """Allow diagonal moves past occupied cells (``False``: every axis-aligned part of a
    diagonal move must be free too)."""
    max_nodes: int = 2_000
    """Constraint-tree nodes expanded before giving up."""
    max_expansions: int = 300_000
    """States expanded by one low-level search before giving up."""
    time_budget_s: float = 10.0
    """Wall-clock budget of one planning call (s)."""

    def __post_init__(self) -> None:
        if self.connectivity_2d not in CONNECTIVITY_2D:
            raise ValueError(
                f"CBSParams.connectivity_2d must be one of {CONNECTIVITY_2D}, "
                f"got {self.connectivity_2d}"
            )
        if self.connectivity_3d not in CONNECTIVITY_3D:
            raise ValueError(
                f"CBSParams.connectivity_3d must be one of {CONNECTIVITY_3D}, "
                f"got {self.connectivity_3d}"
            )
        if not self.separation_m >= 0:
            raise ValueError(f"CBSParams.separation_m must be >= 0, got {self.separation_m}")
        if self.wait_cost_m is not None and not self.wait_cost_m >= 0:
            raise ValueError(f"CBSParams.wait_cost_m must be >= 0, got {self.wait_cost_m}")
        for name, top in (("max_nodes", MAX_NODES), ("max_expansions", MAX_EXPANSIONS)):
            value = getattr(self, name)
            if not is_integer(value) or not 1 <= value <= top:
                raise ValueError(
                    f"CBSParams.{name} must be an integer in [1, {top:,}], got {short_repr(value)}"
                )
        if not 0 <= self.time_budget_s <= MAX_TIME_BUDGET_S:
            raise ValueError(
                f"CBSParams.time_budget_s must be in [0, {MAX_TIME_BUDGET_S:g}] s, "
                f"got {short_repr(self.time_budget_s)}"
            )


@dataclass(frozen=True)
class AgentTask:
    """One agent's start and goal (world metres: (x, y) on 2D grids, (x, y[, z]) on 3D)."""

    name: str
    start: tuple[float, ...]
    goal: tuple[float, ...]


@dataclass(frozen=True)
class Plan:
    """A conflict-free joint plan."""

    paths: dict[str, list[tuple[float, ...]]]
    """Per agent: world positions of the cell centres, one per time step (m)."""
    vertices: dict[str, list[int]]
    """Per agent: graph vertices, one per time step."""
    costs: dict[str, float]
    """Per agent: path cost (m, waits included)."""
    nodes: int
    """Constraint-tree nodes expanded."""
    expansions: int
    """Low-level states expanded."""
    seconds: float
    """Wall-clock planning time (s)."""

    @property
    def total_cost(self) -> float:
        return sum(self.costs.values())


@dataclass(order=True)
class _Node:
    key: tuple[float, int, int]
    cons: list[Constraints] = field(compare=False)
    paths: list[list[int]] = field(compare=False)
    costs: list[float] = field(compare=False)
    conflicts: list[Conflict] = field(compare=False)


def plan_cbs(
    grid: OccupancyGrid | GridGraph, tasks: list[AgentTask], params: CBSParams | None = None
) -> Plan:
    """Plan all ``tasks`` jointly on ``grid``. Raises ``PlanningError`` (naming the agent) if a
    start or goal is blocked or unreachable or no conflict-free plan exists, and
    ``PlanningBudgetError`` if a budget runs out."""
    params = params or CBSParams()
    graph = (
        grid
        if isinstance(grid, GridGraph)
        else GridGraph(grid, params.connectivity_3d, params.corner_cutting, params.connectivity_2d)
    )
    t0 = time.monotonic()
    stats = SearchStats(deadline=t0 + params.time_budget_s)
    starts, goals = _endpoints(graph, tasks)
    _check_separation(graph, tasks, starts, goals, params.separation_m)
    wait = params.wait_cost_m if params.wait_cost_m is not None else graph.grid.resolution
    names = [t.name for t in tasks]

    def low(k: int, cons: Constraints) -> tuple[list[int], float] | None:
        return space_time_astar(
            graph, starts[k], goals[k], cons, wait, params.max_expansions, stats, names[k]
        )

    root = _root(graph, tasks, low, params.separation_m)
    node, expanded = _search(graph, root, low, params, stats, t0)
    seconds = time.monotonic() - t0
    log.debug(
        "CBS: %d agents, %d nodes, %d expansions, %.3f s",
        len(tasks),
        expanded,
        stats.expansions,
        seconds,
    )
    return Plan(
        paths={n: [graph.position(v) for v in p] for n, p in zip(names, node.paths, strict=True)},
        vertices=dict(zip(names, node.paths, strict=True)),
        costs=dict(zip(names, node.costs, strict=True)),
        nodes=expanded,
        expansions=stats.expansions,
        seconds=seconds,
    )


_tie = itertools.count()


def _root(graph: GridGraph, tasks, low, separation: float) -> _Node:
    cons = [Constraints() for _ in tasks]
    paths, costs = [], []
    for k, task in enumerate(tasks):
        found = low(k, cons[k])
        if found is None:
            raise PlanningError(
                f"agent {task.name!r}: goal {task.goal} is unreachable from {task.start}"
            )
        paths.append(found[0])
        costs.append(found[1])
    return _make_node(graph, cons, paths, costs, separation, 0)


def _search(
    graph, root: _Node, low, params: CBSParams, stats: SearchStats, t0: float
) -> tuple[_Node, int]:
    heap = [root]
    expanded = 0
    while heap:
        node = heapq.heappop(heap)
        if not node.conflicts:
            return node, expanded
        expanded += 1
        if expanded > params.max_nodes or time.monotonic() > stats.deadline:
            raise PlanningBudgetError(
                f"CBS exceeded its budget after {expanded - 1} constraint-tree nodes "
                f"({time.monotonic() - t0:.2f} s; max_nodes={params.max_nodes}, "
                f"time_budget_s={params.time_budget_s})"
            )
        for k, cons in _split(graph, node.conflicts[0], node, params.separation_m):
            found = low(k, cons)
            if found is None:
                continue
            all_cons = list(node.cons)
            all_cons[k] = cons
            paths, costs = list(node.paths), list(node.costs)
            paths[k], costs[k] = found
            heapq.heappush(
                heap, _make_node(graph, all_cons, paths, costs, params.separation_m, expanded)
            )
    raise PlanningError(f"no conflict-free joint plan exists ({expanded} constraint-tree nodes)")


def _make_node(graph, cons, paths, costs, separation: float, expanded: int) -> _Node:
    conflicts = find_conflicts(graph, paths, separation)
    key = (round(sum(costs), 9), sum(c.steps for c in conflicts), next(_tie))
    return _Node(key, cons, paths, costs, conflicts)


def _split(graph: GridGraph, c: Conflict, node: _Node, separation: float):
    """The two children's (agent, new constraints) for conflict ``c``."""
    cons = node.cons
    if c.edge:
        # i moved vj -> vi, j moved vi -> vj, arriving at step t.
        return [
            (c.i, cons[c.i].with_edge((c.vj, c.vi, c.t))),
            (c.j, cons[c.j].with_edge((c.vi, c.vj, c.t))),
        ]
    if separation <= 0:
        return [
            (c.i, cons[c.i].with_vertices([(c.vi, c.t)])),
            (c.j, cons[c.j].with_vertices([(c.vj, c.t)])),
        ]
    # Large agents: each child keeps one agent out of the other's way for the whole run of
    # too-close steps.
    steps = range(c.t, max(c.until, c.t) + 1)
    keep_out = []
    for me, other in ((c.i, c.j), (c.j, c.i)):
        items = [(v, t) for t in steps for v in disc(graph, at(node.paths[other], t), separation)]
        keep_out.append((me, cons[me].with_vertices(items)))
    return keep_out


def _endpoints(graph: GridGraph, tasks: list[AgentTask]) -> tuple[list[int], list[int]]:
    if not tasks:
        raise PlanningError("no agents to plan for")
    if len({t.name for t in tasks}) != len(tasks):
        raise PlanningError(f"agent names must be unique: {[t.name for t in tasks]}")
    starts, goals = [], []
    for task in tasks:
        s, g = (_vertex(graph, task, key) for key in ("start", "goal"))
        if not graph.reachable(s).flat[g]:
            raise PlanningError(
                f"agent {task.name!r}: goal {task.goal} is unreachable from {task.start}"
            )
        starts.append(s)
        goals.append(g)
    return starts, goals


def _vertex(graph: GridGraph, task: AgentTask, key: str) -> int:
    p = getattr(task, key)
    grid = graph.grid
    if len(p) != grid.ndim:
        raise PlanningError(f"agent {task.name!r}: {key} {tuple(p)} needs {grid.ndim} coordinates")
    x, y = p[0], p[1]
    ok = grid.origin[0] <= x < grid.origin[0] + grid.shape[0] * grid.resolution
    ok = ok and grid.origin[1] <= y < grid.origin[1] + grid.shape[1] * grid.resolution
    cell = grid.world_to_cell(p)
    if not ok or not grid.is_free(cell):
        where = "outside the grid" if not ok else f"in an occupied cell {cell}"
        raise PlanningError(f"agent {task.name!r}: {key} {tuple(p)} is {where}")
    return graph.index(cell)


def _check_separation(graph, tasks, starts, goals, separation: float) -> None:
    for a, b in itertools.combinations(range(len(tasks)), 2):
        for label, verts in (("start", starts), ("goal", goals)):
            pa, pb = graph.metric(verts[a]), graph.metric(verts[b])
            d = sum((x - y) ** 2 for x, y in zip(pa, pb, strict=True)) ** 0.5
            if d < max(separation, 1e-9):
                raise PlanningError(
                    f"agents {tasks[a].name!r} and {tasks[b].name!r}: {label}s are {d:.2f} m apart "
                    f"(need >= {separation} m and distinct cells)"
                )
