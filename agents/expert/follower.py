"""Temporary impedance links from a rover to obstacles (paper eq. 3).

When the rover enters the deflection region (radius ``r_imp``) of an obstacle it must avoid (low
or tall), it links to that obstacle and disconnects from the leader: the leader link's state is
frozen, and the rover is deflected ``dx = k_impF * r_imp`` away from the obstacle's surface,
``k_impF`` scaled by the rover's average speed. Here the deflection is a keep-out circle of that
width around the obstacle's surface: an aim point inside it is moved onto it, and if the way to
the aim crosses a linked circle the rover heads along that circle's tangent on the link's side
(chosen once, when the link forms: the side the aim lies on, behind a moving obstacle, inside the
arena), or along the aim direction turned by the least multiple of 30 degrees that is clear. The
link is released only beyond the larger release radius, so it cannot chatter at the boundary.

Obstacles in the observation carry no identity, so a link is matched to the entry whose centre
lies nearest to where the linked obstacle was last seen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from agents.expert.apf import OBSTACLE_STRIDE


@dataclass(frozen=True)
class ObstacleLinkParams:
    """Obstacle links of the rover (the paper group's values where they exist)."""

    r_imp: float = 0.65
    """Radius of the deflection region around an obstacle's centre (m)."""
    enter_margin: float = 0.08
    """A link forms when the rover's centre is within ``r_imp + enter_margin`` (m)."""
    release_margin: float = 0.10
    """... and is released beyond ``r_imp + enter_margin + release_margin`` (m): hysteresis."""
    k_impf: float = 0.45
    """Deflection coefficient k_impF at the reference speed (dimensionless)."""
    speed_ref: float = 0.35
    """Rover average speed (m/s) at which k_impF equals ``k_impf``."""
    k_scale_range: tuple[float, float] = (0.5, 1.5)
    """Bounds of the speed scaling of k_impF (dimensionless)."""
    speed_avg_tau: float = 2.0
    """Time constant (s) of the rover's running average speed."""
    min_clearance: float = 0.27
    """Smallest deflection (m from the obstacle's surface): the rover's corner is 0.22 m from
    its centre, so it must pass farther than that whatever its speed."""
    match_tol: float = 0.2
    """Largest centre shift (m) between steps for an entry to count as the linked obstacle."""
    moving_speed: float = 0.05
    """Obstacles faster than this (m/s) count as moving: the rover passes behind them."""
    static_range: float = 1.2
    """Static obstacles whose surface is farther than this (m) are ignored (links form within
    0.73 m of the centre)."""
    moving_range: float = 2.5
    """Moving obstacles farther than this (m) are ignored (the moving-obstacle check looks
    about 2 m ahead)."""
    side_penalty: float = 0.3
    """Cost (as 1 - cos of the turn) of turning against the nearest link's side."""
    boundary_margin: float = 0.3
    """Keep the aim point and the way round obstacles this far inside the arena (m)."""

    def __post_init__(self) -> None:
        if self.r_imp <= 0 or self.enter_margin < 0 or self.release_margin < 0:
            raise ValueError("ObstacleLinkParams: r_imp > 0, margins >= 0 required")
        lo, hi = self.k_scale_range
        if not 0 < lo <= hi:
            raise ValueError("ObstacleLinkParams.k_scale_range must satisfy 0 < lo <= hi")
        if self.min_clearance < 0 or self.match_tol <= 0:
            raise ValueError("ObstacleLinkParams: min_clearance >= 0, match_tol > 0 required")

    @property
    def enter_radius(self) -> float:
        return self.r_imp + self.enter_margin

    @property
    def release_radius(self) -> float:
        return self.r_imp + self.enter_margin + self.release_margin


_TURNS = tuple(
    (math.cos(math.radians(a)), math.sin(math.radians(a))) for a in (30, 60, 90, 120, 150)
)


class Obstacle:
    """One observed obstacle in world coordinates (centre, bounding radius, velocity)."""

    __slots__ = ("cx", "cy", "radius", "vx", "vy", "side")

    def __init__(self, cx: float, cy: float, radius: float, vx: float, vy: float):
        self.cx, self.cy, self.radius, self.vx, self.vy = cx, cy, radius, vx, vy
        self.side = 0.0
        """Side of a link: +1 pass with the obstacle on the right, -1 on the left, 0 unset."""


def obstacle_centre(
    px: float, py: float, nx: float, ny: float, dist: float, radius: float
) -> tuple[float, float]:
    """Centre of an obstacle from the rover position, the vector to its nearest surface point
    and the surface distance (exact for cylinders)."""
    n = math.hypot(nx, ny)
    if n < 1e-9:
        return px, py
    reach = dist + radius if dist >= 0.0 else radius + dist
    sign = 1.0 if dist >= 0.0 else -1.0
    return px + sign * nx / n * reach, py + sign * ny / n * reach


def read_obstacles(
    vals: Sequence[float],
    start: int,
    count: int,
    px: float,
    py: float,
    out: list[Obstacle],
    static_range: float = math.inf,
    moving_range: float = math.inf,
) -> list[Obstacle]:
    """Fill ``out`` with the valid obstacle entries laid out from ``vals[start]``, skipping
    static ones whose surface is farther than ``static_range`` (m) and moving ones farther than
    ``moving_range`` (m)."""
    out.clear()
    for k in range(count):
        b = start + OBSTACLE_STRIDE * k
        dist = vals[b + 2]
        if vals[b + 7] < 0.5 or dist > moving_range:
            break  # entries are nearest first
        vx, vy = vals[b + 3], vals[b + 4]
        if dist > static_range and abs(vx) + abs(vy) < 1e-3:
            continue
        r = vals[b + 5]
        cx, cy = obstacle_centre(px, py, vals[b], vals[b + 1], dist, r)
        out.append(Obstacle(cx, cy, r, vx, vy))
    return out


class ObstacleLinks:
    """Link state of one rover: which obstacles it is linked to, and the deflection."""

    def __init__(
        self,
        p: ObstacleLinkParams,
        dt: float,
        bounds: tuple[float, float, float, float] | None = None,
    ):
        self.p = p
        self.dt = dt
        self.bounds = bounds
        """Arena ``(x_min, x_max, y_min, y_max)`` in m, or None if unknown."""
        self._alpha = 1.0 - math.exp(-dt / p.speed_avg_tau)
        self.seen: list[Obstacle] = []
        self.reset()

    def reset(self) -> None:
        self.links: list[Obstacle] = []
        self.avg_speed = self.p.speed_ref
        self.deflection = max(self.k_impf() * self.p.r_imp, self.p.min_clearance)
        """Deflection ``k_impF * r_imp`` (m, at least ``min_clearance``) of this step."""

    @property
    def linked(self) -> bool:
        return bool(self.links)

    def k_impf(self) -> float:
        """k_impF scaled by the rover's running average speed."""
        lo, hi = self.p.k_scale_range
        scale = min(max(self.avg_speed / self.p.speed_ref, lo), hi)
        return self.p.k_impf * scale

    def radius_of(self, r: float) -> float:
        """Deflection circle (m from the centre) of an obstacle of bounding radius ``r``: the
        surface plus ``k_impF * r_imp`` (eq. 3), never less than ``min_clearance``."""
        return r + self.deflection

    def update(
        self, vals: Sequence[float], start: int, count: int, px: float, py: float, speed: float
    ) -> None:
        """Read the observed obstacles and form, keep or release links (with hysteresis)."""
        p = self.p
        self.avg_speed += self._alpha * (abs(speed) - self.avg_speed)
        self.deflection = max(self.k_impf() * p.r_imp, p.min_clearance)
        seen = read_obstacles(vals, start, count, px, py, self.seen, p.static_range, p.moving_range)
        kept: list[Obstacle] = []
        for link in self.links:
            ob = self._match(link)
            if ob is not None and math.hypot(px - ob.cx, py - ob.cy) <= p.release_radius:
                ob.side = link.side
                kept.append(ob)
        for ob in seen:
            if ob not in kept and math.hypot(px - ob.cx, py - ob.cy) < p.enter_radius:
                kept.append(ob)
        self.links = kept

    def _match(self, link: Obstacle) -> Obstacle | None:
        best, best_d = None, self.p.match_tol + math.hypot(link.vx, link.vy) * self.dt
        for ob in self.seen:
            d = math.hypot(ob.cx - link.cx, ob.cy - link.cy)
            if d < best_d and abs(ob.radius - link.radius) < 1e-3:
                best, best_d = ob, d
        return best

    def steer(self, px: float, py: float, ax: float, ay: float) -> tuple[float, float]:
        """Aim point that keeps the rover outside the deflection circles of linked obstacles.

        If the straight way from the rover ``(px, py)`` to the aim ``(ax, ay)`` enters a linked
        obstacle's circle, the rover takes, among the tangents to the blocking circles (each on
        its link's side) and the aim direction turned by multiples of 30 degrees, the direction
        closest to the aim's that enters no circle (else the one that intrudes least), keeping
        the aim's distance (so its speed).
        """
        ax, ay = self._inside(ax, ay)
        for _ in range(2):
            for link in self.links:
                ax, ay = self._out_of_circle(link, ax, ay, px, py)
        ex, ey = ax - px, ay - py
        length = math.hypot(ex, ey)
        if length < 1e-6 or self._margin(px, py, ex, ey) >= 0.0:
            return ax, ay
        ux, uy = ex / length, ey / length
        cands = sorted(self._directions(px, py, ux, uy))
        for _, tx, ty in cands:
            if self._margin(px, py, tx * length, ty * length) >= 0.0:
                return px + tx * length, py + ty * length
        _, tx, ty = max(
            cands, key=lambda c: self._margin(px, py, c[1] * length, c[2] * length, False)
        )
        return px + tx * length, py + ty * length

    def _directions(self, px: float, py: float, ux: float, uy: float):
        """Candidate unit directions ``(cost, x, y)``: tangents, then turned aims; the cost is
        1 - cos of the turn, plus ``side_penalty`` for turning against the nearest link's side."""
        out = []
        lead, lead_d = None, math.inf
        for link in self.links:
            tx, ty = self._tangent(link, px, py, ux, uy)
            out.append((1.0 - (tx * ux + ty * uy), tx, ty))
            d = math.hypot(link.cx - px, link.cy - py) - link.radius
            if d < lead_d:
                lead, lead_d = link, d
        for c, s in _TURNS:
            for sign in (1.0, -1.0):
                penalty = 0.0 if sign == lead.side else self.p.side_penalty
                out.append((1.0 - c + penalty, ux * c - uy * s * sign, ux * s * sign + uy * c))
        return out

    def _margin(self, px: float, py: float, ex: float, ey: float, stop: bool = True) -> float:
        """Least clearance (m) of the segment from the rover along ``(ex, ey)`` to the linked
        circles (``stop``: return at the first intrusion); segments leading away from a circle
        never intrude on it."""
        ee = ex * ex + ey * ey
        worst = math.inf
        defl = self.deflection
        for link in self.links:
            cx, cy = link.cx - px, link.cy - py
            along = cx * ex + cy * ey
            if along <= 0.0:
                continue
            t = along / ee if along < ee else 1.0
            m = math.hypot(cx - t * ex, cy - t * ey) - link.radius - defl
            if m < worst:
                worst = m
                if stop and m < 0.0:
                    break
        return worst

    def _inside(self, x: float, y: float) -> tuple[float, float]:
        if self.bounds is None:
            return x, y
        m = self.p.boundary_margin
        x0, x1, y0, y1 = self.bounds
        return min(max(x, x0 + m), x1 - m), min(max(y, y0 + m), y1 - m)

    def _out_of_circle(self, link: Obstacle, ax: float, ay: float, px: float, py: float):
        """An aim inside a deflection circle moves radially onto it (the rover cannot reach
        it, and would orbit the obstacle for ever)."""
        big_r = self.radius_of(link.radius)
        dx, dy = ax - link.cx, ay - link.cy
        d = math.hypot(dx, dy)
        if d >= big_r:
            return ax, ay
        if d < 1e-6:
            dx, dy = px - link.cx, py - link.cy
            d = math.hypot(dx, dy) or 1.0
        return link.cx + dx / d * big_r, link.cy + dy / d * big_r

    def _choose_side(self, link: Obstacle, ux: float, uy: float, ex: float, ey: float) -> float:
        """+1 to turn left of the obstacle (it passes on the right), -1 to turn right. A moving
        obstacle is passed behind; a static one on the side the aim lies."""
        if math.hypot(link.vx, link.vy) > self.p.moving_speed:
            side = 1.0 if ux * (-link.vy) - uy * (-link.vx) >= 0.0 else -1.0
        else:
            side = 1.0 if ux * ey - uy * ex >= 0.0 else -1.0
        if self._way_round_fits(link, ux, uy, side) or not self._way_round_fits(
            link, ux, uy, -side
        ):
            return side
        return -side

    def _way_round_fits(self, link: Obstacle, ux: float, uy: float, side: float) -> bool:
        """Whether passing ``link`` on ``side`` stays inside the arena."""
        if self.bounds is None:
            return True
        big_r = self.radius_of(link.radius)
        x, y = link.cx - uy * side * big_r, link.cy + ux * side * big_r
        return self._inside(x, y) == (x, y)

    def _tangent(self, link: Obstacle, px: float, py: float, ex: float, ey: float):
        """Unit direction along the tangent to ``link``'s circle on its side (``(ex, ey)``:
        the aim direction, used to choose the side when the link is new)."""
        cx, cy = link.cx - px, link.cy - py
        d = math.hypot(cx, cy)
        if d < 1e-9:
            return ex, ey
        ux, uy = cx / d, cy / d
        if link.side == 0.0:
            link.side = self._choose_side(link, ux, uy, ex, ey)
        big_r, side = self.radius_of(link.radius), link.side
        if d > big_r:
            beta = math.asin(big_r / d) * side
            cb, sb = math.cos(beta), math.sin(beta)
            return ux * cb - uy * sb, ux * sb + uy * cb
        out = min(1.0, (big_r - d) / 0.1)  # inside the circle: slide round it and out
        tx, ty = -uy * side - ux * out, ux * side - uy * out
        n = math.hypot(tx, ty)
        return tx / n, ty / n
