"""Scenario data: arena, agents' starts and goals, obstacles, time limit.

A scenario is plain data (frozen dataclasses). ``validate_scenario`` checks every field's type,
finiteness and range, then the geometry, and raises ``ValueError`` naming the field (and the
file, when loaded from one).

Obstacle kinds:
- ``tall``: taller than the flight height; blocks drones and rovers.
- ``low``: below the flight height; blocks rovers only (drones fly over).
Shapes: ``cylinder`` (``radius``) or axis-aligned ``box`` (``half_extents`` x, y).

This module also holds the generic, annotation-driven value checks (``check_fields``,
``check_value``, ``check_range``, ``short_repr``) that every config dataclass of the package uses
(``hetswarm_marl.config`` re-exports them): it is the lowest layer both scenarios and configs
import.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import reprlib
import sys
import types
import typing
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hetswarm_marl.sim.motion import MAX_MOTION_POINTS, MOTION_KINDS, Motion

OBSTACLE_KINDS = ("tall", "low")
OBSTACLE_SHAPES = ("cylinder", "box")

# Ranges of scenario values: anything beyond is a mistake (or an attack), never a field.
MAX_COORD_M = 1e4
"""Arena bounds, positions and motion points: |value| <= 10 km."""
MAX_SIZE_M = 1e3
"""Radii, half extents, heights, arena.z_max, circle radius, goal tolerance (m)."""
MAX_TIME_S = 1e5
"""Episode time limit (s): 27.8 h of simulated time, 4.8 M control steps at 48 Hz."""
MAX_PHASE_S = 1e7
"""|Motion phase| (s)."""
MAX_SPEED_MPS = 100.0
"""Obstacle speed (m/s)."""
MAX_SPEED_RATIO = 100.0
MAX_YAW_RAD = 2 * math.pi
"""|start_yaw| (rad): a larger value is most likely degrees."""
MAX_NAME_CHARS = 200
MAX_AGENTS = 64
MAX_OBSTACLES = 1000
MAX_TOTAL_MOTION_POINTS = 16_384
"""Most motion points of all obstacles together: about what a scenario file within the
loader's node limit can hold. More (up to 1,000 x 256) took seconds to validate."""
MIN_MOTION_LENGTH_M = 1e-3
"""Smallest circular-motion radius, and smallest non-zero linear or waypoint segment (m): the
motion divides by it, and a sub-millimetre one is a typo (a subnormal one overflows to inf)."""

TALL_HEIGHT_M = 2.5
"""Default height of a tall obstacle (m): the flight height must stay 0.2 m below it."""
LOW_HEIGHT_M = 0.3
"""Default height of a low obstacle (m): the flight height must stay 0.3 m above it."""

DRONE_RADIUS_M = 0.06
"""Footprint radius of the default drone (``QuadrotorParams.collision_radius``, m)."""
ROVER_RADIUS_M = 0.5 * math.hypot(0.36, 0.26)
"""Footprint radius of the default rover (``RoverParams.body_radius``: its chassis corners, m).
Two agents of one kind whose starts (or goals) are no more than twice this apart overlap."""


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
        return TALL_HEIGHT_M if self.kind == "tall" else LOW_HEIGHT_M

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
    drones: tuple[AgentSpec, ...] = field(metadata={"max_items": MAX_AGENTS})
    rovers: tuple[AgentSpec, ...] = field(metadata={"max_items": MAX_AGENTS})
    obstacles: tuple[ObstacleSpec, ...] = field(default=(), metadata={"max_items": MAX_OBSTACLES})
    arena: Arena = field(default_factory=Arena)
    flight_height_m: float = 1.0
    time_limit_s: float = 60.0
    goal_tolerance_m: float = 0.3
    family: str = "custom"
    """Free label ("static", "dynamic", "failure", ...) used by suites and reports."""
    speed_ratio: float | None = None
    """For generated dynamic scenarios: fastest obstacle speed / agents' cruise speed."""

    def precheck_limits(self, owner: str, prefix: str) -> None:
        """Limits over several fields, before ``check_fields`` checks any item: the motion
        points of all obstacles together (``MAX_TOTAL_MOTION_POINTS``)."""
        _check_total_motion_points(self, owner, prefix)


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


