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
    fallback_step_m: float = 0.0
    """When the first plan fails (a start or goal inside the inflated obstacles, or no path),
    retry with the grid's obstacle margin reduced by this much each time (m), logging a
    warning, and keep the first margin that plans for the episode (replans use it too).
    0: no retry (``PlanningError``)."""
    fallback_min_margin_m: float = 0.0
    """The smallest margin the retries go down to (m)."""

    def __post_init__(self) -> None:
        if not self.sweep_s >= 0:
            raise ValueError(f"sweep_s must be >= 0, got {self.sweep_s}")
        if not self.fallback_step_m >= 0 or not self.fallback_min_margin_m >= 0:
            raise ValueError(
                "fallback_step_m and fallback_min_margin_m must be >= 0, got "
                f"{self.fallback_step_m} and {self.fallback_min_margin_m}"
            )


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
        self.grid_params = params.grid
        """The rasterisation in use: ``params.grid``, or its margins reduced by the fallback."""
        self._initial = self._initial_plan({t.name: t.start for t in tasks})
        self.reset()

    @property
    def margin(self) -> float:
        """The obstacle margin in use on this layer (m)."""
        return _margin(self.grid_params, self.kind)

    def fallbacks(self) -> list[GridParams]:
        """``grid_params`` with the obstacle margin reduced by ``fallback_step_m`` each time,
        down to ``fallback_min_margin_m`` (empty without a fallback)."""
        step, floor = self.params.fallback_step_m, self.params.fallback_min_margin_m
        out: list[GridParams] = []
        gp = self.grid_params
        while step > 0 and _margin(gp, self.kind) > floor + 1e-9 and len(out) < 1000:
            gp = _shrunk(gp, self.kind, min(step, _margin(gp, self.kind) - floor))
            out.append(gp)
        return out

    def _initial_plan(self, starts: dict[str, tuple[float, ...]]) -> dict[str, Route]:
        """The plan at t = 0; failing that, with the fallback's smaller margins (the first that
        plans is kept for the episode's replans)."""
        try:
            return self._plan(0.0, starts, strict=True)
        except PlanningError as exc:
            first = last = exc
        for gp in self.fallbacks():
            try:
                routes = self._plan(0.0, starts, strict=True, grid_params=gp)
            except PlanningError as exc:
                last = exc
                continue
            log.warning(
                "CBS %s layer of %s: no plan with obstacle margin %.2f m (%s); planned with %.2f m",
                self.kind,
                self.spec.name,
                self.margin,
                first,
                _margin(gp, self.kind),
            )
            self.grid_params = gp
            return routes
        if self.fallbacks() and str(last) != str(first):
            raise type(last)(
                f"{first} (obstacle margin {self.margin:.2f} m); with the smallest margin, "
                f"{_margin(self.fallbacks()[-1], self.kind):.2f} m: {last}"
            ) from first
        raise first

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
        current positions only; failing that, keep the old plan. (Replanning with the
        fallback's smaller margins as well made routes switch back and forth in dense moving
        fields: longer and closer to obstacles.)"""
        errors = []
        for sweep in (self.params.sweep_s, 0.0):
            try:
                self.routes = self._plan(t, starts, strict=False, sweep=sweep)
            except PlanningError as exc:
                errors.append(f"sweep {sweep:.2f} s: {exc}")
                continue
            if errors:
                log.info("CBS replan of the %s layer at t=%.2f s: %s", self.kind, t, errors[0])
            return
        log.warning(
            "CBS replan of the %s layer at t=%.2f s failed (%s); keeping the previous plan",
            self.kind,
            t,
            "; ".join(errors),
        )

    def grid(
        self,
        t: float,
        extra_margin: float = 0.0,
        sweep: float | None = None,
        grid_params: GridParams | None = None,
    ) -> OccupancyGrid:
        """The layer's occupancy at ``t`` (rasterised with ``grid_params``, default the layer's
        ``grid_params``, its margin grown by ``extra_margin``); moving obstacles block every
        cell they cover within ``sweep`` seconds (default ``params.sweep_s``)."""
        gp = _shrunk(grid_params or self.grid_params, self.kind, -extra_margin)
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
        grid_params: GridParams | None = None,
    ) -> dict[str, Route]:
        grid = self.grid(t, sweep=sweep, grid_params=grid_params)
        extra = 0.5 * math.sqrt(2.0) * grid.resolution
        los = self.grid(t, extra_margin=extra, sweep=sweep, grid_params=grid_params)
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


def _margin(gp: GridParams, kind: str) -> float:
    """The obstacle margin of layer ``kind`` (m)."""
    if kind == "air" and gp.air_margin is not None:
        return gp.air_margin
    return gp.margin


def _shrunk(gp: GridParams, kind: str, by: float) -> GridParams:
    """``gp`` with the obstacle margin of layer ``kind`` changed by ``-by`` (m)."""
    if kind == "air" and gp.air_margin is not None:
        return replace(gp, air_margin=max(gp.air_margin - by, 0.0))
    return replace(gp, margin=max(gp.margin - by, 0.0))


def _free_point(grid: OccupancyGrid, p: tuple[float, ...]) -> tuple[float, ...]:
    """``p`` if its cell is free, else the centre of the nearest free cell (replans only)."""
    cell = grid.world_to_cell(p)
    near = grid.nearest_free(cell, max_radius=8)
    if near is None or near == cell:
        return p
    return grid.cell_to_world(near)
