"""Path-following control laws: lookahead point + proportional control, in SI units.

Drone: velocity setpoint toward the lookahead point at cruise speed, slowing near the goal.
Rover (differential drive): yaw rate proportional to the heading error to the lookahead point,
forward speed scaled by the cosine of that error (turn in place when it is large).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MIN_CRUISE_SPEED = 0.01
MAX_CRUISE_SPEED = 100.0
"""Bounds of ``TrackerParams.cruise_speed`` (m/s): slower, one grid step of a timed plan takes
minutes (1e-300 gave steps of 1e298 s); faster is no vehicle of this env."""


@dataclass(frozen=True)
class TrackerParams:
    """Path-following settings."""

    cruise_speed: float = 0.4
    """Travel speed along the route (m/s)."""
    lookahead_m: float = 0.3
    """Distance of the pursued point ahead of the agent's projection on the route (m)."""
    goal_gain: float = 1.0
    """Near the goal the speed is at most ``goal_gain * distance`` (1/s)."""
    stop_radius_m: float = 0.08
    """Within this planar distance of the goal the agent stops (m)."""
    resume_radius_m: float = 0.2
    """A stopped agent starts again when pushed farther than this from its goal (m)."""
    heading_gain: float = 2.5
    """Rover yaw rate per radian of heading error (1/s)."""
    turn_in_place_rad: float = 1.0
    """Rover heading error above which it turns on the spot (rad)."""
    altitude_gain: float = 1.5
    """Drone vertical speed per metre of altitude error (1/s)."""
    schedule_lead_s: float = 0.5
    """Timed routes: how far ahead of the plan's schedule the pursued point may be (s)."""
    replan_period_s: float = 1.0
    """Dynamic scenarios: seconds between replans from the obstacles' current positions."""

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"TrackerParams.{name} must be a finite number, got {value!r:.40}")
        if not MIN_CRUISE_SPEED <= self.cruise_speed <= MAX_CRUISE_SPEED:
            raise ValueError(
                f"TrackerParams.cruise_speed must lie in [{MIN_CRUISE_SPEED}, "
                f"{MAX_CRUISE_SPEED}] m/s (it times the plan: one grid step per "
                f"resolution * sqrt(2) / cruise_speed), got {self.cruise_speed!r}"
            )
        for name in ("cruise_speed", "lookahead_m", "goal_gain", "replan_period_s"):
            if not getattr(self, name) > 0:
                raise ValueError(
                    f"TrackerParams.{name} must be positive, got {getattr(self, name)}"
                )
        for name in ("stop_radius_m", "heading_gain", "turn_in_place_rad", "altitude_gain"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"TrackerParams.{name} must be >= 0, got {getattr(self, name)}")
        if not self.schedule_lead_s >= 0:
            raise ValueError(
                f"TrackerParams.schedule_lead_s must be >= 0, got {self.schedule_lead_s}"
            )
        if not self.resume_radius_m >= self.stop_radius_m:
            raise ValueError(
                "TrackerParams.resume_radius_m must be >= stop_radius_m, got "
                f"{self.resume_radius_m} < {self.stop_radius_m}"
            )


def drone_velocity(
    pos: np.ndarray, target: np.ndarray, to_goal: float, p: TrackerParams
) -> np.ndarray:
    """World-frame velocity setpoint (m/s) toward ``target`` (x, y, z)."""
    d = target - pos
    dxy = float(np.hypot(d[0], d[1]))
    speed = min(p.cruise_speed, p.goal_gain * to_goal)
    v = np.zeros(3)
    if dxy > 1e-9:
        v[:2] = d[:2] / dxy * speed
    v[2] = p.altitude_gain * d[2]
    return v


def rover_command(
    pos: np.ndarray, heading: float, target: np.ndarray, to_goal: float, p: TrackerParams
) -> tuple[float, float]:
    """``(forward speed m/s, yaw rate rad/s)`` toward ``target`` (x, y)."""
    d = target[:2] - pos[:2]
    err = _wrap(math.atan2(d[1], d[0]) - heading)
    w = p.heading_gain * err
    if abs(err) >= p.turn_in_place_rad:
        return 0.0, w
    v = min(p.cruise_speed, p.goal_gain * to_goal) * max(math.cos(err), 0.0)
    return v, w


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