def _check_total_motion_points(spec: ScenarioSpec, owner: str, prefix: str = "") -> None:
    """``ValueError`` if the obstacles' motions hold more than ``MAX_TOTAL_MOTION_POINTS``
    points together, counted before any is checked (a tuple over its own limits is left to
    ``check_fields``, which names it)."""
    obstacles = spec.obstacles
    if not isinstance(obstacles, tuple | list) or len(obstacles) > MAX_OBSTACLES:
        return
    counts = []
    for ob in obstacles:
        points = getattr(getattr(ob, "motion", None), "points", None)
        counts.append(len(points) if isinstance(points, tuple | list) else 0)
    if max(counts, default=0) <= MAX_MOTION_POINTS and sum(counts) > MAX_TOTAL_MOTION_POINTS:
        where = f"{prefix}.obstacles" if prefix else "obstacles"
        raise ValueError(
            f"{owner}field '{where}': {sum(counts)} motion points in all; at most "
            f"{MAX_TOTAL_MOTION_POINTS}"
        )


def validate_scenario(
    spec: ScenarioSpec,
    source: str = "<scenario>",
    body_radius: float = 0.3,
    *,
    drone_radius: float = DRONE_RADIUS_M,
    rover_radius: float = ROVER_RADIUS_M,
) -> None:
    """Raise ``ValueError`` naming ``source`` and the field if the scenario is inconsistent:
    a value of the wrong type, NaN or inf, out of its range, or a geometry that cannot work.

    ``body_radius``: clearance every start and goal needs from obstacles (m).
    ``drone_radius``/``rover_radius``: the vehicles' footprint radii (m); two drones (or two
    rovers) must start, and have goals, more than twice that apart."""
    owner = f"{source}: "
    if not isinstance(spec, ScenarioSpec):
        raise ValueError(f"{owner}expected a ScenarioSpec, got {short_repr(spec)}")
    check_fields(spec, owner)
    _check_scenario_ranges(spec, source)
    a = spec.arena
    _check(a.x_max > a.x_min and a.y_max > a.y_min, source, "arena", "max must exceed min")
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
                    a.contains(x, y),
                    source,
                    f"{group}[{i}].{key}",
                    f"{(x, y)} is outside the arena",
                )
    _check_goal_tolerance(spec, source)
    for group, agents, radius in (
        ("drones", spec.drones, drone_radius),
        ("rovers", spec.rovers, rover_radius),
    ):
        _check_routes(agents, group, spec.goal_tolerance_m, source)
        _check_spacing(agents, group, radius, source)
    for j, ob in enumerate(spec.obstacles):
        _validate_obstacle(spec, ob, source, f"obstacles[{j}]", body_radius)


def check_arena(arena: Arena, owner: str, where: str = "arena") -> None:
    """Type, finiteness and range of every arena bound; ``max`` above ``min``."""
    check_value(arena, Arena, where, owner)
    for name in ("x_min", "x_max", "y_min", "y_max"):
        check_range(getattr(arena, name), owner, f"{where}.{name}", -MAX_COORD_M, MAX_COORD_M)
    check_range(arena.z_max, owner, f"{where}.z_max", 0.0, MAX_SIZE_M, lo_open=True)
    if not (arena.x_max > arena.x_min and arena.y_max > arena.y_min):
        raise ValueError(f"{owner}field '{where}': max must exceed min")


