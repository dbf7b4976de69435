"""Safety layers of the rover (not in the paper; on by default, ``enabled=False`` to drop).

``MovingObstacleCheck``: the paper's links react to where obstacles are now, so a moving
obstacle can still run into a rover that is deflecting round it. When a moving obstacle is near,
the rover's nominal command (forward speed, yaw rate) is rolled out as an arc over a short
horizon against every obstacle moving at its observed constant velocity. If the rollout comes
closer than the clearance (and closer than the rover is now, so a rover already too close may
still back off), a fixed set of alternative arcs is tried in order of how close to the aim point
they end, and the first conflict-free one is taken (else the least bad); it is kept while it
stays conflict-free and the nominal command does not, so the rover does not dither. Static
obstacles are checked over a shorter horizon, so an evasion does not run into them. Arcs are
tabulated once in the body frame.

``brake``: limits the forward speed toward a static obstacle in the rover's way, so it cannot
drive its corners into it while turning toward a deflected aim point. ``turn_guard``: no turning
with a corner against a static obstacle (``BrakeParams.turn_guard``, switchable on its own).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from agents.expert.follower import Obstacle


@dataclass(frozen=True)
class AvoidParams:
    """Moving-obstacle command check of the rover."""

    enabled: bool = True
    """Off = the paper's controller only (links at current obstacle positions)."""
    horizon_s: float = 2.0
    """Look-ahead (s) against moving obstacles."""
    samples: int = 6
    """Rollout instants over the horizon."""
    static_horizon_s: float = 1.0
    """Look-ahead (s) against static obstacles (guards the evasive commands)."""
    clearance: float = 0.30
    """Required centre-to-surface distance from a moving obstacle (m)."""
    static_clearance: float = 0.27
    """... and from a static one (m): the rover's corner is 0.22 m from its centre, and
    evasions must not push it into the static field (over 150 dynamic runs, 0.24 gave 6 more
    static collisions; 0.30 made the rover stall in narrow gaps, 53 time-outs)."""
    moving_speed: float = 0.05
    """Obstacles faster than this (m/s) count as moving."""
    speeds: tuple[float, ...] = (0.6, 0.3, 0.0, -0.3, -0.6)
    """Forward speeds (m/s) of the alternative arcs."""
    yaw_rates: tuple[float, ...] = (-1.5, 0.0, 1.5)
    """Yaw rates (rad/s) of the alternative arcs."""
    ref_s: float = 1.0
    """Alternatives are scored by their distance to the aim point after this time (s)."""
    boundary_margin: float = 0.25
    """Arcs must stay this far inside the arena (m), when the arena is known."""

    def __post_init__(self) -> None:
        if self.horizon_s <= 0 or self.samples < 1 or self.static_horizon_s < 0:
            raise ValueError("AvoidParams: horizon_s > 0, samples >= 1, static_horizon_s >= 0")


def arc_table(v: float, w: float, times: Sequence[float]) -> tuple[tuple[float, float], ...]:
    """Body-frame displacement (m) after each time of driving at speed ``v`` and yaw rate ``w``."""
    out = []
    for t in times:
        if abs(w) < 1e-6:
            out.append((v * t, 0.0))
        else:
            out.append((v / w * math.sin(w * t), v / w * (1.0 - math.cos(w * t))))
    return tuple(out)


