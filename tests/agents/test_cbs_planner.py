"""CBS planner: optimal single-agent paths, conflict resolution, clear errors, budgets, speed."""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest

from agents.cbs.errors import PlanningBudgetError, PlanningError
from agents.cbs.grid import OccupancyGrid, ground_grid
from agents.cbs.planner import AgentTask, CBSParams, plan_cbs
from hetswarm_marl.scenarios.builtin import load_builtin


def _grid(occ: np.ndarray, res: float = 1.0, z_levels: tuple[float, ...] = ()) -> OccupancyGrid:
    return OccupancyGrid(np.asarray(occ, bool), (0.0, 0.0), res, 0.0, z_levels)


def _centre(cell, z_levels=()) -> tuple[float, ...]:
    xy = (cell[0] + 0.5, cell[1] + 0.5)
    return xy if not z_levels else (*xy, z_levels[cell[2]])


def _dijkstra(occ: np.ndarray, start, goal, dz: float = 1.0) -> float:
    """Reference shortest path: all 3^d - 1 moves, Euclidean cost, a diagonal move needs each
    axis-aligned part of it free (no corner cutting)."""
    dims = occ.ndim
    scale = (1.0, 1.0, dz)[:dims]
    free = ~occ
    dist = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, c = heapq.heappop(heap)
        if c == goal:
            return d
        if d > dist[c]:
            continue
        for m in itertools.product((-1, 0, 1), repeat=dims):
            if not any(m):
                continue
            parts = [
                tuple(c[k] + (m[k] if k == j else 0) for k in range(dims))
                for j in range(dims)
                if m[j]
            ]
            n = tuple(a + b for a, b in zip(c, m, strict=True))
            cells = [n] + (parts if sum(map(abs, m)) > 1 else [])
            if all(all(0 <= q[k] < occ.shape[k] for k in range(dims)) and free[q] for q in cells):
                nd = d + math.sqrt(sum((mk * s) ** 2 for mk, s in zip(m, scale, strict=True)))
                if nd < dist.get(n, math.inf):
                    dist[n] = nd
                    heapq.heappush(heap, (nd, n))
    return math.inf


def _random_case(rng, shape, density):
    while True:
        occ = rng.random(shape) < density
        free = np.argwhere(~occ)
        s, g = (tuple(int(v) for v in free[k]) for k in rng.choice(len(free), 2, replace=False))
        if math.isfinite(_dijkstra(occ, s, g)):
            return occ, s, g


def test_single_agent_2d_cost_equals_dijkstra_on_random_grids():
    rng = np.random.default_rng(3)
    for _ in range(8):
        occ, s, g = _random_case(rng, (14, 11), 0.3)
        plan = plan_cbs(_grid(occ), [AgentTask("a", _centre(s), _centre(g))])
        assert plan.costs["a"] == pytest.approx(_dijkstra(occ, s, g))
        path = plan.paths["a"]
        assert path[0] == _centre(s) and path[-1] == _centre(g)
        steps = np.linalg.norm(np.diff(np.asarray(path), axis=0), axis=1)
        assert steps.sum() == pytest.approx(plan.costs["a"]), "cost is the metric path length"
        assert all(not occ[int(x), int(y)] for x, y in path), "path stays on free cells"


def test_single_agent_3d_cost_equals_dijkstra_with_anisotropic_levels():
    rng = np.random.default_rng(5)
    levels = (0.5, 1.0, 1.5, 2.0)  # 0.5 m apart, cells 1 m wide
    for _ in range(3):
        occ, s, g = _random_case(rng, (8, 7, 4), 0.3)
        plan = plan_cbs(
            _grid(occ, z_levels=levels), [AgentTask("d", _centre(s, levels), _centre(g, levels))]
        )
        assert plan.costs["d"] == pytest.approx(_dijkstra(occ, s, g, dz=0.5))


