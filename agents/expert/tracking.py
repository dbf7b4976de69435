"""Point tracker of the differential-drive rover (the paper's "PID path follower").

Pure-pursuit style: the desired speed is ``|aim - position| / tau`` (or a speed given by the
caller: on the leader's path, the along-path distance to the reference point over ``tau``),
capped at the cruise speed; the forward speed is that times cos(heading error) to
``heading_exp`` (so the rover slows as the heading error grows, and stops to turn in place beyond
``turn_in_place_rad``); the yaw rate is a P law on the heading error. A target close behind the
rover is reached by reversing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RoverTrackerParams:
    """Gains and limits of the rover's tracker."""

    cruise_speed: float = 0.5
    """Largest commanded forward speed (m/s); above the leader's 0.35 m/s so the rover can
    catch up after a deflection."""
    tau: float = 1.0
    """Time (s) in which the rover aims to close the distance to its aim point."""
    lookahead_s: float = 1.0
    """The aim leads the reference point by this many seconds of its velocity (with
    ``tau`` equal to it, the rover keeps up with a steadily moving reference)."""
    path_lookahead_m: float = 0.25
    """On the leader's path the rover steers to the path point this far (m) ahead of its own
    nearest point on the path (pure pursuit: cuts a bend of radius R by about
    ``path_lookahead_m**2 / (2 R)``)."""
    k_heading: float = 3.0
    """Heading-error gain (1/s) -> yaw rate."""
    heading_exp: float = 2.0
    """Forward speed scales with cos(heading error) to this power."""
    turn_in_place_rad: float = 1.2
    """Heading error (rad) beyond which the rover stops and turns in place."""
    reverse_radius: float = 0.35
    """An aim point behind the rover and closer than this (m) is reached by reversing."""
    reverse_from_movers: bool = True
    """While linked to a moving obstacle, reach an aim behind by reversing instead of turning
    in place first (turning on the spot in front of a mover is how it hits the rover)."""
    stop_radius: float = 0.04
    """Within this distance (m) of a resting aim point the rover stops."""

    def __post_init__(self) -> None:
        for name in ("cruise_speed", "tau", "k_heading", "turn_in_place_rad"):
            if getattr(self, name) <= 0:
                raise ValueError(f"RoverTrackerParams.{name} must be positive")
        if self.lookahead_s < 0 or self.path_lookahead_m < 0:
            raise ValueError("RoverTrackerParams: lookahead_s and path_lookahead_m must be >= 0")


def wrap_angle(a: float) -> float:
    """Angle wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def track_point(
    ex: float,
    ey: float,
    cos_yaw: float,
    sin_yaw: float,
    p: RoverTrackerParams,
    reverse_ok: bool = False,
    speed: float | None = None,
) -> tuple[float, float]:
    """Forward speed (m/s) and yaw rate (rad/s) toward a point at world offset ``(ex, ey)``;
    ``reverse_ok`` allows reversing to a point behind at any distance; ``speed`` (m/s, >= 0)
    replaces ``distance / tau`` as the desired speed."""
    rho = math.hypot(ex, ey)
    if rho < p.stop_radius:
        return 0.0, 0.0
    fwd = (ex * cos_yaw + ey * sin_yaw) / rho
    alpha = math.atan2(cos_yaw * ey - sin_yaw * ex, cos_yaw * ex + sin_yaw * ey)
    u = min(rho / p.tau if speed is None else max(speed, 0.0), p.cruise_speed)
    if fwd < 0.0 and (reverse_ok or rho < p.reverse_radius):
        return -u * (-fwd) ** p.heading_exp, p.k_heading * wrap_angle(alpha + math.pi)
    if abs(alpha) > p.turn_in_place_rad:
        return 0.0, p.k_heading * alpha
    return u * max(fwd, 0.0) ** p.heading_exp, p.k_heading * alpha
