"""``TeamParams``: every setting of a CBS team (grid, search, tracker, per-layer separations and the
margin fallback), and how it splits into the two layers' ``LayerParams``."""

from __future__ import annotations

from dataclasses import dataclass, replace

from agents.cbs.control import TrackerParams
from agents.cbs.grid import GridParams
from agents.cbs.layer import LayerParams
from agents.cbs.planner import CBSParams


@dataclass(frozen=True)
class TeamParams:
    """Settings of a CBS team."""

    grid: GridParams = GridParams()
    """Rasterisation of both layers."""
    cbs: CBSParams = CBSParams()
    """Search settings (``separation_m`` is replaced per layer by the two fields below)."""
    tracker: TrackerParams = TrackerParams()
    """Path following."""
    rover_separation_m: float = 0.55
    """Minimum distance between two rovers' centres in the joint plan (m)."""
    drone_separation_m: float = 0.35
    """Minimum distance between two drones' centres in the joint plan (m)."""
    sweep_s: float = 1.0
    """Dynamic scenarios: block cells obstacles cover this many seconds ahead (s)."""
    fallback_step_m: float = 0.0
    """When a layer's first plan fails (a start or goal inside the inflated obstacles, or no
    path), retry with its obstacle margin reduced by this much each time (m), logging a
    warning; 0: no retry, the team cannot be built (``PlanningError``)."""
    fallback_min_margin_m: float = 0.0
    """The smallest obstacle margin the fallback goes down to (m)."""

    def __post_init__(self) -> None:
        for name in ("rover_separation_m", "drone_separation_m"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"TeamParams.{name} must be >= 0, got {getattr(self, name)}")
        self.layer(0.0)  # LayerParams checks the sweep and the fallback

    def layer(self, separation_m: float) -> LayerParams:
        """The ``LayerParams`` of a layer whose agents keep ``separation_m`` apart."""
        return LayerParams(
            self.grid,
            replace(self.cbs, separation_m=separation_m),
            self.tracker,
            self.sweep_s,
            fallback_step_m=self.fallback_step_m,
            fallback_min_margin_m=self.fallback_min_margin_m,
        )