def _corridor_with_pocket() -> OccupancyGrid:
    occ = np.ones((7, 3), bool)
    occ[:, 1] = False  # a 1-cell corridor along x ...
    occ[3, 2] = False  # ... with a single side pocket in the middle
    return _grid(occ)


def _cells(path) -> list[tuple[int, int]]:
    return [(int(x), int(y)) for x, y in path]


def _assert_conflict_free(paths: list[list[tuple[int, int]]]) -> None:
    horizon = max(len(p) for p in paths)

    def at(p, t):
        return p[min(t, len(p) - 1)]

    for a, b in itertools.combinations(paths, 2):
        for t in range(horizon):
            assert at(a, t) != at(b, t), f"vertex conflict at step {t}: {at(a, t)}"
            if t:
                swap = at(a, t) == at(b, t - 1) and at(b, t) == at(a, t - 1)
                assert not swap, f"edge conflict between steps {t - 1} and {t}"


def test_head_on_corridor_conflict_is_resolved_optimally():
    tasks = [AgentTask("a", (0.5, 1.5), (6.5, 1.5)), AgentTask("b", (6.5, 1.5), (0.5, 1.5))]
    plan = plan_cbs(_corridor_with_pocket(), tasks)
    paths = [_cells(plan.paths["a"]), _cells(plan.paths["b"])]
    _assert_conflict_free(paths)
    assert any((3, 2) in p for p in paths), "one agent must step into the pocket"
    # optimum: one agent detours into the pocket and back (6 + 2 moves), the other waits once
    # (6 moves + 1 wait); the sum of costs is 15 cells
    assert plan.total_cost == pytest.approx(15.0)
    assert plan.nodes > 0, "the conflict was found and split"


def test_crossing_agents_keep_their_separation():
    occ = np.zeros((12, 12), bool)
    tasks = [
        AgentTask("a", (0.5, 5.5), (11.5, 5.5)),
        AgentTask("b", (11.5, 5.5), (0.5, 5.5)),
        AgentTask("c", (5.5, 0.5), (5.5, 11.5)),
    ]
    plan = plan_cbs(_grid(occ), tasks, CBSParams(separation_m=2.0))
    pts = [np.asarray(plan.paths[k]) for k in "abc"]
    horizon = max(len(p) for p in pts)
    padded = [np.vstack([p, np.repeat(p[-1:], horizon - len(p), axis=0)]) for p in pts]
    for p, q in itertools.combinations(padded, 2):
        assert np.linalg.norm(p - q, axis=1).min() >= 2.0 - 1e-9
    assert plan.nodes > 0, "the straight paths conflict at the centre"
    free_sum = sum(11.0 for _ in tasks)
    assert free_sum < plan.total_cost < free_sum + 8.0, "detours are small"


def test_blocked_start_and_goal_name_the_agent():
    occ = np.zeros((6, 6), bool)
    occ[2, 2] = True
    grid = _grid(occ)
    with pytest.raises(PlanningError, match=r"'rover_1'.*start.*occupied"):
        plan_cbs(
            grid,
            [
                AgentTask("rover_0", (0.5, 0.5), (5.5, 5.5)),
                AgentTask("rover_1", (2.5, 2.5), (5.5, 0.5)),
            ],
        )
    with pytest.raises(PlanningError, match=r"'rover_0'.*goal.*occupied"):
        plan_cbs(grid, [AgentTask("rover_0", (0.5, 0.5), (2.5, 2.5))])
    with pytest.raises(PlanningError, match=r"'rover_0'.*outside the grid"):
        plan_cbs(grid, [AgentTask("rover_0", (0.5, 0.5), (9.0, 0.5))])