def _check_scenario_ranges(spec: ScenarioSpec, source: str) -> None:
    owner = f"{source}: "
    _check_text(spec.name, owner, "name", MAX_NAME_CHARS, allow_empty=False)
    _check_text(spec.family, owner, "family", MAX_NAME_CHARS)
    check_arena(spec.arena, owner)
    check_range(spec.time_limit_s, owner, "time_limit_s", 0.0, MAX_TIME_S, lo_open=True)
    check_range(spec.goal_tolerance_m, owner, "goal_tolerance_m", 0.0, MAX_SIZE_M, lo_open=True)
    check_range(spec.flight_height_m, owner, "flight_height_m", 0.0, MAX_SIZE_M, lo_open=True)
    if spec.speed_ratio is not None:
        check_range(spec.speed_ratio, owner, "speed_ratio", 0.0, MAX_SPEED_RATIO)
    for group, agents in (("drones", spec.drones), ("rovers", spec.rovers)):
        _check(len(agents) <= MAX_AGENTS, source, group, f"more than {MAX_AGENTS} agents")
        for i, ag in enumerate(agents):
            where = f"{group}[{i}]"
            _check_xy(ag.start, owner, f"{where}.start")
            _check_xy(ag.goal, owner, f"{where}.goal")
            check_range(ag.start_yaw, owner, f"{where}.start_yaw", -MAX_YAW_RAD, MAX_YAW_RAD)
    n = len(spec.obstacles)
    _check(n <= MAX_OBSTACLES, source, "obstacles", f"{n} obstacles; at most {MAX_OBSTACLES}")
    for j, ob in enumerate(spec.obstacles):
        _check_obstacle_ranges(ob, owner, f"obstacles[{j}]")


def _check_obstacle_ranges(ob: ObstacleSpec, owner: str, where: str) -> None:
    _check_xy(ob.position, owner, f"{where}.position")
    check_range(ob.radius, owner, f"{where}.radius", 0.0, MAX_SIZE_M, lo_open=True)
    for k, h in enumerate(ob.half_extents):
        check_range(h, owner, f"{where}.half_extents[{k}]", 0.0, MAX_SIZE_M, lo_open=True)
    if ob.height is not None:
        check_range(ob.height, owner, f"{where}.height", 0.0, MAX_SIZE_M, lo_open=True)
    m, mw = ob.motion, f"{where}.motion"
    check_range(m.speed, owner, f"{mw}.speed", 0.0, MAX_SPEED_MPS)
    check_range(m.phase_s, owner, f"{mw}.phase_s", -MAX_PHASE_S, MAX_PHASE_S)
    check_range(m.radius, owner, f"{mw}.radius", 0.0, MAX_SIZE_M)
    if len(m.points) > MAX_MOTION_POINTS:
        raise ValueError(f"{owner}field '{mw}.points': more than {MAX_MOTION_POINTS} points")
    for k, p in enumerate(m.points):
        _check_xy(p, owner, f"{mw}.points[{k}]")


def _check_xy(xy: tuple[float, float], owner: str, where: str) -> None:
    for k, v in enumerate(xy):
        check_range(v, owner, f"{where}[{k}]", -MAX_COORD_M, MAX_COORD_M)


def _check_text(value: str, owner: str, where: str, max_chars: int, allow_empty=True) -> None:
    if len(value) > max_chars or (not value and not allow_empty):
        size = "empty" if not value else f"{len(value)} characters long"
        raise ValueError(
            f"{owner}field '{where}': {short_repr(value)} is {size}; "
            f"must have 1 to {max_chars} characters"
        )


def _check_goal_tolerance(spec: ScenarioSpec, source: str) -> None:
    """A tolerance spanning the arena would count every position as arrived."""
    diagonal = spec.arena.diagonal
    _check(
        spec.goal_tolerance_m < diagonal,
        source,
        "goal_tolerance_m",
        f"{spec.goal_tolerance_m:g} m spans the whole arena (diagonal {diagonal:.3g} m): every "
        "position would count as arrived",
    )


