"""Scenario data: arena, agents' starts and goals, obstacles, time limit.

A scenario is plain data (frozen dataclasses). ``validate_scenario`` checks its geometry and
raises ``ValueError`` naming the field (and the file, when loaded from one).

Obstacle kinds:
- ``tall``: taller than the flight height; blocks drones and rovers.
- ``low``: below the flight height; blocks rovers only (drones fly over).
Shapes: ``cylinder`` (``radius``) or axis-aligned ``box`` (``half_extents`` x, y).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hetswarm_marl.sim.motion import MOTION_KINDS, Motion

OBSTACLE_KINDS = ("tall", "low")
OBSTACLE_SHAPES = ("cylinder", "box")


@dataclass(frozen=True)
class Arena:
    """Rectangular arena in metres (world frame). Leaving it terminates the episode."""

    x_min: float = 0.0
    x_max: float = 10.0
    y_min: float = -3.0
    y_max: float = 3.0
    z_max: float = 3.0

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (
            self.x_min + margin <= x <= self.x_max - margin
            and self.y_min + margin <= y <= self.y_max - margin
        )

    @property
    def diagonal(self) -> float:
        return math.hypot(self.x_max - self.x_min, self.y_max - self.y_min)


@dataclass(frozen=True)
class AgentSpec:
    """Start and goal of one agent. ``start``/``goal`` are (x, y) in metres; drones fly at the
    scenario's ``flight_height_m``, rovers drive on the ground. ``start_yaw`` in radians."""

    start: tuple[float, float]
    goal: tuple[float, float]
    start_yaw: float = 0.0


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle. ``position`` (x, y) is its rest position (m); ``height`` in metres
    (defaults: tall 2.5 m, low 0.3 m); ``radius`` for cylinders, ``half_extents`` for boxes."""

    kind: str
    position: tuple[float, float]
    shape: str = "cylinder"
    radius: float = 0.2
    half_extents: tuple[float, float] = (0.2, 0.2)
    height: float | None = None
    motion: Motion = field(default_factory=Motion)

    @property
    def height_m(self) -> float:
        if self.height is not None:
            return self.height
        return 2.5 if self.kind == "tall" else 0.3

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest circle around the obstacle's footprint (m)."""
        if self.shape == "cylinder":
            return self.radius
        return math.hypot(*self.half_extents)

    @property
    def moving(self) -> bool:
        return self.motion.kind != "static" and self.motion.speed > 0.0


@dataclass(frozen=True)
class ScenarioSpec:
    """A whole scenario. ``time_limit_s``: episode truncation in simulated seconds;
    ``goal_tolerance_m``: planar distance at which an agent counts as arrived."""

    name: str
    drones: tuple[AgentSpec, ...]
    rovers: tuple[AgentSpec, ...]
    obstacles: tuple[ObstacleSpec, ...] = ()
    arena: Arena = field(default_factory=Arena)
    flight_height_m: float = 1.0
    time_limit_s: float = 60.0
    goal_tolerance_m: float = 0.3
    family: str = "custom"
    """Free label ("static", "dynamic", "failure", ...) used by suites and reports."""
    speed_ratio: float | None = None
    """For generated dynamic scenarios: fastest obstacle speed / agents' cruise speed."""


def surface_distance(obstacle: ObstacleSpec, xy: tuple[float, float], t: float = 0.0) -> float:
    """Planar centre-to-surface distance (m) from ``xy`` to the obstacle at time ``t``
    (negative inside)."""
    cx, cy = obstacle.motion.position_at(obstacle.position, t)
    dx, dy = xy[0] - cx, xy[1] - cy
    if obstacle.shape == "cylinder":
        return math.hypot(dx, dy) - obstacle.radius
    hx, hy = obstacle.half_extents
    qx, qy = abs(dx) - hx, abs(dy) - hy
    outside = math.hypot(max(qx, 0.0), max(qy, 0.0))
    return outside + min(max(qx, qy), 0.0)


def swept_clearance(obstacle: ObstacleSpec, xy: tuple[float, float]) -> float:
    """Smallest distance from ``xy`` to anywhere the obstacle's footprint can be (m),
    using its bounding radius."""
    pts = obstacle.motion.swept_points(obstacle.position)
    return polyline_distance(pts, ((xy[0], xy[1]),)) - obstacle.bounding_radius


def swept_gap(a: ObstacleSpec, b: ObstacleSpec) -> float:
    """Smallest surface-to-surface gap (m) between two obstacles over their whole motions
    (bounding circles; a conservative bound)."""
    pa = a.motion.swept_points(a.position)
    pb = b.motion.swept_points(b.position)
    return polyline_distance(pa, pb) - a.bounding_radius - b.bounding_radius


