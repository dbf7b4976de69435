"""Artificial potential field planner of the leader drone (paper eq. 1).

``F_total = F_att + F_rep`` with ``F_att = k_att`` toward the goal and, for every obstacle
closer than ``d_safe``, ``F_rep = k_rep * (1/d_o - 1/d_safe)`` away from the obstacle's nearest
surface point. As in the paper group's public code, each force acts along a unit vector. The
force gives the desired planar velocity: ``F_total * cruise_speed / k_att`` (the attraction alone
gives the cruise speed; where repulsion adds along the way the drone moves faster, as the paper
reports near obstacles), the force clipped to ``force_clip`` first (so the speed to
``cruise_speed * force_clip / k_att``). It is re-evaluated every control step from the current
observation, so moving obstacles are handled by replanning (paper, section III-D).

Everything here works on plain floats: one evaluation costs a few microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from agents.expert.columns import DEFAULT_DRONE_MATES, DEFAULT_OBSTACLES, TableColumns


@dataclass(frozen=True)
class APFParams:
    """Gains of the drone's APF planner (paper-faithful defaults; escape off)."""

    k_att: float = 1.5
    """Attraction coefficient (force units); the attraction is ``k_att`` along the unit vector
    to the goal (the paper group's normalised form of ``k_att * d_g``)."""
    k_rep: float = 1.5
    """Repulsion coefficient (force units times m)."""
    d_safe: float = 0.45
    """Influence distance (m): obstacles whose surface is farther from the drone's centre than
    this exert no force."""
    d_min: float = 0.05
    """Surface distance (m) below which the repulsion stops growing, so it stays bounded."""
    force_clip: float = 3.0
    """Largest magnitude of the total force (force units): with ``k_att`` 1.5 the commanded
    speed tops out at twice the cruise speed (0.7 m/s). ``force_clip = k_att`` gives the old
    saturated law (never faster than the cruise speed)."""
    cruise_speed: float = 0.35
    """Planar speed (m/s) commanded at the attraction alone (force ``k_att``); the paper's
    agents cruise at 0.3-0.4 m/s."""
    goal_slow_radius: float = 0.6
    """Within this distance (m) of the goal the attraction shrinks linearly (``k_att * d_g``
    regime of eq. 1), so the drone settles on the goal instead of orbiting it."""
    mate_radius: float = 0.25
    """Other drones count as spherical obstacles of this radius (m) around their centre."""
    kz: float = 1.0
    """Altitude-hold gain (1/s): vertical velocity = ``kz`` * height error."""
    climb_first_m: float = 0.3
    """While the height error exceeds this (m) the drone only climbs (it cannot see low
    obstacles, so it must not move sideways near the ground)."""
    escape: bool = False
    """Local-minimum escape (not in the paper): add a tangential force when progress stalls."""
    k_tan: float = 1.2
    """Tangential escape force (force units), perpendicular to the net repulsion."""
    stall_window_s: float = 2.0
    """Escape engages when the goal distance has not shrunk by ``stall_progress_m`` within this
    time (s)."""
    stall_progress_m: float = 0.15
    """Progress (m) that counts as not stalled."""
    escape_hold_s: float = 3.0
    """Once engaged, the escape (and its chosen side) is kept for this time (s)."""

    def __post_init__(self) -> None:
        for name in ("k_att", "d_safe", "d_min", "force_clip", "cruise_speed", "goal_slow_radius"):
            if getattr(self, name) <= 0:
                raise ValueError(f"APFParams.{name} must be positive")
        if self.k_rep < 0 or self.k_tan < 0:
            raise ValueError("APFParams.k_rep and k_tan must be >= 0")
        if self.d_min >= self.d_safe:
            raise ValueError("APFParams.d_min must be smaller than d_safe")


def repulsion_magnitude(d_o: float, p: APFParams) -> float:
    """``k_rep * (1/d_o - 1/d_safe)`` for ``d_o <= d_safe``, else 0; ``d_o`` floored at
    ``d_min`` so the force stays bounded (eq. 1)."""
    if d_o > p.d_safe:
        return 0.0
    d = d_o if d_o > p.d_min else p.d_min
    return p.k_rep * (1.0 / d - 1.0 / p.d_safe)


