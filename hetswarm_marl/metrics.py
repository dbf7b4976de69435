"""Episode metrics: pure functions of a recorded trajectory (shared by the env and ``eval``).

Positions are arrays ``(T, 2)`` or ``(T, 3)`` in metres, sampled every ``dt`` seconds (``times``
holds the sample times); only x and y enter the planar metrics (clearance, deviation, link). All
distances to obstacles are centre-to-surface, with moving obstacles posed at each sample's time.

- ``path_length``, ``speeds``, ``speed_stats``: route length and speed profile.
- ``clearance_series``, ``min_clearance``: distance to the obstacles an agent must avoid
  (``obstacles_avoided_by``: drones avoid tall obstacles, rovers both kinds).
- ``polyline_distances``, ``path_deviation``: a follower's distance from a reference path (the
  leader's route or a planned path), overall or under a mask (``near_obstacles``).
- ``link_lengths``: planar rover-leader distance.
- ``first_collision``, ``is_success``, ``completion_time``, ``arrival_time``: the outcome.
- ``episode_metrics``: all of the above for a ``Trajectory``, as a flat dict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hetswarm_marl.scenarios.spec import ObstacleSpec

NEAR_LOW_M = 1.0
"""Default radius (m, centre-to-surface) of the region "near a ground obstacle"."""
PATH_SPACING_M = 0.02
"""Vertex spacing of the leader's route when measuring deviations from it (see simplify_path)."""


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
class Trajectory:
    """One recorded episode.

    times: (T,) sample times (s); positions: agent -> (T, 3) positions (m);
    obstacles: the scenario's obstacles; leaders: rover -> the drone it follows;
    collided_with: agent -> per-sample contact label (None, "tall", "low", "ground", ...);
    planned: agent -> (T, 2) planned positions (NaN where the policy gave none), optional;
    goals: agent -> (x, y) goal, optional; goal_tolerance_m: arrival distance (m).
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


# ---------------------------------------------------------------------- obstacles
def obstacles_avoided_by(agent: str, obstacles: Sequence[ObstacleSpec]) -> tuple[ObstacleSpec, ...]:
    """The obstacles ``agent`` must avoid: drones tall ones only, rovers (and others) all."""
    if agent.startswith("drone"):
        return tuple(o for o in obstacles if o.kind == "tall")
    return tuple(obstacles)


def obstacle_centres(obstacle: ObstacleSpec, times: np.ndarray) -> np.ndarray:
    """(T, 2) centre of ``obstacle`` at each time."""
    t = np.asarray(times, float)
    if not obstacle.moving:
        return np.tile(np.asarray(obstacle.motion.position_at(obstacle.position, 0.0)), (len(t), 1))
    pos = obstacle.motion.position_at
    return np.array([pos(obstacle.position, float(s)) for s in t]).reshape(len(t), 2)


def surface_distances(obstacle: ObstacleSpec, xy: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(T,) signed centre-to-surface distance from ``xy[k]`` to the obstacle at ``times[k]``."""
    d = np.asarray(xy, float)[:, :2] - obstacle_centres(obstacle, times)
    if obstacle.shape == "cylinder":
        return np.linalg.norm(d, axis=1) - obstacle.radius
    q = np.abs(d) - np.asarray(obstacle.half_extents, float)
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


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


def pointwise_deviation(actual: np.ndarray, planned: np.ndarray) -> Stats:
    """Distance between actual and planned positions sample by sample (NaN plans skipped)."""
    a, p = np.asarray(actual, float)[:, :2], np.asarray(planned, float)[:, :2]
    return series_stats(np.linalg.norm(a - p, axis=1))


def link_lengths(follower: np.ndarray, leader: np.ndarray) -> np.ndarray:
    """(T,) planar follower-leader distance (m)."""
    d = np.asarray(follower, float)[:, :2] - np.asarray(leader, float)[:, :2]
    return np.linalg.norm(d, axis=1)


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


# ---------------------------------------------------------------------- per episode
def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def agent_metrics(traj: Trajectory, agent: str) -> dict[str, float | None]:
    """Path length, speeds, minimum clearance and (with a goal) arrival time of one agent."""
    pos = np.asarray(traj.positions[agent], float)
    sp = speed_stats(pos, traj.dt)
    avoid = obstacles_avoided_by(agent, traj.obstacles)
    out = {
        "path_length_m": path_length(pos),
        "min_clearance_m": _finite(min_clearance(pos, avoid, traj.times)),
        "mean_speed_mps": sp.mean,
        "max_speed_mps": sp.max,
    }
    if agent in traj.goals:
        goal = traj.goals[agent]
        out["arrival_time_s"] = arrival_time(pos, goal, traj.goal_tolerance_m, traj.times)
    return out


def follower_metrics(traj: Trajectory, rover: str, near_m: float = NEAR_LOW_M) -> dict:
    """Deviation from the leader's route (all samples and near low obstacles) and link length;
    plus the deviation from the planned path when one was recorded."""
    pos = np.asarray(traj.positions[rover], float)
    lead = np.asarray(traj.positions[traj.leaders[rover]], float)
    low = [o for o in traj.obstacles if o.kind == "low"]
    dist = polyline_distances(pos, simplify_path(lead[:, :2], PATH_SPACING_M))
    dev = series_stats(dist)
    near = series_stats(dist[near_obstacles(pos, low, traj.times, near_m)])
    link = series_stats(link_lengths(pos, lead))
    out = {
        "deviation_m": dev.mean,
        "deviation_max_m": dev.max,
        "deviation_near_low_m": near.mean,
        "deviation_near_low_max_m": near.max,
        "near_low_samples": near.n,
        "link_length_mean_m": link.mean,
        "link_length_max_m": link.max,
    }
    if rover in traj.planned:
        plan = pointwise_deviation(pos, traj.planned[rover])
        out["planned_deviation_m"], out["planned_deviation_max_m"] = plan.mean, plan.max
    return out


def episode_metrics(traj: Trajectory, near_m: float = NEAR_LOW_M) -> dict[str, object]:
    """Flat dict of every metric; per-agent keys are ``"<agent>.<metric>"``."""
    agents = list(traj.positions)
    hit = first_collision(traj.collided_with, agents)
    out: dict[str, object] = {
        "success": is_success(traj.termination_reason),
        "termination_reason": traj.termination_reason,
        "completion_time_s": completion_time(traj.termination_reason, traj.times),
        "duration_s": float(traj.times[-1]) if len(traj.times) else 0.0,
        "collision_agent": hit.agent if hit else None,
        "collision_kind": hit.kind if hit else None,
    }
    for agent in agents:
        values = agent_metrics(traj, agent)
        if agent in traj.leaders:
            values |= follower_metrics(traj, agent, near_m)
        out |= {f"{agent}.{k}": v for k, v in values.items()}
    return out