class MovingObstacleCheck:
    """Replaces a rover command that would run into a moving obstacle by a safe one."""

    def __init__(self, p: AvoidParams):
        self.p = p
        self._times = [p.horizon_s * (k + 1) / p.samples for k in range(p.samples)]
        self._n_static = sum(1 for t in self._times if t <= p.static_horizon_s + 1e-9)
        self._cands = [(v, w, arc_table(v, w, self._times)) for v in p.speeds for w in p.yaw_rates]
        self._vmax = max(abs(v) for v in p.speeds)
        self._k_ref = min(range(p.samples), key=lambda k: abs(self._times[k] - p.ref_s))
        self.bounds: tuple[float, float, float, float] | None = None
        """Arena ``(x_min, x_max, y_min, y_max)``; arcs leaving it count as conflicts."""
        self.reset()

    def reset(self) -> None:
        self.active = False
        self._last_cand: tuple | None = None

    def _relevant(
        self, obstacles: Sequence[Obstacle], px: float, py: float
    ) -> tuple[list[Obstacle], int]:
        """Obstacles that some candidate arc could come near within its horizon, and how many
        of them move."""
        p, vmax = self.p, self._vmax
        out, n_moving = [], 0
        for ob in obstacles:
            sp = abs(ob.vx) + abs(ob.vy)
            moving = sp > p.moving_speed
            if moving:
                reach = (vmax + sp) * p.horizon_s + ob.radius + p.clearance
            else:
                reach = vmax * p.static_horizon_s + ob.radius + p.static_clearance
            dx, dy = ob.cx - px, ob.cy - py
            if dx * dx + dy * dy < reach * reach:
                out.append(ob)
                n_moving += moving
        return out, n_moving

    def margin(
        self,
        arc,
        obstacles: Sequence[Obstacle],
        px: float,
        py: float,
        c: float,
        s: float,
        stop: bool = True,
        moving_only: bool = False,
    ) -> float:
        """Worst clearance excess (m) of an arc, counting only instants closer than required and
        closer than now (so a rover already too close may back off); with ``stop`` the first
        conflict returns at once; ``moving_only`` skips static obstacles and the boundary."""
        p = self.p
        worst = math.inf
        if self.bounds is not None and not moving_only:
            worst = self._boundary_margin(arc, px, py, c, s)
            if stop and worst < 0.0:
                return worst
        for ob in obstacles:
            if abs(ob.vx) + abs(ob.vy) > p.moving_speed:
                m = self._path_margin(arc, ob, len(self._times), p.clearance, px, py, c, s)
            elif moving_only:
                continue
            else:
                m = self._path_margin(arc, ob, self._n_static, p.static_clearance, px, py, c, s)
            if m < worst:
                worst = m
                if stop and worst < 0.0:
                    break
        return worst

    def _path_margin(
        self, arc, ob: Obstacle, n: int, clearance: float, px: float, py: float, c: float, s: float
    ) -> float:
        """Closest approach (m, beyond ``clearance``) of the first ``n`` samples of an arc to
        one obstacle, over the straight pieces between samples, closing in only."""
        hypot, times = math.hypot, self._times
        need = ob.radius + clearance
        rx, ry = px - ob.cx, py - ob.cy  # rover relative to the obstacle, now
        ax, ay = rx, ry
        d0 = hypot(ax, ay)
        ovx, ovy = ob.vx, ob.vy
        worst = math.inf
        for k in range(n):
            bx, by = arc[k]
            t = times[k]
            dx = rx + c * bx - s * by - ovx * t
            dy = ry + s * bx + c * by - ovy * t
            ex, ey = dx - ax, dy - ay
            ee = ex * ex + ey * ey
            f = -(ax * ex + ay * ey) / ee if ee > 1e-12 else 0.0
            if f <= 0.0:
                dist = hypot(ax, ay)
            elif f >= 1.0:
                dist = hypot(dx, dy)
            else:
                dist = hypot(ax + f * ex, ay + f * ey)
            ax, ay = dx, dy
            m = dist - need
            if m < worst and (m >= 0.0 or dist < d0 - 0.01):
                worst = m
        return worst

    def _boundary_margin(self, arc, px: float, py: float, c: float, s: float) -> float:
        x0, x1, y0, y1 = self.bounds
        m = self.p.boundary_margin
        worst = math.inf
        for k in range(self._n_static):
            bx, by = arc[k]
            x, y = px + c * bx - s * by, py + s * bx + c * by
            worst = min(worst, x - x0 - m, x1 - m - x, y - y0 - m, y1 - m - y)
        return worst

    def choose(
        self,
        obstacles: Sequence[Obstacle],
        px: float,
        py: float,
        c: float,
        s: float,
        v: float,
        w: float,
        aim: tuple[float, float],
    ) -> tuple[float, float]:
        """Command ``(speed, yaw rate)`` to use instead of the nominal ``(v, w)``; ``aim`` is
        the world point the rover is heading for (alternatives are scored by how close to it
        they end after ``ref_s``)."""
        p = self.p
        if not p.enabled:
            return v, w
        near, n_moving = self._relevant(obstacles, px, py)
        if not n_moving:
            self.active = False
            return v, w
        nominal = arc_table(v, w, self._times)
        if self.margin(nominal, near, px, py, c, s, moving_only=True) >= 0.0:
            self.active = False
            return v, w
        was_active, self.active = self.active, True
        last = self._last_cand
        if was_active and last is not None and self.margin(last[2], near, px, py, c, s) >= 0.0:
            return last[0], last[1]  # commit to an evasion while it stays clear
        ex, ey = aim[0] - px, aim[1] - py
        k_ref = self._k_ref
        ranked = []
        for cand in self._cands:
            bx, by = cand[2][k_ref]
            ranked.append((math.hypot(c * bx - s * by - ex, s * bx + c * by - ey), cand))
        ranked.sort(key=_first)
        for _, cand in ranked:
            if self.margin(cand[2], near, px, py, c, s) >= 0.0:
                self._last_cand = cand
                return cand[0], cand[1]
        _, cand = max(ranked, key=lambda r: self.margin(r[1][2], near, px, py, c, s, False))
        self._last_cand = None  # no clear alternative: re-choose every step
        return cand[0], cand[1]