def attraction(gx: float, gy: float, p: APFParams) -> tuple[float, float]:
    """Attractive force toward the goal at planar offset ``(gx, gy)`` (goal minus position)."""
    dg = math.hypot(gx, gy)
    if dg < 1e-9:
        return 0.0, 0.0
    scale = p.k_att / dg
    if dg < p.goal_slow_radius:
        scale *= dg / p.goal_slow_radius
    return gx * scale, gy * scale


def obstacle_repulsion(
    vals: Sequence[float],
    start: int,
    count: int,
    p: APFParams,
    cols: TableColumns = DEFAULT_OBSTACLES,
) -> tuple[float, float]:
    """Summed repulsion of ``count`` obstacle entries laid out from index ``start`` of ``vals``
    (rows of ``cols``: ``near_dx``, ``near_dy``, ``dist``, ``valid`` are read).

    Each entry gives the vector to the obstacle's nearest surface point and the surface
    distance; the force points away from that point (toward it when the centre is inside).
    """
    fx = fy = 0.0
    inx, iny, idist, ivalid = cols["near_dx"], cols["near_dy"], cols["dist"], cols["valid"]
    for k in range(count):
        b = start + cols.stride * k
        if vals[b + ivalid] < 0.5:
            break  # entries are nearest first, padding last
        dist = vals[b + idist]
        mag = repulsion_magnitude(dist, p)
        if mag == 0.0:
            continue
        nx, ny = vals[b + inx], vals[b + iny]
        n = math.hypot(nx, ny)
        if n < 1e-9:
            continue
        if dist < 0.0:
            mag = -mag  # inside: the nearest surface point lies on the way out
        fx -= mag * nx / n
        fy -= mag * ny / n
    return fx, fy


def mate_repulsion(
    vals: Sequence[float],
    start: int,
    count: int,
    p: APFParams,
    cols: TableColumns = DEFAULT_DRONE_MATES,
) -> tuple[float, float]:
    """Repulsion from other drones (rows of ``cols``: ``dx``, ``dy``, ``dz`` teammate minus
    self, ``valid``)."""
    fx = fy = 0.0
    idx, idy, idz, ivalid = cols["dx"], cols["dy"], cols["dz"], cols["valid"]
    for k in range(count):
        b = start + cols.stride * k
        if vals[b + ivalid] < 0.5:
            continue
        dx, dy, dz = vals[b + idx], vals[b + idy], vals[b + idz]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        mag = repulsion_magnitude(r - p.mate_radius, p)
        rxy = math.hypot(dx, dy)
        if mag == 0.0 or rxy < 1e-9:
            continue
        fx -= mag * dx / rxy
        fy -= mag * dy / rxy
    return fx, fy


def clip_norm(x: float, y: float, limit: float) -> tuple[float, float]:
    """``(x, y)`` scaled down to length ``limit`` if longer."""
    n = math.hypot(x, y)
    if n > limit:
        s = limit / n
        return x * s, y * s
    return x, y


class StallEscape:
    """Local-minimum escape: a tangential force while the drone makes no progress.

    Progress is judged from the goal distance over ``stall_window_s``; once engaged, the side
    (left or right of the net repulsion) is locked for ``escape_hold_s`` so it cannot chatter.
    """

    def __init__(self, p: APFParams, dt: float):
        self.p = p
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        self._ref_dist = math.inf
        self._ref_age = 0.0
        self._hold = 0.0
        self._side = 0.0

    @property
    def active(self) -> bool:
        return self._hold > 0.0

    def update(self, dg: float, rx: float, ry: float, ax: float, ay: float) -> tuple[float, float]:
        """Tangential force for goal distance ``dg``, repulsion ``(rx, ry)``, attraction
        ``(ax, ay)``; zero unless a stall was detected."""
        p = self.p
        if dg < self._ref_dist - p.stall_progress_m:
            self._ref_dist, self._ref_age = dg, 0.0
        else:
            self._ref_age += self.dt
        rn = math.hypot(rx, ry)
        if self._hold <= 0.0 and self._ref_age >= p.stall_window_s and rn > 1e-6:
            cross = rx * ay - ry * ax
            self._side = 1.0 if cross >= 0.0 else -1.0
            self._hold = p.escape_hold_s
            self._ref_dist, self._ref_age = dg, 0.0
        if self._hold <= 0.0:
            return 0.0, 0.0
        self._hold -= self.dt
        if rn < 1e-6:
            return 0.0, 0.0
        s = self._side * p.k_tan / rn
        return -ry * s, rx * s