def polyline_distance(pa, pb) -> float:
    """Distance between two polylines (a single point is a polyline of one point)."""
    sa = list(zip(pa, pa[1:], strict=False)) or [(pa[0], pa[0])]
    sb = list(zip(pb, pb[1:], strict=False)) or [(pb[0], pb[0])]
    return min(_segments_distance(p0, p1, q0, q1) for p0, p1 in sa for q0, q1 in sb)


def _segments_distance(p0, p1, q0, q1) -> float:
    if _segments_cross(p0, p1, q0, q1):
        return 0.0
    return min(
        _segment_distance(p0, q0, q1),
        _segment_distance(p1, q0, q1),
        _segment_distance(q0, p0, p1),
        _segment_distance(q1, p0, p1),
    )


def _segments_cross(p0, p1, q0, q1) -> bool:
    def orient(a, b, c) -> float:
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q0, q1, p0), orient(q0, q1, p1)
    d3, d4 = orient(p0, p1, q0), orient(p0, p1, q1)
    return d1 * d2 < 0 and d3 * d4 < 0


def _segment_distance(p, a, b) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    denom = abx * abx + aby * aby
    f = (
        0.0
        if denom == 0
        else max(0.0, min(1.0, ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / denom))
    )
    return math.hypot(p[0] - a[0] - f * abx, p[1] - a[1] - f * aby)


def validate_scenario(
    spec: ScenarioSpec, source: str = "<scenario>", body_radius: float = 0.3
) -> None:
    """Raise ``ValueError`` naming ``source`` and the field if the scenario is inconsistent."""
    a = spec.arena
    _check(a.x_max > a.x_min and a.y_max > a.y_min, source, "arena", "max must exceed min")
    _check(spec.time_limit_s > 0, source, "time_limit_s", "must be positive")
    _check(spec.goal_tolerance_m > 0, source, "goal_tolerance_m", "must be positive")
    _check(
        0.2 <= spec.flight_height_m < a.z_max,
        source,
        "flight_height_m",
        "must lie in [0.2, arena.z_max)",
    )
    _check(len(spec.drones) >= 1, source, "drones", "needs at least one drone")
    _check(len(spec.rovers) >= 1, source, "rovers", "needs at least one rover")
    for group, agents in (("drones", spec.drones), ("rovers", spec.rovers)):
        for i, ag in enumerate(agents):
            for key in ("start", "goal"):
                x, y = getattr(ag, key)
                _check(
                    all(map(math.isfinite, (x, y))) and a.contains(x, y),
                    source,
                    f"{group}[{i}].{key}",
                    f"{(x, y)} is outside the arena",
                )
    for j, ob in enumerate(spec.obstacles):
        where = f"obstacles[{j}]"
        _check(
            ob.kind in OBSTACLE_KINDS,
            source,
            f"{where}.kind",
            f"{ob.kind!r} not in {OBSTACLE_KINDS}",
        )
        _check(
            ob.shape in OBSTACLE_SHAPES,
            source,
            f"{where}.shape",
            f"{ob.shape!r} not in {OBSTACLE_SHAPES}",
        )
        _check(
            ob.radius > 0 and min(ob.half_extents) > 0, source, f"{where}.size", "must be positive"
        )
        _check(ob.height_m > 0, source, f"{where}.height", "must be positive")
        if ob.kind == "tall":
            _check(
                ob.height_m > spec.flight_height_m + 0.2,
                source,
                f"{where}.height",
                "a tall obstacle must reach above the flight height + 0.2 m",
            )
        else:
            _check(
                ob.height_m < spec.flight_height_m - 0.3,
                source,
                f"{where}.height",
                "a low obstacle must stay 0.3 m below the flight height",
            )
        _validate_motion(ob.motion, source, f"{where}.motion")
        for group, agents in (("drones", spec.drones), ("rovers", spec.rovers)):
            if group == "drones" and ob.kind == "low":
                continue
            for i, ag in enumerate(agents):
                for key in ("start", "goal"):
                    _check(
                        swept_clearance(ob, getattr(ag, key)) > body_radius,
                        source,
                        where,
                        f"overlaps {group}[{i}].{key} (needs {body_radius} m clearance)",
                    )


def _validate_motion(m: Motion, source: str, where: str) -> None:
    _check(m.kind in MOTION_KINDS, source, f"{where}.kind", f"{m.kind!r} not in {MOTION_KINDS}")
    _check(m.speed >= 0 and math.isfinite(m.speed), source, f"{where}.speed", "must be >= 0")
    need = {"static": 0, "linear": 2, "circular": 1, "waypoints": 2}[m.kind]
    _check(len(m.points) >= need, source, f"{where}.points", f"{m.kind} motion needs {need} points")
    if m.kind == "circular":
        _check(m.radius > 0, source, f"{where}.radius", "circular motion needs radius > 0")


def _check(ok: bool, source: str, field_name: str, message: str) -> None:
    if not ok:
        raise ValueError(f"{source}: field '{field_name}': {message}")
