"""A planned route as the tracker uses it: a smoothed polyline plus, for agents that share a
layer, the plan's timing (so an agent does not run ahead of its conflict-free schedule)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.cbs.grid import OccupancyGrid
from agents.cbs.smoothing import Polyline, dedupe, shortcut


@dataclass(frozen=True, eq=False)
class Route:
    """One agent's route from one planning call."""

    line: Polyline
    """The path to follow (world metres)."""
    t0: float
    """Simulated time at which the plan starts (s)."""
    step_dt: float | None = None
    """Seconds per plan step when timing is enforced; ``None``: follow at cruise speed."""
    step_arclength: np.ndarray | None = None
    """Arc length along ``line`` reached at each plan step (m), when timing is enforced."""

    @property
    def goal(self) -> np.ndarray:
        return self.line.points[-1]

    def scheduled_arclength(self, t: float, lead_s: float) -> float:
        """How far along the route the plan allows the agent to be at time ``t`` (m)."""
        if self.step_dt is None or self.step_arclength is None:
            return self.line.length
        k = (t - self.t0 + lead_s) / self.step_dt
        steps = np.arange(len(self.step_arclength))
        return float(np.interp(k, steps, self.step_arclength))


def make_route(
    cells: list[tuple[float, ...]], los_grid: OccupancyGrid, t0: float, step_dt: float | None
) -> Route:
    """Route from a plan's per-step cell centres. Untimed routes are shortcut on ``los_grid``;
    timed routes keep the grid path (pruned of waits and straight-run points) and its timing."""
    if step_dt is None:
        return Route(Polyline(shortcut(los_grid, cells)), t0)
    pts = np.asarray(cells, float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1) if len(pts) > 1 else np.zeros(0)
    step_s = np.concatenate([[0.0], np.cumsum(seg)])
    return Route(Polyline(dedupe(cells)), t0, step_dt, step_s)
