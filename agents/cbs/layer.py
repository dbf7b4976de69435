"""Joint planning for all agents of one layer (rovers on the ground grid, drones on the air grid),
shared by their tracker policies; replans periodically when obstacles move."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace

import numpy as np

from agents.cbs.control import TrackerParams
from agents.cbs.errors import PlanningError
from agents.cbs.grid import GridParams, OccupancyGrid, air_grid, ground_grid
from agents.cbs.planner import AgentTask, CBSParams, Plan, plan_cbs
from agents.cbs.route import Route, make_route
from hetswarm_marl.scenarios.spec import ScenarioSpec

log = logging.getLogger(__name__)

LAYERS = ("ground", "air")


@dataclass(frozen=True)
class LayerParams:
    """Settings of one layer's planner."""

    grid: GridParams = GridParams()
    """Rasterisation."""
    cbs: CBSParams = CBSParams()
    """Search (its ``separation_m`` is used as given)."""
    tracker: TrackerParams = TrackerParams()
    """Cruise speed (plan timing) and replan period."""
    sweep_s: float = 1.0
    """Dynamic scenarios: cells an obstacle covers within this many seconds after the planning
    time are blocked (s)."""
    timed: bool | None = None
    """Enforce the plan's timing; ``None``: only when the layer has more than one agent."""


class LayerPlanner:
    """Plans the layer's agents jointly with CBS and hands each its ``Route``."""

    def __init__(self, spec: ScenarioSpec, kind: str, tasks: list[AgentTask], params: LayerParams):
        if kind not in LAYERS:
            raise ValueError(f"layer kind must be one of {LAYERS}, got {kind!r}")
        self.spec, self.kind, self.tasks, self.params = spec, kind, tasks, params
        self.dynamic = any(ob.moving for ob in spec.obstacles)
        timed = params.timed if params.timed is not None else len(tasks) > 1
        res = params.grid.resolution
        self.step_dt = res * math.sqrt(2.0) / params.tracker.cruise_speed if timed else None
        self.last_plan: Plan | None = None
        self._initial = self._plan(0.0, {t.name: t.start for t in tasks}, strict=True)
        self.reset()

    def reset(self) -> None:
        """Back to the initial plan (start of an episode)."""
        self.routes: dict[str, Route] = dict(self._initial)
        self._positions: dict[str, tuple[float, ...]] = {}
        self._next_replan = self.params.tracker.replan_period_s if self.dynamic else math.inf

    def route(self, name: str, t: float, position: np.ndarray) -> Route:
        """``name``'s current route at time ``t`` (s), given its observed ``position``."""
        self._positions[name] = tuple(float(v) for v in position)
        if t >= self._next_replan:
            self._next_replan = t + self.params.tracker.replan_period_s
            starts = {
                k.name: self._positions.get(k.name, self.routes[k.name].goal) for k in self.tasks
            }
            self._replan(t, starts)
        return self.routes[name]

    def _replan(self, t: float, starts: dict[str, tuple[float, ...]]) -> None:
        """Replan around the obstacles swept over ``sweep_s``; failing that, around their
        current positions only; failing that, keep the old plan."""
        for sweep in (self.params.sweep_s, 0.0):
            try:
                self.routes = self._plan(t, starts, strict=False, sweep=sweep)
                return
            except PlanningError as exc:
                log.warning(
                    "CBS replan of the %s layer at t=%.2f s (sweep %.2f s) failed: %s",
                    self.kind,
                    t,
                    sweep,
                    exc,
                )
        log.warning("keeping the previous %s-layer plan", self.kind)

    def grid(
        self, t: float, extra_margin: float = 0.0, sweep: float | None = None
    ) -> OccupancyGrid:
        """The layer's occupancy at ``t``; moving obstacles block every cell they cover within
        ``sweep`` seconds (default ``params.sweep_s``)."""
        gp = replace(self.params.grid, margin=self.params.grid.margin + extra_margin)
        fn = ground_grid if self.kind == "ground" else air_grid
        g = fn(self.spec, gp, t)
        if not self.dynamic:
            return g
        occ = g.occupied.copy()
        sweep = self.params.sweep_s if sweep is None else sweep
        for dt in np.arange(0.25, sweep + 1e-9, 0.25):
            occ |= fn(self.spec, gp, t + float(dt)).occupied
        return replace(g, occupied=occ)

    def _plan(
        self,
        t: float,
        starts: dict[str, tuple[float, ...]],
        strict: bool,
        sweep: float | None = None,
    ) -> dict[str, Route]:
        grid = self.grid(t, sweep=sweep)
        los = self.grid(t, extra_margin=0.5 * math.sqrt(2.0) * grid.resolution, sweep=sweep)
        tasks = [self._task(grid, k, starts[k.name], strict) for k in self.tasks]
        plan = plan_cbs(grid, tasks, self.params.cbs)
        self.last_plan = plan
        log.debug(
            "CBS %s layer at t=%.2f s: costs %s, %.1f ms",
            self.kind,
            t,
            plan.costs,
            plan.seconds * 1e3,
        )
        return {n: make_route(p, los, t, self.step_dt) for n, p in plan.paths.items()}

    def _task(
        self, grid: OccupancyGrid, task: AgentTask, start: tuple[float, ...], strict: bool
    ) -> AgentTask:
        if len(start) > grid.ndim:
            start = start[: grid.ndim]
        if strict:
            return replace(task, start=start)
        return AgentTask(task.name, _free_point(grid, start), _free_point(grid, task.goal))


def _free_point(grid: OccupancyGrid, p: tuple[float, ...]) -> tuple[float, ...]:
    """``p`` if its cell is free, else the centre of the nearest free cell (replans only)."""
    cell = grid.world_to_cell(p)
    near = grid.nearest_free(cell, max_radius=8)
    if near is None or near == cell:
        return p
    return grid.cell_to_world(near)
