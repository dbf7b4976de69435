"""The branchy pieces of the rover expert for one row, on scalar ``Obstacle`` objects.

The batched rover (``agents.batched.rover_vec``) runs these only for the rows (and entries)
its filters pick; each is the scalar code's loop body, with the same float operations, so a
row is bit-identical to ``ExpertRoverPolicy``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from agents.expert.avoidance import BrakeParams
from agents.expert.follower import Obstacle, ObstacleLinks, _moving


def update_links(
    links: ObstacleLinks,
    seen: list[Obstacle],
    px: float,
    py: float,
    vx: float,
    vy: float,
) -> None:
    """``ObstacleLinks.update`` after its reading step: ``seen`` are this step's obstacles
    (``links.avg_speed`` and ``deflection`` are kept by the caller)."""
    p = links.p
    links.seen = seen
    kept: list[Obstacle] = []
    for link in links.links:
        ob = links._match(link)
        if ob is not None and links._reach(ob, px, py, vx, vy) <= p.release_radius:
            turned = ob.vx * link.vx + ob.vy * link.vy < 0.0
            ob.side = 0.0 if turned else link.side
            kept.append(ob)
    off_path = p.tall_while_linked and bool(links.links)
    for ob in seen:
        if not (ob.low or p.tall or off_path or (p.moving_tall and _moving(ob, p.moving_speed))):
            continue
        if ob not in kept and links._reach(ob, px, py, vx, vy) < p.enter_radius:
            kept.append(ob)
    links.links = kept


def brake_row(
    obstacles: Sequence[tuple[float, float, float]],
    px: float,
    py: float,
    c: float,
    s: float,
    v: float,
    p: BrakeParams,
) -> float:
    """``avoidance.brake``'s loop over the static obstacles ``(cx, cy, radius)`` it may act
    on, in order."""
    for cx, cy, r in obstacles:
        dx, dy = cx - px, cy - py
        d = math.hypot(dx, dy)
        if d < 1e-9:
            continue
        sign = 1.0 if v > 0.0 else -1.0
        toward = (c * dx + s * dy) / d * sign
        if toward <= 0.0 or abs(c * dy - s * dx) > r + p.corridor:
            continue
        allowed = p.gain * max(d - r - p.stop_distance, 0.0)
        if abs(v) * toward > allowed:
            v = math.copysign(allowed / toward, v)
    return v


def guard_row(
    obstacles: Sequence[tuple[float, float, float]],
    px: float,
    py: float,
    c: float,
    s: float,
    v: float,
    w: float,
    p: BrakeParams,
) -> tuple[float, float]:
    """``avoidance.turn_guard``'s loop over the static obstacles ``(cx, cy, radius)`` near
    enough to matter, in order."""
    for cx, cy, r in obstacles:
        dx, dy = cx - px, cy - py
        d = math.hypot(dx, dy)
        if d - r >= p.turn_clearance or d < 1e-9:
            continue
        toward = (c * dx + s * dy) / d
        if toward > 0.3:
            return min(v, -p.clear_speed), 0.0
        if toward < -0.3:
            return max(v, p.clear_speed), 0.0
        return (v if v != 0.0 else p.clear_speed), 0.0
    return v, w