def _agent_name(group: str, i: int) -> str:
    """``("rovers", 3)`` -> ``rover_3`` (the env's agent id)."""
    return f"{group[:-1]}_{i}"


def _fmt_xy(xy: tuple[float, float]) -> str:
    return f"({xy[0]:.4g}, {xy[1]:.4g})"


def _check_routes(agents: tuple[AgentSpec, ...], group: str, tolerance: float, source: str) -> None:
    """A goal within the goal tolerance of the start counts as reached before any step."""
    for i, ag in enumerate(agents):
        route = math.dist(ag.start, ag.goal)
        _check(
            route > tolerance,
            source,
            f"{group}[{i}].goal",
            f"{_fmt_xy(ag.goal)} is {route:.3g} m from the start; it must be more than "
            f"goal_tolerance_m ({tolerance:g} m) away, or {_agent_name(group, i)} starts at "
            "its goal",
        )


def _check_spacing(agents: tuple[AgentSpec, ...], group: str, radius: float, source: str) -> None:
    """No two agents of one kind start (or have goals) with overlapping footprints."""
    need = 2.0 * radius
    for key in ("start", "goal"):
        for i, ag in enumerate(agents):
            xy = getattr(ag, key)
            for j in range(i):
                d = math.dist(xy, getattr(agents[j], key))
                _check(
                    d > need,
                    source,
                    f"{group}[{i}].{key}",
                    f"{_fmt_xy(xy)} is {d:.3g} m from {group}[{j}].{key}: "
                    f"{_agent_name(group, j)} and {_agent_name(group, i)} would overlap "
                    f"(footprints of radius {radius:.3g} m need more than {need:.3g} m)",
                )


def _validate_obstacle(
    spec: ScenarioSpec, ob: ObstacleSpec, source: str, where: str, body_radius: float
) -> None:
    _check(
        ob.kind in OBSTACLE_KINDS,
        source,
        f"{where}.kind",
        f"{short_repr(ob.kind)} not in {OBSTACLE_KINDS}",
    )
    _check(
        ob.shape in OBSTACLE_SHAPES,
        source,
        f"{where}.shape",
        f"{short_repr(ob.shape)} not in {OBSTACLE_SHAPES}",
    )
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
    points = [
        (f"{group}[{i}].{key}", getattr(ag, key))
        for group, agents in (("drones", spec.drones), ("rovers", spec.rovers))
        if not (group == "drones" and ob.kind == "low")
        for i, ag in enumerate(agents)
        for key in ("start", "goal")
    ]
    near = _near_sweep(ob, [xy for _, xy in points], body_radius + CLEARANCE_SCREEN_M)
    for (label, xy), maybe in zip(points, near, strict=True):
        if maybe:  # the exact check decides; the screen only skips points clearly clear
            _check(
                swept_clearance(ob, xy) > body_radius,
                source,
                where,
                f"overlaps {label} (needs {body_radius} m clearance)",
            )


CLEARANCE_SCREEN_M = 1e-6
"""Margin of the vectorised screen of ``_near_sweep`` over its rounding (~1e-12 m here)."""


def _near_sweep(ob: ObstacleSpec, xys: list[tuple[float, float]], clearance: float) -> np.ndarray:
    """Which points may lie within ``clearance`` of the obstacle's sweep (``swept_clearance``
    of all of them at once, in numpy: the pure-Python one costs obstacles x agents x motion
    points segment tests)."""
    if not xys:
        return np.zeros(0, bool)
    sweep = np.asarray(ob.motion.swept_points(ob.position), float)
    a, b = (sweep[:-1], sweep[1:]) if len(sweep) > 1 else (sweep, sweep)
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    ap = np.asarray(xys, float)[:, None, :] - a[None, :, :]
    safe = np.where(denom > 0, denom, 1.0)
    f = np.where(denom > 0, np.clip(np.einsum("psj,sj->ps", ap, ab) / safe, 0.0, 1.0), 0.0)
    gap = ap - f[..., None] * ab[None, :, :]
    dist = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1)
    return dist - ob.bounding_radius <= clearance


