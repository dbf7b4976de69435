"""Seeded scenario generator: obstacle fields of a given density and motion, paper-sized.

Every layout is a pure function of ``(GeneratorConfig, np.random.Generator)``. Routes run along
x across a 10 m x 6 m arena (8-9 m for the drone, as in the paper's 8-12 m trajectories).
Obstacle radii are drawn from a small set so PyBullet bodies can be pooled across resets.

Families:
- ``static``: tall + low obstacles, none moving.
- ``dynamic``: some obstacles move back and forth across the route slower than the agents
  (``speed_ratio`` < 1), as in the paper's dynamic runs.
- ``failure``: in addition, one tall obstacle *faster* than the agents (``speed_ratio`` > 1)
  sweeps across the route, timed to arrive when the agents do: the case where the paper's
  expert fails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hetswarm_marl.scenarios.spec import (
    LOW_HEIGHT_M,
    MAX_SIZE_M,
    MAX_SPEED_MPS,
    MAX_SPEED_RATIO,
    MAX_TIME_S,
    TALL_HEIGHT_M,
    AgentSpec,
    Arena,
    ObstacleSpec,
    ScenarioSpec,
    check_arena,
    check_fields,
    check_range,
    polyline_distance,
    short_repr,
    swept_gap,
)
from hetswarm_marl.scenarios.team import expand_team
from hetswarm_marl.sim.motion import Motion

RADII_M = (0.15, 0.2, 0.25)
_RADII = np.array(RADII_M)
"""``RADII_M`` as the array ``rng.choice`` makes of it (the same draws, without converting
the tuple on every call)."""
FAMILIES = ("static", "dynamic", "failure")
MAX_GENERATED_OBSTACLES = 500
"""Most tall (and most low) obstacles a generated field may ask for."""


@dataclass(frozen=True)
class GeneratorConfig:
    """Parameters of a generated scenario family (lengths in m, speeds in m/s)."""

    family: str = "dynamic"
    n_tall: int = 12
    """Tall obstacles (block both agents)."""
    n_low: int = 8
    """Low ground obstacles (block rovers only)."""
    n_moving: int = 4
    """How many of the obstacles move (half tall, half low); ignored for ``static``."""
    speed_ratio: float = 0.6
    """Moving obstacles' speed / ``cruise_speed``; for ``failure`` the crossing obstacle's."""
    background_speed_ratio: float = 0.6
    """``failure`` only: speed ratio of the other moving obstacles."""
    cruise_speed: float = 0.4
    """Agents' nominal speed, used to scale obstacle speeds and time crossings."""
    min_gap_m: float = 0.55
    """Minimum free gap between obstacle surfaces (the rover is 0.3 m wide)."""
    start_clearance_m: float = 0.7
    """Minimum clearance of obstacles (including their sweep) from starts and goals."""
    arena: Arena = Arena()
    flight_height_m: float = 1.0
    time_limit_s: float = 60.0
    rover_offset_m: float = 0.5
    """Lateral offset of the rover's start and goal from the drone's."""
    route_y: tuple[float, float] | None = None
    """Fixed (start y, goal y) of the drone's route; drawn at random when None."""

    def __post_init__(self) -> None:
        owner = "GeneratorConfig "
        check_fields(self, owner)
        if self.family not in FAMILIES:
            raise ValueError(f"{owner}field 'family': {short_repr(self.family)} not in {FAMILIES}")
        for name in ("n_tall", "n_low"):
            check_range(getattr(self, name), owner, name, 0, MAX_GENERATED_OBSTACLES)
        check_range(self.n_moving, owner, "n_moving", 0, 2 * MAX_GENERATED_OBSTACLES)
        ratio_lo = 0.0 if self.family != "failure" else 1e-3  # the crossing obstacle must move
        check_range(self.speed_ratio, owner, "speed_ratio", ratio_lo, MAX_SPEED_RATIO)
        check_range(
            self.background_speed_ratio, owner, "background_speed_ratio", 0.0, MAX_SPEED_RATIO
        )
        check_range(self.cruise_speed, owner, "cruise_speed", 0.0, MAX_SPEED_MPS, lo_open=True)
        for name in ("speed_ratio", "background_speed_ratio"):
            speed = getattr(self, name) * self.cruise_speed
            if speed > MAX_SPEED_MPS:
                raise ValueError(
                    f"{owner}field '{name}': obstacles would move at {speed:g} m/s "
                    f"(x cruise_speed); at most {MAX_SPEED_MPS:g}"
                )
        for name in ("min_gap_m", "start_clearance_m"):
            check_range(getattr(self, name), owner, name, 0.0, MAX_SIZE_M)
        self._check_arena(owner)
        check_range(self.time_limit_s, owner, "time_limit_s", 0.0, MAX_TIME_S, lo_open=True)

    def _check_arena(self, owner: str) -> None:
        """The arena, and the flight height, rover offset and route inside it."""
        a = self.arena
        check_arena(a, owner)
        if a.x_max - a.x_min < 2.0 or a.y_max - a.y_min < 2.4 + 2 * abs(self.rover_offset_m):
            raise ValueError(
                f"{owner}field 'arena': {a.x_max - a.x_min:g} m x {a.y_max - a.y_min:g} m is too "
                "small for generated routes (at least 2 m long, 2.4 m + twice the rover offset "
                "wide)"
            )
        check_range(self.flight_height_m, owner, "flight_height_m", 0.2, a.z_max, hi_open=True)
        # generated obstacles have the default heights: validate_scenario's rules for them
        lo, hi = LOW_HEIGHT_M + 0.3, TALL_HEIGHT_M - 0.2
        check_range(
            self.flight_height_m, owner, "flight_height_m", lo, hi, lo_open=True, hi_open=True
        )
        span = a.y_max - a.y_min
        check_range(self.rover_offset_m, owner, "rover_offset_m", -span, span)
        if self.route_y is not None:
            for k, y in enumerate(self.route_y):
                check_range(y, owner, f"route_y[{k}]", a.y_min, a.y_max)


