"""Obstacle motion models: each is a pure function of time, so a replay is exact.

Positions are planar (x, y) in metres, world frame; ``t`` is simulated seconds since reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

MOTION_KINDS = ("static", "linear", "circular", "waypoints")
MAX_MOTION_POINTS = 256
"""Most points a motion may have (a field limit that value checks read before the items)."""


@dataclass(frozen=True)
class Motion:
    """How an obstacle moves.

    kind: "static" | "linear" (back and forth between ``start`` and ``end``) |
        "circular" (around ``center`` with ``radius``) | "waypoints" (closed patrol loop).
    speed: path speed in m/s (linear, waypoints) or rim speed in m/s (circular).
    phase_s: time offset in seconds added to ``t`` (to time a crossing).
    points: linear: (start, end); circular: (center,); waypoints: the loop's corners.
    radius: circle radius in metres (circular only).
    """

    kind: str = "static"
    speed: float = 0.0
    phase_s: float = 0.0
    points: tuple[tuple[float, float], ...] = field(
        default=(), metadata={"max_items": MAX_MOTION_POINTS}
    )
    radius: float = 0.0

    def position_at(self, base: tuple[float, float], t: float) -> tuple[float, float]:
        """Planar position at time ``t``; ``base`` is the obstacle's static position."""
        if self.kind == "static" or self.speed == 0.0:
            return self._rest(base)
        s = self.speed * (t + self.phase_s)
        if self.kind == "linear":
            return _ping_pong(self.points[0], self.points[1], s)
        if self.kind == "circular":
            cx, cy = self.points[0]
            ang = s / self.radius
            return (cx + self.radius * math.cos(ang), cy + self.radius * math.sin(ang))
        return _loop(self.points, s)

    def velocity_at(self, base: tuple[float, float], t: float) -> tuple[float, float]:
        """Planar velocity (m/s) at time ``t`` (the exact derivative of ``position_at``)."""
        if self.kind == "static" or self.speed == 0.0:
            return (0.0, 0.0)
        s = self.speed * (t + self.phase_s)
        if self.kind == "circular":
            ang = s / self.radius
            return (-self.speed * math.sin(ang), self.speed * math.cos(ang))
        if self.kind == "linear":
            (ax, ay), (bx, by) = self.points[0], self.points[1]
            length = math.hypot(bx - ax, by - ay)
            if length == 0.0:
                return (0.0, 0.0)
            sign = 1.0 if s % (2 * length) <= length else -1.0
            k = sign * self.speed / length
            return (k * (bx - ax), k * (by - ay))
        return _loop_velocity(self.points, s, self.speed)

    def swept_points(self, base: tuple[float, float]) -> tuple[tuple[float, float], ...]:
        """The polyline the obstacle's centre can occupy (for validation and plotting)."""
        if self.kind == "static" or self.speed == 0.0:
            return (self._rest(base),)
        if self.kind == "linear":
            return self.points[:2]
        if self.kind == "circular":
            cx, cy = self.points[0]
            n = 32
            return tuple(
                (
                    cx + self.radius * math.cos(2 * math.pi * i / n),
                    cy + self.radius * math.sin(2 * math.pi * i / n),
                )
                for i in range(n + 1)
            )
        return (*self.points, self.points[0])

    def _rest(self, base: tuple[float, float]) -> tuple[float, float]:
        return base


def _ping_pong(a: tuple[float, float], b: tuple[float, float], s: float) -> tuple[float, float]:
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    if length == 0.0:
        return a
    u = s % (2 * length)
    if u > length:
        u = 2 * length - u
    f = u / length
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))


def _loop(points: tuple[tuple[float, float], ...], s: float) -> tuple[float, float]:
    segs = [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]
    lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in segs]
    total = sum(lengths)
    if total == 0.0:
        return points[0]
    u = s % total
    for (a, b), seg_len in zip(segs, lengths, strict=True):
        if u <= seg_len and seg_len > 0:
            f = u / seg_len
            return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
        u -= seg_len
    return points[0]


def _loop_velocity(
    points: tuple[tuple[float, float], ...], s: float, speed: float
) -> tuple[float, float]:
    segs = [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]
    lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in segs]
    total = sum(lengths)
    if total == 0.0:
        return (0.0, 0.0)
    u = s % total
    for (a, b), seg_len in zip(segs, lengths, strict=True):
        if u <= seg_len and seg_len > 0:
            return (speed * (b[0] - a[0]) / seg_len, speed * (b[1] - a[1]) / seg_len)
        u -= seg_len
    return (0.0, 0.0)