def _validate_motion(m: Motion, source: str, where: str) -> None:
    _check(
        m.kind in MOTION_KINDS,
        source,
        f"{where}.kind",
        f"{short_repr(m.kind)} not in {MOTION_KINDS}",
    )
    need = {"static": 0, "linear": 2, "circular": 1, "waypoints": 2}[m.kind]
    _check(len(m.points) >= need, source, f"{where}.points", f"{m.kind} motion needs {need} points")
    if m.kind == "circular":
        _check(
            m.radius >= MIN_MOTION_LENGTH_M,
            source,
            f"{where}.radius",
            f"{short_repr(m.radius)} m; circular motion needs a radius of at least "
            f"{MIN_MOTION_LENGTH_M:g} m",
        )
    elif m.kind in ("linear", "waypoints"):
        _check_segments(m, source, where)


def _check_segments(m: Motion, source: str, where: str) -> None:
    """Every segment of a linear or waypoint motion is zero (a rest) or at least
    ``MIN_MOTION_LENGTH_M`` long."""
    pts = m.points[:2] if m.kind == "linear" else m.points
    n = len(pts) - 1 if m.kind == "linear" else len(pts)
    for k in range(n):
        a, b = pts[k], pts[(k + 1) % len(pts)]
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        _check(
            length == 0.0 or length >= MIN_MOTION_LENGTH_M,
            source,
            f"{where}.points[{(k + 1) % len(pts)}]",
            f"{length:.3g} m from points[{k}]; a segment is 0 (no motion) or at least "
            f"{MIN_MOTION_LENGTH_M:g} m long",
        )


def _check(ok: bool, source: str, field_name: str, message: str) -> None:
    if not ok:
        raise ValueError(f"{source}: field '{field_name}': {message}")


# ---------------------------------------------------------------------------- value checks
# Generic, annotation-driven checks shared by the scenario data and every config dataclass.

MAX_ABS = 1e9
"""Largest magnitude any numeric field may have (a field-specific range is usually tighter)."""
MAX_TEXT_CHARS = 4096
MAX_ITEMS = 100_000
REPR_CHARS = 80
"""Longest value formatted into an error message."""

_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxstring = REPR_CHARS
_REPR.maxother = REPR_CHARS
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = _REPR.maxfrozenset = 4
_PLAIN_TYPES = (str, bytes, float, bool, type(None), list, tuple, dict, set, frozenset)


class OversizedInteger:
    """What the file loaders put in place of an integer literal too long to be any value (a
    bare ``int()`` of it would be slow, or stopped by Python's digit limit); every check
    rejects it, naming the field."""

    def __init__(self, digits: int):
        self.digits = digits

    def __repr__(self) -> str:
        return f"<integer literal of {self.digits} digits>"