def generate_scenario(
    cfg: GeneratorConfig,
    rng: np.random.Generator,
    name: str = "",
    n_drones: int = 1,
    n_rovers: int = 1,
) -> ScenarioSpec:
    """Draw one scenario of the family ``cfg.family`` for a team of the given size."""
    a = cfg.arena
    y0 = float(rng.uniform(a.y_min + 1.2, a.y_max - 1.2))
    y1 = float(rng.uniform(a.y_min + 1.2, a.y_max - 1.2))
    if cfg.route_y is not None:
        y0, y1 = cfg.route_y
    drone = AgentSpec(start=(a.x_min + 0.7, y0), goal=(a.x_max - 0.7, y1))
    off = cfg.rover_offset_m
    rover = AgentSpec(start=(drone.start[0], y0 - off), goal=(drone.goal[0], y1 - off))
    label = name or f"{cfg.family}-r{cfg.speed_ratio:g}"
    team = expand_team(
        ScenarioSpec(name=label, drones=(drone,), rovers=(rover,), arena=a), n_drones, n_rovers
    )
    keep_clear = [pt for ag in team.drones + team.rovers for pt in (ag.start, ag.goal)]
    placed = _Placed(cfg.min_gap_m)
    movers = _moving_plan(cfg)
    if cfg.family == "failure":
        placed.add(_crossing(cfg, rng, drone, fast=True))
    for kind, n in (("tall", cfg.n_tall), ("low", cfg.n_low)):
        for _ in range(n):
            moving = movers.get(kind, 0) > 0
            ob = _place(cfg, rng, kind, moving, drone, placed, keep_clear)
            if ob is not None:
                placed.add(ob)
                if ob.moving:
                    movers[kind] -= 1
    obstacles = placed.obstacles
    ratio = None if cfg.family == "static" else cfg.speed_ratio
    return ScenarioSpec(
        name=label,
        drones=team.drones,
        rovers=team.rovers,
        obstacles=tuple(obstacles),
        arena=a,
        flight_height_m=cfg.flight_height_m,
        time_limit_s=cfg.time_limit_s,
        family=cfg.family,
        speed_ratio=ratio,
    )


