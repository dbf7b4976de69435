"""Episode metrics: pure functions of a recorded trajectory (shared by the env and ``eval``).

Positions are arrays ``(T, 2)`` or ``(T, 3)`` in metres, sampled every ``dt`` seconds (``times``
holds the sample times); only x and y enter the planar metrics (clearance, deviation, link).
Moving obstacles are posed at each sample's time. ``docs/architecture.md`` ("Metrics") repeats
these definitions.

Clearance (per agent, over the obstacles it must avoid: drones tall ones, rovers both kinds):

- ``min_clearance_m``, centre-to-surface: the smallest planar distance from the agent's centre
  to an obstacle's surface (negative inside), the quantity the env reports in its infos.
- ``min_clearance_body_m``, body-to-surface: the same from the agent's collision footprint
  (``Footprint``: rover chassis rectangle plus its driven wheels, turned by the recorded
  heading; drone the disc of its collision radius). 0 means touching. Where no heading was
  recorded the footprint's enclosing circle stands in (a lower bound).

Deviation (Table I of the paper):

- ``deviation_planned_m`` (``_max_m``): distance between the agent's actual and planned
  position at each sample where its policy exposed a plan (the expert rover's plan is the
  impedance-link reference point: where it would be without ground-obstacle deflection).
- ``deviation_planned_near_low_m``: the same over the samples near a low obstacle (within
  ``NEAR_LOW_M`` of its surface: the deflection region and a margin).
- ``deviation_from_leader_route_m`` (``_max_m``, ``_near_low_m``): distance from the rover to
  the leader's route; it *includes* the formation offset (0.5 m for the expert). Records before
  this name called it ``deviation_m`` / ``deviation_near_low_m`` (1 m region).
- ``disconnected_share``: share of the rover's samples with ``link_state`` 1 (linked to a
  ground obstacle, disconnected from the leader), when its policy reports it.

Speed: ``mean_speed_mps``, ``max_speed_mps``; ``speed_near_obstacles_mps`` and
``speed_away_mps`` compare cruising speed within ``NEAR_TALL_M`` (drones) / ``NEAR_LOW_M``
(rovers) of an obstacle's surface with cruising speed elsewhere (cruising: farther than
``CRUISE_EXCLUDE_M`` from the agent's start and goal).

Outcome: ``completion_time_s`` (the team's: every agent at its goal), ``arrival_time_s`` (an
agent's first sample within the goal tolerance), ``leader_arrival_time_s`` (the drones':
the last of their arrival times; Table II), ``collision_agent`` / ``collision_kind`` (first
contact), ``collision_obstacle_speed_mps`` (speed of the obstacle of that kind nearest to the
colliding agent at that sample) and ``failure_cause`` (``FAILURE_CAUSES``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hetswarm_marl.scenarios.generator import GeneratorConfig
from hetswarm_marl.scenarios.spec import ObstacleSpec

NEAR_LOW_M = 0.75
"""Region "near a low obstacle" (m from its surface): the expert's deflection radius r_imp
(0.65 m, the paper group's value) plus 0.10 m."""
NEAR_TALL_M = 0.45
"""Region "near an obstacle" for drones (m from its surface): the APF influence distance
d_safe (the paper group's 0.45 m), where the repulsion acts."""
CRUISE_EXCLUDE_M = 1.0
"""Speed comparisons leave out samples this close (m) to the agent's start or goal (take-off,
acceleration, arrival and waiting at the goal)."""
PATH_SPACING_M = 0.02
"""Vertex spacing of the leader's route when measuring deviations from it (see simplify_path)."""
FAST_OBSTACLE_MPS = GeneratorConfig.cruise_speed
"""An obstacle faster than this (m/s; the agents' cruise speed, 0.4) is a fast obstacle."""
FAILURE_CAUSES = (
    "fast_obstacle",
    "moving_obstacle",
    "static_obstacle",
    "obstacle",
    "agent",
    "ground",
    "out_of_arena",
    "time_out",
    "link_broken",
    "no_plan",
    "other",
)
"""Why an episode failed (``failure_cause``): a collision with an obstacle faster than
``FAST_OBSTACLE_MPS``, a slower moving one, a static one (``obstacle``: records without the
obstacle's speed), another agent or the ground; leaving the arena; the time limit; the link
breaking; no plan found (CBS); anything else."""
_OBSTACLE_KINDS = ("tall", "low")
_AGENT_KINDS = ("drone", "rover")
_REASON_CAUSES = {
    "out_of_arena": "out_of_arena",
    "time_limit": "time_out",
    "link_broken": "link_broken",
    "no_plan": "no_plan",
}


@dataclass(frozen=True)
class Stats:
    """Mean and maximum of a series (``None`` when the series is empty); ``n`` samples."""

    mean: float | None
    max: float | None
    n: int


@dataclass(frozen=True)
class Collision:
    """The first collision of an episode: who, with what, at which sample."""

    agent: str
    kind: str
    step: int


@dataclass(frozen=True)
class Footprint:
    """An agent's collision outline seen from above, in its body frame (x forward, y left): a
    rectangle of half sizes (``half_length``, ``half_width``) centred on the agent's position
    (none if either is 0) and discs ``(x, y, radius)``."""

    half_length: float = 0.0
    half_width: float = 0.0
    discs: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        sizes = (self.half_length, self.half_width, *(d[2] for d in self.discs))
        if any(not math.isfinite(s) or s < 0 for s in sizes):
            raise ValueError(f"Footprint: sizes must be finite and >= 0, got {self}")
        if not self.has_rectangle and not self.discs:
            raise ValueError("Footprint: needs a rectangle or at least one disc")

    @property
    def has_rectangle(self) -> bool:
        return self.half_length > 0 and self.half_width > 0

    @property
    def radius(self) -> float:
        """Radius of the enclosing circle about the agent's position (m)."""
        r = math.hypot(self.half_length, self.half_width) if self.has_rectangle else 0.0
        return max([r, *(math.hypot(x, y) + rad for x, y, rad in self.discs)])

    @property
    def round(self) -> bool:
        """A single disc about the agent's position: the heading does not matter."""
        return not self.has_rectangle and all(x == 0 and y == 0 for x, y, _ in self.discs)

    def to_dict(self) -> dict[str, Any]:
        return {
            "half_length": self.half_length,
            "half_width": self.half_width,
            "discs": [list(d) for d in self.discs],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Footprint:
        discs = tuple((float(x), float(y), float(r)) for x, y, r in data.get("discs", ()))
        return cls(float(data["half_length"]), float(data["half_width"]), discs)


def rover_footprint(params: Any) -> Footprint:
    """The rover's outline from ``RoverParams``: the chassis box (``length`` x ``width``) and the
    two driven wheels (spheres of ``wheel_radius`` at ``+-track / 2`` beside the centre); the
    casters lie inside the chassis."""
    r, y = float(params.wheel_radius), 0.5 * float(params.track)
    return Footprint(
        0.5 * float(params.length), 0.5 * float(params.width), ((0.0, y, r), (0.0, -y, r))
    )


def drone_footprint(params: Any) -> Footprint:
    """The quadrotor's outline from ``QuadrotorParams``: its collision cylinder's disc."""
    return Footprint(discs=((0.0, 0.0, float(params.collision_radius)),))


@dataclass(frozen=True)
class Trajectory:
    """One recorded episode.

    times: (T,) sample times (s); positions: agent -> (T, 3) positions (m);
    obstacles: the scenario's obstacles; leaders: rover -> the drone it follows;
    collided_with: agent -> per-sample contact label (None, "tall", "low", "ground", ...);
    planned: agent -> (T, 2) planned positions (NaN where the policy gave none), optional;
    goals: agent -> (x, y) goal, optional; goal_tolerance_m: arrival distance (m);
    headings: agent -> (T,) yaw (rad, NaN where unknown), optional;
    diagnostics: agent -> name -> (T,) values its policy reported (NaN where none), optional;
    footprints: agent -> its collision ``Footprint``, optional.
    """

    times: np.ndarray
    positions: Mapping[str, np.ndarray]
    obstacles: tuple[ObstacleSpec, ...] = ()
    leaders: Mapping[str, str] = field(default_factory=dict)
    collided_with: Mapping[str, Sequence[str | None]] = field(default_factory=dict)
    termination_reason: str | None = None
    planned: Mapping[str, np.ndarray] = field(default_factory=dict)
    goals: Mapping[str, Sequence[float]] = field(default_factory=dict)
    goal_tolerance_m: float = 0.3
    headings: Mapping[str, np.ndarray] = field(default_factory=dict)
    diagnostics: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)
    footprints: Mapping[str, Footprint] = field(default_factory=dict)

    @property
    def dt(self) -> float:
        t = np.asarray(self.times, float)
        return float(t[1] - t[0]) if len(t) > 1 else 0.0


# ---------------------------------------------------------------------- motion
def path_length(positions: np.ndarray) -> float:
    """Sum of the distances between consecutive samples (m)."""
    p = np.asarray(positions, float)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def speeds(positions: np.ndarray, dt: float) -> np.ndarray:
    """Finite-difference speeds (m/s) between consecutive samples, shape (T-1,)."""
    p = np.asarray(positions, float)
    if len(p) < 2 or dt <= 0:
        return np.zeros(0)
    return np.linalg.norm(np.diff(p, axis=0), axis=1) / dt


def series_stats(values: np.ndarray) -> Stats:
    """Mean and max of the finite values of ``values``."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return Stats(None, None, 0)
    return Stats(float(v.mean()), float(v.max()), int(v.size))


def speed_stats(positions: np.ndarray, dt: float) -> Stats:
    """Mean and max speed (m/s)."""
    return series_stats(speeds(positions, dt))


def cruising(positions: np.ndarray, goal: Sequence[float] | None, exclude_m: float) -> np.ndarray:
    """(T,) bool: the sample lies farther than ``exclude_m`` (planar) from the first sample and
    from ``goal`` (when given)."""
    p = np.asarray(positions, float)
    if len(p) == 0:
        return np.zeros(0, bool)
    xy = p[:, :2]
    keep = np.linalg.norm(xy - xy[0], axis=1) > exclude_m
    if goal is not None:
        keep &= np.linalg.norm(xy - np.asarray(goal[:2], float), axis=1) > exclude_m
    return keep


def speed_near_and_away(
    positions: np.ndarray, dt: float, near: np.ndarray, cruise: np.ndarray
) -> tuple[Stats, Stats]:
    """Speed statistics over the cruising samples with ``near`` true, and with it false; speed
    ``k`` (from sample k to k+1) belongs to sample ``k``."""
    v = speeds(positions, dt)
    near, cruise = np.asarray(near, bool)[: len(v)], np.asarray(cruise, bool)[: len(v)]
    return series_stats(v[near & cruise]), series_stats(v[~near & cruise])


# ---------------------------------------------------------------------- obstacles
def obstacles_avoided_by(agent: str, obstacles: Sequence[ObstacleSpec]) -> tuple[ObstacleSpec, ...]:
    """The obstacles ``agent`` must avoid: drones tall ones only, rovers (and others) all."""
    if agent.startswith("drone"):
        return tuple(o for o in obstacles if o.kind == "tall")
    return tuple(obstacles)


def obstacle_centres(obstacle: ObstacleSpec, times: np.ndarray) -> np.ndarray:
    """(T, 2) centre of ``obstacle`` at each time (read-only; moving obstacles' tracks are
    cached, since every clearance of an episode asks for the same one)."""
    t = np.ascontiguousarray(times, dtype=float)
    if not obstacle.moving:
        return np.tile(np.asarray(obstacle.motion.position_at(obstacle.position, 0.0)), (len(t), 1))
    return _moving_centres(obstacle, t.tobytes())


@functools.lru_cache(maxsize=64)
def _moving_centres(obstacle: ObstacleSpec, times: bytes) -> np.ndarray:
    t = np.frombuffer(times, dtype=float)
    pos = obstacle.motion.position_at
    out = np.array([pos(obstacle.position, float(s)) for s in t]).reshape(len(t), 2)
    out.setflags(write=False)
    return out


def obstacle_speed(obstacle: ObstacleSpec, t: float) -> float:
    """Planar speed (m/s) of ``obstacle`` at time ``t``."""
    return float(math.hypot(*obstacle.motion.velocity_at(obstacle.position, float(t))))


def _box_sdf(d: np.ndarray, half: Sequence[float]) -> np.ndarray:
    """Signed distance from points ``d`` (..., 2), relative to a box's centre and in its
    frame, to the surface of the box with half sizes ``half``."""
    q = np.abs(d) - np.asarray(half, float)
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def surface_distances(obstacle: ObstacleSpec, xy: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(T,) signed centre-to-surface distance from ``xy[k]`` to the obstacle at ``times[k]``."""
    d = np.asarray(xy, float)[:, :2] - obstacle_centres(obstacle, times)
    if obstacle.shape == "cylinder":
        return np.linalg.norm(d, axis=1) - obstacle.radius
    return _box_sdf(d, obstacle.half_extents)


def clearance_series(
    xy: np.ndarray, obstacles: Sequence[ObstacleSpec], times: np.ndarray
) -> np.ndarray:
    """(T,) distance to the nearest of ``obstacles`` at each sample (inf if there are none)."""
    out = np.full(len(xy), np.inf)
    for ob in obstacles:
        out = np.minimum(out, surface_distances(ob, xy, times))
    return out


def min_clearance(xy: np.ndarray, obstacles: Sequence[ObstacleSpec], times: np.ndarray) -> float:
    """Smallest centre-to-surface distance over the episode (m; inf without obstacles)."""
    c = clearance_series(xy, obstacles, times)
    return float(c.min()) if c.size else math.inf


def near_obstacles(
    xy: np.ndarray, obstacles: Sequence[ObstacleSpec], times: np.ndarray, within_m: float
) -> np.ndarray:
    """(T,) bool: the sample lies within ``within_m`` (centre-to-surface) of an obstacle."""
    return clearance_series(xy, obstacles, times) <= within_m


# ---------------------------------------------------------------------- body clearance
def _rotate(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Rotate the vectors ``v`` (T, 2) by the angles whose cos / sin are ``c`` / ``s`` (T,)."""
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)


def _rect_box_distance(
    xy: np.ndarray, c: np.ndarray, s: np.ndarray, half_a: tuple, centre_b: np.ndarray, half_b
) -> np.ndarray:
    """(T,) signed distance between a rectangle (centre ``xy``, heading cos/sin ``c``/``s``,
    half sizes ``half_a``) and an axis-aligned box (``centre_b``, ``half_b``). Apart: the
    smallest vertex-to-shape distance (exact for convex polygons); overlapping: minus the
    penetration depth along the best separating axis."""
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], float)
    ha, hb = np.asarray(half_a, float), np.asarray(half_b, float)
    corners_a = np.stack([xy + _rotate(np.tile(sg * ha, (len(xy), 1)), c, s) for sg in signs], 1)
    corners_b = centre_b[:, None, :] + signs * hb
    a_to_b = _box_sdf(corners_a - centre_b[:, None, :], hb).min(axis=1)
    rel = corners_b - xy[:, None, :]  # into the rectangle's frame: rotate by -heading
    local = np.stack([c[:, None] * rel[..., 0] + s[:, None] * rel[..., 1],
                      -s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]], axis=-1)  # fmt: skip
    b_to_a = _box_sdf(local, ha).min(axis=1)
    e1, e2 = np.stack([c, s], 1), np.stack([-s, c], 1)
    axes = (e1, e2, np.tile([1.0, 0.0], (len(xy), 1)), np.tile([0.0, 1.0], (len(xy), 1)))
    sep = centre_b - xy
    gaps = []
    for u in axes:
        reach_a = ha[0] * np.abs((e1 * u).sum(1)) + ha[1] * np.abs((e2 * u).sum(1))
        reach_b = hb[0] * np.abs(u[:, 0]) + hb[1] * np.abs(u[:, 1])
        gaps.append(np.abs((sep * u).sum(1)) - reach_a - reach_b)
    sat = np.max(gaps, axis=0)
    return np.where(sat > 0, np.minimum(a_to_b, b_to_a), sat)


def footprint_distances(
    footprint: Footprint,
    obstacle: ObstacleSpec,
    xy: np.ndarray,
    yaw: np.ndarray | None,
    times: np.ndarray,
) -> np.ndarray:
    """(T,) signed distance from the footprint posed at (``xy[k]``, ``yaw[k]``) to the
    obstacle's surface at ``times[k]``. Samples without a heading (``yaw`` None or NaN) use
    the footprint's enclosing circle."""
    p = np.asarray(xy, float)[:, :2]
    t = np.asarray(times, float)
    fallback = surface_distances(obstacle, p, t) - footprint.radius
    if footprint.round:
        return fallback
    yaw = np.full(len(p), np.nan) if yaw is None else np.asarray(yaw, float)
    known = np.isfinite(yaw)
    if not known.any():
        return fallback
    p, t, ang = p[known], t[known], yaw[known]
    c, s = np.cos(ang), np.sin(ang)
    centre = obstacle_centres(obstacle, t)
    parts = []
    for dx, dy, r in footprint.discs:
        disc = p + _rotate(np.tile([dx, dy], (len(p), 1)), c, s)
        parts.append(surface_distances(obstacle, disc, t) - r)
    if footprint.has_rectangle:
        half = (footprint.half_length, footprint.half_width)
        if obstacle.shape == "cylinder":
            local = _rotate(centre - p, c, -s)
            parts.append(_box_sdf(local, half) - obstacle.radius)
        else:
            parts.append(_rect_box_distance(p, c, s, half, centre, obstacle.half_extents))
    out = fallback.copy()
    out[known] = np.min(parts, axis=0)
    return out


def min_body_clearance(
    footprint: Footprint,
    xy: np.ndarray,
    yaw: np.ndarray | None,
    obstacles: Sequence[ObstacleSpec],
    times: np.ndarray,
) -> float:
    """Smallest body-to-surface distance over the episode (m; inf without obstacles)."""
    best = math.inf
    for ob in obstacles:
        d = footprint_distances(footprint, ob, xy, yaw, times)
        if d.size:
            best = min(best, float(d.min()))
    return best


# ---------------------------------------------------------------------- following
def simplify_path(polyline: np.ndarray, spacing_m: float) -> np.ndarray:
    """Keep the first and last vertex and every vertex at least ``spacing_m`` of arc length past
    the previous kept one. A distance to the result differs from one to the original by at most
    the sagitta of a dropped arc, spacing^2 / (8 * turn radius): 0.05 mm for 2 cm at 1 m radius."""
    line = np.asarray(polyline, float)
    if len(line) < 3 or spacing_m <= 0:
        return line
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    keep = [0]
    for i in range(1, len(line) - 1):
        if arc[i] - arc[keep[-1]] >= spacing_m:
            keep.append(i)
    keep.append(len(line) - 1)
    return line[keep]


def polyline_distances(points: np.ndarray, polyline: np.ndarray, chunk: int = 256) -> np.ndarray:
    """(T,) planar distance from each point to the polyline (a single vertex is a point)."""
    p = np.asarray(points, float)[:, :2]
    line = np.asarray(polyline, float)[:, :2]
    if len(line) == 0:
        return np.full(len(p), np.nan)
    if len(line) == 1:
        return np.linalg.norm(p - line[0], axis=1)
    a, ab = line[:-1], np.diff(line, axis=0)
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    out = np.empty(len(p))
    for s in range(0, len(p), chunk):
        q = p[s : s + chunk, None, :] - a[None, :, :]
        f = np.clip(np.einsum("tsj,sj->ts", q, ab) / denom, 0.0, 1.0)
        r = q - f[..., None] * ab
        out[s : s + chunk] = np.einsum("tsj,tsj->ts", r, r).min(axis=1)
    return np.sqrt(out)


def path_deviation(
    follower: np.ndarray,
    reference: np.ndarray,
    mask: np.ndarray | None = None,
    spacing_m: float = 0.0,
) -> Stats:
    """Distance of the follower's samples from the reference path: mean and max (m), over the
    samples where ``mask`` is true (all by default). ``spacing_m`` > 0 first thins the reference
    with ``simplify_path`` (faster, error bounded there)."""
    f = np.asarray(follower, float)
    if mask is not None:
        f = f[np.asarray(mask, bool)]
    if len(f) == 0:
        return Stats(None, None, 0)
    ref = simplify_path(np.asarray(reference, float)[:, :2], spacing_m)
    return series_stats(polyline_distances(f, ref))


def pointwise_deviation(
    actual: np.ndarray, planned: np.ndarray, mask: np.ndarray | None = None
) -> Stats:
    """Distance between actual and planned positions sample by sample, over the samples where
    ``mask`` is true (all by default); samples without a plan (NaN) are skipped."""
    a, p = np.asarray(actual, float)[:, :2], np.asarray(planned, float)[:, :2]
    d = np.linalg.norm(a - p, axis=1)
    return series_stats(d if mask is None else d[np.asarray(mask, bool)])


def link_lengths(follower: np.ndarray, leader: np.ndarray) -> np.ndarray:
    """(T,) planar follower-leader distance (m)."""
    d = np.asarray(follower, float)[:, :2] - np.asarray(leader, float)[:, :2]
    return np.linalg.norm(d, axis=1)


def state_share(values: np.ndarray, state: float) -> float | None:
    """Share of the finite samples of ``values`` equal to ``state`` (None without any)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(np.mean(v == state)) if v.size else None


# ---------------------------------------------------------------------- outcome
def is_success(termination_reason: str | None) -> bool:
    """The team reached its goals."""
    return termination_reason == "goal"


def completion_time(termination_reason: str | None, times: np.ndarray) -> float | None:
    """Time (s) at which the team finished, for successful episodes; otherwise None."""
    if not is_success(termination_reason) or len(times) == 0:
        return None
    return float(np.asarray(times)[-1])


def arrival_time(
    positions: np.ndarray, goal: Sequence[float], tolerance: float, times: np.ndarray
) -> float | None:
    """First time (s) the agent came within ``tolerance`` (planar) of ``goal``; None if never."""
    d = np.linalg.norm(np.asarray(positions, float)[:, :2] - np.asarray(goal[:2], float), axis=1)
    hit = np.flatnonzero(d < tolerance)
    return float(np.asarray(times)[hit[0]]) if hit.size else None


def first_collision(
    collided_with: Mapping[str, Sequence[str | None]], agents: Sequence[str] | None = None
) -> Collision | None:
    """The earliest sample with a contact label; ties go to the first agent in ``agents``
    (default: the mapping's order)."""
    best: Collision | None = None
    for agent in agents or list(collided_with):
        for k, kind in enumerate(collided_with.get(agent, ())):
            if kind is not None:
                if best is None or k < best.step:
                    best = Collision(agent, kind, k)
                break
    return best


def collision_obstacle_speed(traj: Trajectory, hit: Collision | None) -> float | None:
    """Speed (m/s) of the obstacle of the collided kind nearest (centre-to-surface) to the
    colliding agent at the collision sample; None unless the agent hit a tall or low obstacle
    of the scenario."""
    if hit is None or hit.kind not in _OBSTACLE_KINDS:
        return None
    candidates = [o for o in traj.obstacles if o.kind == hit.kind]
    if not candidates:
        return None
    t = np.asarray(traj.times, float)[hit.step : hit.step + 1]
    xy = np.asarray(traj.positions[hit.agent], float)[hit.step : hit.step + 1]
    nearest = min(candidates, key=lambda o: float(surface_distances(o, xy, t)[0]))
    return obstacle_speed(nearest, float(t[0]))


def failure_cause(
    success: bool,
    termination_reason: str | None,
    collision_kind: str | None = None,
    obstacle_speed_mps: float | None = None,
    fast_mps: float = FAST_OBSTACLE_MPS,
) -> str | None:
    """Why an episode failed (one of ``FAILURE_CAUSES``); None for a success."""
    if success:
        return None
    if termination_reason == "collision":
        if collision_kind in _OBSTACLE_KINDS:
            if obstacle_speed_mps is None:
                return "obstacle"
            if obstacle_speed_mps > fast_mps:
                return "fast_obstacle"
            return "moving_obstacle" if obstacle_speed_mps > 0.0 else "static_obstacle"
        if collision_kind in _AGENT_KINDS:
            return "agent"
        return "ground" if collision_kind == "ground" else "other"
    return _REASON_CAUSES.get(str(termination_reason), "other")


def record_failure_cause(record: Mapping[str, Any]) -> str | None:
    """``failure_cause`` of an episode record (classified from its fields when the record
    predates the field)."""
    if "failure_cause" in record:
        return record["failure_cause"]
    return failure_cause(
        bool(record.get("success")),
        record.get("termination_reason"),
        record.get("collision_kind"),
        record.get("collision_obstacle_speed_mps"),
    )


# ---------------------------------------------------------------------- per episode
def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _near_radius(agent: str) -> float:
    return NEAR_TALL_M if agent.startswith("drone") else NEAR_LOW_M


def agent_metrics(traj: Trajectory, agent: str) -> dict[str, float | None]:
    """Path length, speeds (overall, near obstacles and away), clearances, the deviation from
    a recorded plan and (with a goal) arrival time of one agent."""
    pos = np.asarray(traj.positions[agent], float)
    sp = speed_stats(pos, traj.dt)
    avoid = obstacles_avoided_by(agent, traj.obstacles)
    clearance = clearance_series(pos, avoid, traj.times)
    goal = traj.goals.get(agent)
    near, away = speed_near_and_away(
        pos, traj.dt, clearance <= _near_radius(agent), cruising(pos, goal, CRUISE_EXCLUDE_M)
    )
    out = {
        "path_length_m": path_length(pos),
        "min_clearance_m": _finite(float(clearance.min()) if clearance.size else math.inf),
        "mean_speed_mps": sp.mean,
        "max_speed_mps": sp.max,
        "speed_near_obstacles_mps": near.mean,
        "speed_away_mps": away.mean,
    }
    footprint = traj.footprints.get(agent)
    if footprint is not None:
        body = min_body_clearance(footprint, pos, traj.headings.get(agent), avoid, traj.times)
        out["min_clearance_body_m"] = _finite(body)
    if agent in traj.planned:
        plan = pointwise_deviation(pos, traj.planned[agent])
        out["deviation_planned_m"], out["deviation_planned_max_m"] = plan.mean, plan.max
    if goal is not None:
        out["arrival_time_s"] = arrival_time(pos, goal, traj.goal_tolerance_m, traj.times)
    return out


def follower_metrics(traj: Trajectory, rover: str, near_m: float = NEAR_LOW_M) -> dict:
    """Deviation from the planned path near low obstacles, from the leader's route (all
    samples and near low obstacles), link length and the share of time disconnected."""
    pos = np.asarray(traj.positions[rover], float)
    lead = np.asarray(traj.positions[traj.leaders[rover]], float)
    low = [o for o in traj.obstacles if o.kind == "low"]
    near_low = near_obstacles(pos, low, traj.times, near_m)
    dist = polyline_distances(pos, simplify_path(lead[:, :2], PATH_SPACING_M))
    dev, near = series_stats(dist), series_stats(dist[near_low])
    link = series_stats(link_lengths(pos, lead))
    out = {
        "deviation_from_leader_route_m": dev.mean,
        "deviation_from_leader_route_max_m": dev.max,
        "deviation_from_leader_route_near_low_m": near.mean,
        "deviation_from_leader_route_near_low_max_m": near.max,
        "near_low_samples": near.n,
        "link_length_mean_m": link.mean,
        "link_length_max_m": link.max,
    }
    if rover in traj.planned:
        plan = pointwise_deviation(pos, traj.planned[rover], near_low)
        out["deviation_planned_near_low_m"] = plan.mean
        out["deviation_planned_near_low_max_m"] = plan.max
    link_state = traj.diagnostics.get(rover, {}).get("link_state")
    if link_state is not None:
        out["disconnected_share"] = state_share(link_state, 1.0)
    return out


def leader_arrival_time(traj: Trajectory) -> float | None:
    """When the last drone first reached its goal (s); None if one never did (or no goals)."""
    drones = [a for a in traj.positions if a.startswith("drone") and a in traj.goals]
    times = [
        arrival_time(traj.positions[a], traj.goals[a], traj.goal_tolerance_m, traj.times)
        for a in drones
    ]
    if not times or any(t is None for t in times):
        return None
    return max(t for t in times if t is not None)


def episode_metrics(traj: Trajectory, near_m: float = NEAR_LOW_M) -> dict[str, object]:
    """Flat dict of every metric; per-agent keys are ``"<agent>.<metric>"``."""
    agents = list(traj.positions)
    hit = first_collision(traj.collided_with, agents)
    success = is_success(traj.termination_reason)
    speed = collision_obstacle_speed(traj, hit)
    out: dict[str, object] = {
        "success": success,
        "termination_reason": traj.termination_reason,
        "completion_time_s": completion_time(traj.termination_reason, traj.times),
        "leader_arrival_time_s": leader_arrival_time(traj),
        "duration_s": float(traj.times[-1]) if len(traj.times) else 0.0,
        "collision_agent": hit.agent if hit else None,
        "collision_kind": hit.kind if hit else None,
        "collision_obstacle_speed_mps": speed,
        "failure_cause": failure_cause(
            success, traj.termination_reason, hit.kind if hit else None, speed
        ),
    }
    for agent in agents:
        values = agent_metrics(traj, agent)
        if agent in traj.leaders:
            values |= follower_metrics(traj, agent, near_m)
        out |= {f"{agent}.{k}": v for k, v in values.items()}
    return out