def test_unreachable_goal_is_reported_fast():
    occ = np.zeros((100, 60), bool)
    occ[60, :] = True  # a wall across the whole field
    # reported as unreachable, not by exhausting a search of the 3,600 free cells x time
    with pytest.raises(PlanningError, match=r"'drone_0'.*unreachable") as caught:
        plan_cbs(
            _grid(occ, 0.1),
            [AgentTask("drone_0", (1.0, 3.0), (9.0, 3.0))],
            CBSParams(max_expansions=50, time_budget_s=3600.0),
        )
    assert not isinstance(caught.value, PlanningBudgetError)
    # a diagonal gap between two blocks is not passable without corner cutting
    occ = np.zeros((4, 4), bool)
    occ[0:2, 2:4] = True
    occ[2:4, 0:2] = True
    tasks = [AgentTask("a", (0.5, 0.5), (3.5, 3.5))]
    with pytest.raises(PlanningError, match="unreachable"):
        plan_cbs(_grid(occ), tasks)
    assert plan_cbs(_grid(occ), tasks, CBSParams(corner_cutting=True)).costs["a"] == pytest.approx(
        3 * math.sqrt(2)
    )


def test_impossible_swap_stops_at_the_node_budget_instead_of_hanging():
    occ = np.ones((6, 3), bool)
    occ[:, 1] = False  # a corridor without any pocket: two agents can never pass
    tasks = [AgentTask("a", (0.5, 1.5), (5.5, 1.5)), AgentTask("b", (5.5, 1.5), (0.5, 1.5))]
    with pytest.raises(PlanningBudgetError, match=r"after 200 constraint-tree nodes"):
        plan_cbs(_grid(occ), tasks, CBSParams(max_nodes=200, time_budget_s=3600.0))
    with pytest.raises(PlanningBudgetError, match="time_budget_s=0.0"):
        plan_cbs(_grid(occ), tasks, CBSParams(time_budget_s=0.0))


def test_low_level_expansion_budget_raises():
    occ = np.zeros((100, 60), bool)
    occ[50, 1:] = True  # a long wall with a gap at one end
    with pytest.raises(PlanningBudgetError, match=r"'rover_0'.*max_expansions=50"):
        plan_cbs(
            _grid(occ, 0.1),
            [AgentTask("rover_0", (1.0, 5.0), (9.0, 5.0))],
            CBSParams(max_expansions=50),
        )


def test_paper_scenario_plans_with_a_small_search():
    spec = load_builtin("paper-static-a")
    grid = ground_grid(spec)
    r = spec.rovers[0]
    plan = plan_cbs(grid, [AgentTask("rover_0", r.start, r.goal)])
    # a single agent needs no constraint-tree search, and A* expands a small share of the
    # 100 x 60 grid's cells
    assert plan.nodes == 0 and plan.expansions < 0.1 * grid.occupied.size
    straight = math.dist(r.start, r.goal)
    assert straight <= plan.costs["rover_0"] < 1.3 * straight


def test_axis_aligned_connectivity_gives_manhattan_paths():
    occ = np.zeros((9, 7), bool)
    occ[4, 1:6] = True
    s, g = (1, 3), (7, 3)
    for conn, step_ok in ((4, 1.0), (8, math.sqrt(2.0))):
        plan = plan_cbs(
            _grid(occ), [AgentTask("a", _centre(s), _centre(g))], CBSParams(connectivity_2d=conn)
        )
        steps = np.linalg.norm(np.diff(np.asarray(plan.paths["a"]), axis=0), axis=1)
        assert steps.max() == pytest.approx(step_ok), conn
        if conn == 4:
            assert plan.costs["a"] == pytest.approx(6 + 2 * 3), (
                "round the wall: 6 across, 3 up/down"
            )
    occ3 = np.zeros((5, 5, 3), bool)
    plan = plan_cbs(
        _grid(occ3, z_levels=(0.5, 1.5, 2.5)),
        [AgentTask("d", (0.5, 0.5, 0.5), (4.5, 4.5, 2.5))],
        CBSParams(connectivity_3d=6),
    )
    assert plan.costs["d"] == pytest.approx(4 + 4 + 2)
    with pytest.raises(ValueError, match="connectivity_2d must be one of"):
        CBSParams(connectivity_2d=6)