def short_repr(value: Any, limit: int = REPR_CHARS) -> str:
    """A bounded repr for error messages: never expands a huge, deep or aliased value."""
    if isinstance(value, int) and not isinstance(value, bool):
        digits = int(value.bit_length() * math.log10(2)) + 1
        text = repr(value) if digits <= 40 else f"<integer of about {digits} digits>"
    elif isinstance(value, _PLAIN_TYPES):
        text = _REPR.repr(value)
    elif isinstance(value, numbers.Number | OversizedInteger):
        text = repr(value)
    else:
        text = f"<{type(value).__name__} object>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_integer(value: Any) -> bool:
    """An int (or numpy integer), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_real(value: Any) -> bool:
    """An int or float (or numpy number), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_range(
    value: float,
    owner: str,
    where: str,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> None:
    """``value`` (already a real number) lies in the interval; else ``ValueError`` naming it."""
    if not is_real(value):
        raise ValueError(f"{owner}field '{where}': expected a number, got {short_repr(value)}")
    if not is_integer(value) and not math.isfinite(value):
        raise ValueError(f"{owner}field '{where}': must be finite, got {value}")
    below = value <= lo if lo_open else value < lo
    above = value >= hi if hi_open else value > hi
    if below or above:
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ValueError(f"{owner}field '{where}': {short_repr(value)} is outside {interval}")


MAX_SEED = 2**128 - 1


def check_seed(seed: Any, owner: str = "", where: str = "seed") -> None:
    """A random seed: an integer (not a bool) in ``[0, 2**128)``."""
    if not is_integer(seed):
        raise ValueError(f"{owner}'{where}': expected an integer seed, got {short_repr(seed)}")
    if not 0 <= seed <= MAX_SEED:
        raise ValueError(
            f"{owner}'{where}': {short_repr(seed)} is not a seed (integers in [0, 2**128))"
        )


def check_fields(obj: Any, owner: str = "", prefix: str = "") -> None:
    """Check every field of the dataclass instance ``obj`` against its type annotation.

    ``int`` fields take integers but not bools; ``float`` fields take ints and floats but not
    bools, and must be finite; both are bounded by ``MAX_ABS``. ``str`` fields take strings of
    at most ``MAX_TEXT_CHARS``; ``bool`` fields take bools only; ``X | None`` also takes None;
    ``tuple[...]`` fields take tuples of the given length (or any length for ``tuple[X, ...]``)
    whose items are checked in turn; ``dict[K, V]`` fields take dicts; dataclass-typed fields take
    instances of that class and are checked field by field. A field whose metadata has
    ``max_items`` takes at most that many items, counted before any item is checked (so a
    huge tuple fails at once); a dataclass with a ``precheck_limits(owner, prefix)`` method has
    it called first, for limits over several fields. Errors are ``ValueError``
    ``"{owner}field '{prefix}.{name}': ..."``; call it first thing in ``__post_init__``.
    """
    precheck = getattr(obj, "precheck_limits", None)
    if precheck is not None:
        precheck(owner, prefix)
    limits = _field_limits(type(obj))
    for name, tp in _field_types(type(obj)).items():
        value, where = getattr(obj, name), f"{prefix}.{name}" if prefix else name
        limit = limits.get(name)
        if limit is not None and isinstance(value, tuple | list) and len(value) > limit:
            raise ValueError(f"{owner}field '{where}': {len(value)} items; at most {limit}")
        check_value(value, tp, where, owner)


def check_value(value: Any, tp: Any, where: str, owner: str = "") -> None:
    """Check one value against a type annotation (see ``check_fields``)."""
    problem = _problem(value, tp, where, owner)
    if problem is not None:
        raise ValueError(f"{owner}field '{where}': {problem}")


def _problem(value: Any, tp: Any, where: str, owner: str) -> str | None:
    origin = typing.get_origin(tp)
    if origin is typing.Union or origin is types.UnionType:
        return _union_problem(value, typing.get_args(tp), where, owner)
    if tp is Any or tp is object:
        return None
    if tp is bool:
        return (
            None if isinstance(value, bool) else f"expected true or false, got {short_repr(value)}"
        )
    if tp is int:
        return _number_problem(value, integer=True)
    if tp is float:
        return _number_problem(value, integer=False)
    if tp is str:
        return _text_problem(value)
    if origin is tuple:
        return _tuple_problem(value, typing.get_args(tp), where, owner)
    if origin is dict:
        return _dict_problem(value, typing.get_args(tp), where, owner)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if not isinstance(value, tp):
            return f"expected {_a(tp.__name__)}, got {short_repr(value)}"
        check_fields(value, owner, where)
        return None
    if isinstance(tp, type) and not isinstance(value, tp):
        return f"expected {_a(tp.__name__)}, got {short_repr(value)}"
    return None


def _a(name: str) -> str:
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


def _number_problem(value: Any, integer: bool) -> str | None:
    ok = is_integer(value) if integer else is_real(value)
    if not ok:
        kind = "an integer" if integer else "a number"
        return f"expected {kind}, got {short_repr(value)}"
    if not integer and not is_integer(value) and not math.isfinite(value):
        return f"must be finite, got {value}"
    if abs(value) > MAX_ABS:
        return f"magnitude of {short_repr(value)} is absurd (above {MAX_ABS:g})"
    return None


def _text_problem(value: Any) -> str | None:
    if not isinstance(value, str):
        return f"expected a string, got {short_repr(value)}"
    if len(value) > MAX_TEXT_CHARS:
        return f"string of {len(value)} characters (at most {MAX_TEXT_CHARS})"
    return None


def _union_problem(value: Any, args: tuple, where: str, owner: str) -> str | None:
    if value is None and type(None) in args:
        return None
    members = [a for a in args if a is not type(None)]
    if len(members) == 1:
        return _problem(value, members[0], where, owner)
    for member in members:
        if _shape_matches(value, member):
            return _problem(value, member, where, owner)
    names = ", ".join(_type_name(m) for m in args)
    return f"expected one of {names}, got {short_repr(value)}"


def _shape_matches(value: Any, tp: Any) -> bool:
    if tp is int:
        return is_integer(value)
    if tp is float:
        return is_real(value)
    origin = typing.get_origin(tp) or tp
    return isinstance(origin, type) and isinstance(value, origin)


def _type_name(tp: Any) -> str:
    return "None" if tp is type(None) else getattr(tp, "__name__", str(tp))


def _tuple_problem(value: Any, args: tuple, where: str, owner: str) -> str | None:
    if not isinstance(value, tuple):
        return f"expected a tuple, got {short_repr(value)}"
    if len(args) == 2 and args[1] is Ellipsis:
        if len(value) > MAX_ITEMS:
            return f"{len(value)} items; at most {MAX_ITEMS}"
        item_types = [args[0]] * len(value)
    elif args:
        if len(value) != len(args):
            return f"expected {len(args)} items, got {len(value)}: {short_repr(value)}"
        item_types = list(args)
    else:
        return None
    for k, (item, item_tp) in enumerate(zip(value, item_types, strict=True)):
        check_value(item, item_tp, f"{where}[{k}]", owner)
    return None


def _dict_problem(value: Any, args: tuple, where: str, owner: str) -> str | None:
    if not isinstance(value, dict):
        return f"expected a mapping, got {short_repr(value)}"
    if len(value) > MAX_ITEMS:
        return f"{len(value)} items; at most {MAX_ITEMS}"
    if len(args) == 2:
        for k, v in value.items():
            check_value(k, args[0], f"{where} key", owner)
            key = k if isinstance(k, str) and len(k) <= REPR_CHARS else f"[{short_repr(k)}]"
            check_value(v, args[1], f"{where}.{key}", owner)
    return None


@functools.cache
def _field_limits(cls: type) -> dict[str, int]:
    """``max_items`` of ``cls``'s dataclass fields that declare one in their metadata."""
    return {
        f.name: f.metadata["max_items"]
        for f in dataclasses.fields(cls)
        if "max_items" in f.metadata
    }


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    """Resolved annotations of ``cls``'s dataclass fields (unresolvable ones: ``Any``)."""
    try:
        hints = typing.get_type_hints(cls)
    except (NameError, TypeError):
        hints = {}
        namespace = vars(sys.modules[cls.__module__])
        for f in dataclasses.fields(cls):
            try:
                hints[f.name] = eval(f.type, namespace) if isinstance(f.type, str) else f.type
            except Exception:  # an annotation only a type checker can resolve
                hints[f.name] = Any
    return {f.name: hints.get(f.name, Any) for f in dataclasses.fields(cls)}
