"""Temporary impedance links from a rover to obstacles (paper eq. 3).

When the rover enters the deflection region (radius ``r_imp``) of a low obstacle or of a moving
tall one (the paper; with ``tall`` also of a static tall one, an addition) it links to it and
disconnects from the leader (see ``ExpertRoverPolicy``), and is deflected ``dx = k_impF * r_imp``
away from the obstacle's surface, ``k_impF`` scaled by the rover's average speed, never less than
``min_clearance`` (the rover's footprint). The deflection is a keep-out circle of that width
around the obstacle's surface: an aim point inside it is moved onto it, and if the way to the aim
crosses a linked circle the rover heads along that circle's tangent on the link's side (chosen
once, when the link forms: the side the aim lies on), for a moving obstacle along the edge of its
collision cone (``relative``), or (``turn_search``) along the aim direction turned by the least
multiple of 30 degrees that is clear of every linked circle. Addition: ``boundary`` (aims and
ways round stay inside the arena). The link is released only
beyond the larger release radius, so it cannot chatter at the boundary.

Obstacles in the observation carry no identity, so a link is matched to the entry whose centre
lies nearest to where the linked obstacle was last seen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from agents.expert.columns import DEFAULT_OBSTACLES, TableColumns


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
    tall: bool = True
    """Addition: link to tall obstacles too (the paper links to low ones only: tall ones are
    the drone APF's job, and the rover follows the drone's path round them)."""
    moving_tall: bool = True
    """Link to moving tall obstacles (the paper: in its dynamic runs the rover deflects round
    the moving obstacle the drone also deflected from; the drone's path, planned round where a
    mover was, does not keep the rover clear of where it goes next)."""
    tall_while_linked: bool = True
    """While already linked (disconnected, off the drone's path) also link to static tall
    obstacles: the drone's path keeps the rover clear of them only while it is on that path."""
    turn_search: bool = True
    """When no tangent (or cone edge) is clear -- another linked circle blocks it -- try the
    aim direction turned by 30..150 degrees, with a penalty for turning against the nearest
    link's side: the way out of *all* linked deflection regions (on in both profiles)."""
    boundary: bool = True
    """Addition: keep the aim and the way round obstacles inside the arena (when known)."""
    react_time: float = 1.0
    """A moving obstacle closing in at speed c links ``c * react_time`` (m) earlier (and is
    released that much later): a fixed trigger radius leaves too little time against a mover
    (the rover turns before it drives round)."""
    relative: bool = True
    """A moving linked obstacle is steered round in its own frame (its circle moves on while
    the rover passes): the tangents of eq. 3's deflection circle for a moving obstacle."""
    disconnect: bool = True
    """While linked the rover is disconnected from the leader (the paper); False keeps the
    aim following the leader (the deflection alone steers round the obstacle)."""
    coast_min_speed: float = 0.2
    """While disconnected the reference moves on along the leader's recorded path at the
    speed it had, at least this (m/s), so a rover linked at rest cannot stall."""

    def __post_init__(self) -> None:
        if self.r_imp <= 0 or self.enter_margin < 0 or self.release_margin < 0:
            raise ValueError("ObstacleLinkParams: r_imp > 0, margins >= 0 required")
        lo, hi = self.k_scale_range
        if not 0 < lo <= hi:
            raise ValueError("ObstacleLinkParams.k_scale_range must satisfy 0 < lo <= hi")
        if self.min_clearance < 0 or self.match_tol <= 0:
            raise ValueError("ObstacleLinkParams: min_clearance >= 0, match_tol > 0 required")
        if self.coast_min_speed < 0:
            raise ValueError("ObstacleLinkParams.coast_min_speed must be >= 0")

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

    __slots__ = ("cx", "cy", "radius", "vx", "vy", "side", "low")

    def __init__(
        self, cx: float, cy: float, radius: float, vx: float, vy: float, low: bool = False
    ):
        self.cx, self.cy, self.radius, self.vx, self.vy = cx, cy, radius, vx, vy
        self.low = low
        """True for a low (ground) obstacle."""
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
    cols: TableColumns = DEFAULT_OBSTACLES,
) -> list[Obstacle]:
    """Fill ``out`` with the valid obstacle entries laid out from ``vals[start]`` (rows of
    ``cols``), skipping static ones whose surface is farther than ``static_range`` (m) and
    moving ones farther than ``moving_range`` (m)."""
    out.clear()
    c = cols
    inx, iny, idist, ivx, ivy = c["near_dx"], c["near_dy"], c["dist"], c["vx"], c["vy"]
    ir, ilow, ivalid = c["radius"], c["is_low"], c["valid"]
    for k in range(count):
        b = start + c.stride * k
        dist = vals[b + idist]
        if vals[b + ivalid] < 0.5 or dist > moving_range:
            break  # entries are nearest first
        vx, vy = vals[b + ivx], vals[b + ivy]
        if dist > static_range and abs(vx) + abs(vy) < 1e-3:
            continue
        r = vals[b + ir]
        cx, cy = obstacle_centre(px, py, vals[b + inx], vals[b + iny], dist, r)
        out.append(Obstacle(cx, cy, r, vx, vy, vals[b + ilow] >= 0.5))
    return out