def _first(item: tuple) -> float:
    return item[0]


@dataclass(frozen=True)
class BrakeParams:
    """Last-resort speed limit of the rover toward nearby obstacles (not in the paper)."""

    enabled: bool = True
    """Off = no braking layer (``brake``)."""
    turn_guard: bool = True
    """Off = no turn guard (``turn_guard``): a separate addition."""
    stop_distance: float = 0.25
    """Centre-to-surface distance (m) at which the rover may no longer close in: beyond its
    0.22 m corner radius, so it can still turn in place there."""
    gain: float = 1.5
    """Allowed closing speed per metre of distance beyond ``stop_distance`` (1/s)."""
    moving_speed: float = 0.05
    """Obstacles faster than this (m/s) are left to the moving-obstacle check."""
    corridor: float = 0.25
    """Only obstacles whose surface comes within this lateral distance (m) of the rover's line
    of travel are braked for (half the rover's width plus margin)."""
    turn_clearance: float = 0.24
    """Closer than this (m, centre to surface) to a static obstacle the rover does not turn
    (its corners, 0.22 m out, would swing into it): it first backs off or drives clear."""
    clear_speed: float = 0.1
    """Speed (m/s) at which it drives clear before turning again."""


def brake(
    obstacles: Sequence[Obstacle],
    px: float,
    py: float,
    c: float,
    s: float,
    v: float,
    p: BrakeParams,
) -> float:
    """Forward speed ``v`` (m/s) limited so that the rover closes in on no static obstacle faster
    than ``gain * (distance - stop_distance)``; ``(c, s)`` is the heading."""
    if not p.enabled or v == 0.0:
        return v
    for ob in obstacles:
        if abs(ob.vx) + abs(ob.vy) > p.moving_speed:
            continue
        dx, dy = ob.cx - px, ob.cy - py
        d = math.hypot(dx, dy)
        if d < 1e-9:
            continue
        sign = 1.0 if v > 0.0 else -1.0
        toward = (c * dx + s * dy) / d * sign
        if toward <= 0.0 or abs(c * dy - s * dx) > ob.radius + p.corridor:
            continue
        allowed = p.gain * max(d - ob.radius - p.stop_distance, 0.0)
        if abs(v) * toward > allowed:
            v = math.copysign(allowed / toward, v)
    return v


def turn_guard(
    obstacles: Sequence[Obstacle],
    px: float,
    py: float,
    c: float,
    s: float,
    v: float,
    w: float,
    p: BrakeParams,
) -> tuple[float, float]:
    """Command ``(v, w)`` without turning while a static obstacle is within ``turn_clearance``:
    the rover backs away from one ahead, drives on from one behind, and keeps going straight
    past one beside it."""
    if not p.turn_guard or w == 0.0:
        return v, w
    for ob in obstacles:
        if abs(ob.vx) + abs(ob.vy) > p.moving_speed:
            continue
        dx, dy = ob.cx - px, ob.cy - py
        d = math.hypot(dx, dy)
        if d - ob.radius >= p.turn_clearance or d < 1e-9:
            continue
        toward = (c * dx + s * dy) / d
        if toward > 0.3:
            return min(v, -p.clear_speed), 0.0
        if toward < -0.3:
            return max(v, p.clear_speed), 0.0
        return (v if v != 0.0 else p.clear_speed), 0.0
    return v, w