def _moving_plan(cfg: GeneratorConfig) -> dict[str, int]:
    if cfg.family == "static":
        return {"tall": 0, "low": 0}
    n = cfg.n_moving - (1 if cfg.family == "failure" else 0)
    tall = min(cfg.n_tall, (n + 1) // 2)
    return {"tall": tall, "low": min(cfg.n_low, n - tall)}


def _route_point(drone: AgentSpec, f: float) -> tuple[float, float]:
    (sx, sy), (gx, gy) = drone.start, drone.goal
    return (sx + f * (gx - sx), sy + f * (gy - sy))


def _crossing(
    cfg: GeneratorConfig, rng: np.random.Generator, drone: AgentSpec, fast: bool
) -> ObstacleSpec:
    """A tall obstacle sweeping across the route, timed to meet the agents mid-route."""
    f = float(rng.uniform(0.4, 0.6))
    cx, cy = _route_point(drone, f)
    half = 2.0
    speed = cfg.speed_ratio * cfg.cruise_speed
    arrival = f * math.dist(drone.start, drone.goal) / cfg.cruise_speed
    # ping-pong from (cx, cy - half) to (cx, cy + half): centre crossed at s = half (+ 2*half*k)
    direction = 1.0 if rng.uniform() < 0.5 else -1.0
    a, b = (cx, cy - direction * half), (cx, cy + direction * half)
    lap = 4 * half / speed
    phase = (half / speed - arrival) % lap
    phase += float(rng.uniform(-0.15, 0.15)) * half / speed
    radius = 0.25 if fast else float(rng.choice(RADII_M))
    return ObstacleSpec(
        kind="tall",
        position=(cx, cy),
        radius=radius,
        motion=Motion(kind="linear", speed=speed, phase_s=phase, points=(a, b)),
    )


def _place(cfg, rng, kind, moving, drone, placed, keep_clear) -> ObstacleSpec | None:
    if not moving:
        return _place_static(cfg, rng, kind, drone, placed, keep_clear)
    a = cfg.arena
    y_lo, y_hi = a.y_min + 0.4, a.y_max - 0.4
    for _ in range(200):
        radius = float(rng.choice(_RADII))
        # concentrate obstacles around the route, as in the paper's fields
        f = float(rng.uniform(0.12, 0.88))
        rx, ry = _route_point(drone, f)
        y = min(max(ry + float(rng.normal(0.0, 1.0)), y_lo), y_hi)  # np.clip's value
        pos = (rx, y)
        motion = Motion()
        if moving:
            amp = float(rng.uniform(0.8, 1.4))
            ratio = cfg.background_speed_ratio if cfg.family == "failure" else cfg.speed_ratio
            speed = ratio * cfg.cruise_speed
            motion = Motion(
                kind="linear",
                speed=speed,
                phase_s=float(rng.uniform(0.0, 4 * amp / max(speed, 1e-6))),
                points=((rx, y - amp), (rx, y + amp)),
            )
        ob = ObstacleSpec(kind=kind, position=pos, radius=radius, motion=motion)
        if _fits(ob, placed, keep_clear, cfg):
            return ob
    return None


def _place_static(cfg, rng, kind, drone, placed, keep_clear, batch: int = 64, tries: int = 4):
    """Static obstacle: draw candidates in batches and test them all at once (vectorised)."""
    a = cfg.arena
    (sx, sy), (gx, gy) = drone.start, drone.goal
    segs, seg_r, seg_need = placed.segments()
    keep = np.asarray(keep_clear, float)
    for _ in range(tries):
        radius = rng.choice(_RADII, batch)
        f = rng.uniform(0.12, 0.88, batch)
        x = sx + f * (gx - sx)
        y = np.clip(sy + f * (gy - sy) + rng.normal(0.0, 1.0, batch), a.y_min + 0.4, a.y_max - 0.4)
        c = np.stack([x, y], axis=1)
        ok = (x >= a.x_min + radius) & (x <= a.x_max - radius)
        ok &= (y >= a.y_min + radius) & (y <= a.y_max - radius)
        d_keep = np.linalg.norm(c[:, None, :] - keep[None, :, :], axis=-1).min(axis=1) - radius
        ok &= d_keep >= cfg.start_clearance_m
        if len(segs):
            d = _point_segment_distances(c, segs) - radius[:, None] - seg_r[None, :]
            ok &= (d >= seg_need[None, :]).all(axis=1)
        hits = np.flatnonzero(ok)
        if hits.size:
            i = int(hits[0])
            return ObstacleSpec(
                kind=kind, position=(float(x[i]), float(y[i])), radius=float(radius[i])
            )
    return None


class _Placed:
    """The obstacles placed so far, with what every placement test reads of them, kept as
    they are added: each one's swept path as segments (S, 2, 2) with its bounding radius and
    the gap a static newcomer needs (``min_gap_m``, 0.1 m beside a mover), and its reach."""

    def __init__(self, min_gap_m: float):
        self.min_gap_m = min_gap_m
        self.obstacles: list[ObstacleSpec] = []
        self.reach: list[float] = []
        self._segs: list[tuple] = []
        self._radii: list[float] = []
        self._need: list[float] = []

    def add(self, ob: ObstacleSpec) -> None:
        pts = ob.motion.swept_points(ob.position)
        pairs = list(zip(pts, pts[1:], strict=False)) or [(pts[0], pts[0])]
        for p0, p1 in pairs:
            self._segs.append((p0, p1))
            self._radii.append(ob.bounding_radius)
            self._need.append(0.1 if ob.moving else self.min_gap_m)
        self.obstacles.append(ob)
        self.reach.append(_reach(ob))

    def segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Segments (S, 2, 2), their obstacles' bounding radii (S,) and required gaps (S,)."""
        return (
            np.asarray(self._segs, float).reshape(-1, 2, 2),
            np.asarray(self._radii),
            np.asarray(self._need),
        )


def _point_segment_distances(c: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distances (M, S) from points (M, 2) to segments (S, 2, 2)."""
    a, b = segs[:, 0, :], segs[:, 1, :]
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    ap = c[:, None, :] - a[None, :, :]
    f = np.clip(np.einsum("msj,sj->ms", ap, ab) / denom[None, :], 0.0, 1.0)
    closest = a[None, :, :] + f[..., None] * ab[None, :, :]
    return np.linalg.norm(c[:, None, :] - closest, axis=-1)


def _fits(ob: ObstacleSpec, placed: _Placed, keep_clear, cfg: GeneratorConfig) -> bool:
    a = cfg.arena
    pts = ob.motion.swept_points(ob.position)
    for p in pts:
        if not a.contains(p[0], p[1], margin=ob.radius):
            return False
    bound = ob.bounding_radius  # swept_clearance(ob, p), with the swept path taken once
    if any(polyline_distance(pts, (p,)) - bound < cfg.start_clearance_m for p in keep_clear):
        return False
    reach = _reach(ob)
    for other, other_reach in zip(placed.obstacles, placed.reach, strict=True):
        # moving obstacles may pass near others, but never through one
        need = 0.1 if (ob.moving or other.moving) else cfg.min_gap_m
        if math.dist(ob.position, other.position) > reach + other_reach + need:
            continue  # cheap reject: their swept discs are apart
        if swept_gap(ob, other) < need:
            return False
    return True


def _reach(ob: ObstacleSpec) -> float:
    """Radius around ``ob.position`` that contains everything the obstacle can cover."""
    pts = ob.motion.swept_points(ob.position)
    return max(math.dist(ob.position, p) for p in pts) + ob.bounding_radius


def family_config(family: str, **overrides) -> GeneratorConfig:
    """The default ``GeneratorConfig`` of a family, with overrides."""
    base = {
        "static": GeneratorConfig(family="static", n_tall=12, n_low=8, n_moving=0),
        "dynamic": GeneratorConfig(family="dynamic"),
        "failure": GeneratorConfig(family="failure", speed_ratio=2.0),
    }
    if not isinstance(family, str) or family not in base:
        raise ValueError(f"unknown scenario family {family!r:.80}; valid: {sorted(base)}")
    return replace(base[family], **overrides)