def _moving(ob: Obstacle, threshold: float) -> bool:
    return abs(ob.vx) + abs(ob.vy) > threshold


class ObstacleLinks:
    """Link state of one rover: which obstacles it is linked to, and the deflection."""

    def __init__(
        self,
        p: ObstacleLinkParams,
        dt: float,
        bounds: tuple[float, float, float, float] | None = None,
        cols: TableColumns = DEFAULT_OBSTACLES,
    ):
        self.p = p
        self.dt = dt
        self.cols = cols
        """Where each obstacle entry sits in an observation row (from the layout)."""
        self.bounds = bounds if p.boundary else None
        """Arena ``(x_min, x_max, y_min, y_max)`` in m, or None if unknown or not used."""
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

    @property
    def moving_linked(self) -> bool:
        """Whether a moving obstacle is among the links."""
        return any(_moving(link, self.p.moving_speed) for link in self.links)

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
        self,
        vals: Sequence[float],
        start: int,
        count: int,
        px: float,
        py: float,
        speed: float,
        vx: float = 0.0,
        vy: float = 0.0,
    ) -> None:
        """Read the observed obstacles and form, keep or release links (with hysteresis);
        ``(vx, vy)``: the rover's velocity (m/s), for the closing speed of moving ones."""
        p = self.p
        self.avg_speed += self._alpha * (abs(speed) - self.avg_speed)
        self.deflection = max(self.k_impf() * p.r_imp, p.min_clearance)
        seen = read_obstacles(
            vals, start, count, px, py, self.seen, p.static_range, p.moving_range, self.cols
        )
        kept: list[Obstacle] = []
        for link in self.links:
            ob = self._match(link)
            if ob is not None and self._reach(ob, px, py, vx, vy) <= p.release_radius:
                # a mover that turned back: the side chosen for its old motion no longer holds
                turned = ob.vx * link.vx + ob.vy * link.vy < 0.0
                ob.side = 0.0 if turned else link.side
                kept.append(ob)
        off_path = p.tall_while_linked and bool(self.links)
        for ob in seen:
            if not (
                ob.low or p.tall or off_path or (p.moving_tall and _moving(ob, p.moving_speed))
            ):
                continue
            if ob not in kept and self._reach(ob, px, py, vx, vy) < p.enter_radius:
                kept.append(ob)
        self.links = kept

    def _reach(self, ob: Obstacle, px: float, py: float, vx: float, vy: float) -> float:
        """Centre distance (m) of ``ob`` compared with the link radii: for a moving obstacle
        closing in, shortened by the way it closes in ``react_time``, so the link forms (and
        the deflection starts) in time, not at a fixed distance."""
        dx, dy = ob.cx - px, ob.cy - py
        d = math.hypot(dx, dy)
        if self.p.react_time <= 0.0 or not _moving(ob, self.p.moving_speed) or d < 1e-9:
            return d
        closing = -((ob.vx - vx) * dx + (ob.vy - vy) * dy) / d
        return d - max(closing, 0.0) * self.p.react_time

    def _match(self, link: Obstacle) -> Obstacle | None:
        best, best_d = None, self.p.match_tol + math.hypot(link.vx, link.vy) * self.dt
        for ob in self.seen:
            d = math.hypot(ob.cx - link.cx, ob.cy - link.cy)
            if d < best_d and abs(ob.radius - link.radius) < 1e-3 and ob.low == link.low:
                best, best_d = ob, d
        return best

    def steer(
        self, px: float, py: float, ax: float, ay: float, tau: float = 1.0, cruise: float = 0.5
    ) -> tuple[float, float]:
        """Aim point that keeps the rover outside the deflection circles of linked obstacles.

        The aim, reached in ``horizon = max(tau, distance / cruise)`` s (the tracker's law),
        stands for a velocity. If the straight way to it enters a linked obstacle's circle, the
        rover takes the candidate velocity closest to it that enters no circle (else the one
        that intrudes least). Candidates: for a static link, the aim direction turned onto the
        tangent to its circle on the link's side (same speed); for a moving link (with
        ``relative``), the velocity closest to the aim's whose motion relative to the obstacle
        runs along the tangent on the link's side (the edge of its collision cone: the rover
        may slow down to let it pass); with ``turn_search`` also the aim direction turned by
        multiples of 30 degrees. Moving links are checked in their own frame.
        """
        ax, ay = self._inside(ax, ay)
        for _ in range(2):
            for link in self.links:
                if not self._relative(link):
                    ax, ay = self._out_of_circle(link, ax, ay, px, py)
        ex, ey = ax - px, ay - py
        length = math.hypot(ex, ey)
        if length < 1e-6:
            return ax, ay
        horizon = max(tau, length / cruise)
        if self._margin(px, py, ex, ey, horizon) >= 0.0:
            return ax, ay
        cands = sorted(self._candidates(px, py, ex, ey, horizon, cruise * horizon))
        for _, dx, dy in cands:
            if self._margin(px, py, dx, dy, horizon) >= 0.0:
                return px + dx, py + dy
        _, dx, dy = max(cands, key=lambda c: self._margin(px, py, c[1], c[2], horizon, False))
        return px + dx, py + dy

    def _relative(self, link: Obstacle) -> bool:
        """Whether ``link`` is steered round in its own moving frame."""
        return self.p.relative and _moving(link, self.p.moving_speed)

    def _candidates(
        self, px: float, py: float, ex: float, ey: float, horizon: float, reach: float
    ) -> list[tuple[float, float, float]]:
        """Candidate displacements over ``horizon`` ``(cost, dx, dy)`` for the wanted one
        ``(ex, ey)``; the cost is the distance from it (plus ``side_penalty`` times its length
        for turned aims against the nearest link's side); none longer than ``reach``."""
        out = []
        length = math.hypot(ex, ey)
        ux, uy = ex / length, ey / length
        lead, lead_d = None, math.inf
        for link in self.links:
            if self._relative(link):
                dx, dy = self._cone_edge(link, px, py, ex, ey, horizon, reach)
            else:
                tx, ty = self._tangent(link, px, py, ux, uy)
                dx, dy = tx * length, ty * length
            out.append((math.hypot(dx - ex, dy - ey), dx, dy))
            d = math.hypot(link.cx - px, link.cy - py) - link.radius
            if d < lead_d:
                lead, lead_d = link, d
        if not self.p.turn_search:
            return out
        for c, s in _TURNS:
            for sign in (1.0, -1.0):
                penalty = 0.0 if sign == lead.side else self.p.side_penalty
                dx, dy = (ux * c - uy * s * sign) * length, (ux * s * sign + uy * c) * length
                out.append((math.hypot(dx - ex, dy - ey) + penalty * length, dx, dy))
        return out

    def _cone_edge(
        self,
        link: Obstacle,
        px: float,
        py: float,
        ex: float,
        ey: float,
        horizon: float,
        reach: float,
    ) -> tuple[float, float]:
        """Displacement closest to ``(ex, ey)`` whose motion relative to the moving ``link``
        (``horizon`` s of its velocity) runs along the tangent to its circle on the link's side
        (chosen, when new, as the side needing the smaller change), at most ``reach`` long."""
        wx, wy = link.vx * horizon, link.vy * horizon
        if link.side == 0.0:
            costs = []
            for side in (1.0, -1.0):
                link.side = side
                dx, dy = self._cone_edge(link, px, py, ex, ey, horizon, reach)
                costs.append((math.hypot(dx - ex, dy - ey), side))
            link.side = min(costs)[1]
        tx, ty = self._tangent(link, px, py, ex, ey)
        k = max((ex - wx) * tx + (ey - wy) * ty, 0.0)
        dx, dy = wx + k * tx, wy + k * ty
        n = math.hypot(dx, dy)
        if n > reach:
            dx, dy = dx * reach / n, dy * reach / n
        return dx, dy

    def _margin(
        self, px: float, py: float, ex: float, ey: float, horizon: float, stop: bool = True
    ) -> float:
        """Least clearance (m) of the way from the rover along ``(ex, ey)`` (done in
        ``horizon`` s) to the linked circles, in each moving link's frame with ``relative``
        (``stop``: return at the first intrusion); ways leading away from a circle never
        intrude on it."""
        worst = math.inf
        defl = self.deflection
        for link in self.links:
            rx, ry = ex, ey
            if self._relative(link):
                rx, ry = ex - link.vx * horizon, ey - link.vy * horizon
            cx, cy = link.cx - px, link.cy - py
            along = cx * rx + cy * ry
            if along <= 0.0:
                continue
            ee = rx * rx + ry * ry
            t = along / ee if along < ee else 1.0
            m = math.hypot(cx - t * rx, cy - t * ry) - link.radius - defl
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
        """+1 to turn left of the obstacle (it passes on the right), -1 to turn right: the side
        the aim lies (a moving obstacle without ``relative``: the side behind it)."""
        if not self.p.relative and _moving(link, self.p.moving_speed):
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

    def _tangent(
        self, link: Obstacle, px: float, py: float, ex: float, ey: float
    ) -> tuple[float, float]:
        """Unit direction from the rover along the tangent to ``link``'s circle on its side
        (``(ex, ey)``: the aim direction, used to choose the side when the link is new)."""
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
