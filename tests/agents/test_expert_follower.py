"""Rover side of the expert: obstacle links (eq. 3) with hysteresis, steering round the
deflection circle, the point tracker, the moving-obstacle check and the brake."""

from __future__ import annotations

import math

import pytest

from agents.expert.avoidance import (
    AvoidParams,
    BrakeParams,
    MovingObstacleCheck,
    arc_table,
    brake,
    turn_guard,
)
from agents.expert.follower import Obstacle, ObstacleLinkParams, ObstacleLinks
from agents.expert.tracking import RoverTrackerParams, track_point

LP = ObstacleLinkParams()
DT = 1.0 / 48.0


def _entry(cx: float, cy: float, r: float, px: float = 0.0, py: float = 0.0, vx=0.0, vy=0.0):
    """Observation entry of a cylinder at (cx, cy) seen from (px, py)."""
    dx, dy = cx - px, cy - py
    d = math.hypot(dx, dy)
    return [dx / d * (d - r), dy / d * (d - r), d - r, vx, vy, r, 1.0, 1.0]


def _links_at(links: ObstacleLinks, centre_dist: float, speed: float = 0.35) -> bool:
    links.update(_entry(centre_dist, 0.0, 0.2), 0, 1, 0.0, 0.0, speed)
    return links.linked


def test_link_forms_inside_the_trigger_radius_and_releases_only_beyond_the_release_radius():
    links = ObstacleLinks(LP, DT)
    inside_band = 0.5 * (LP.enter_radius + LP.release_radius)
    assert LP.enter_radius == pytest.approx(0.65 + 0.08)
    assert not _links_at(links, LP.release_radius + 0.05)
    assert not _links_at(links, inside_band)  # approaching: the band does not link
    assert _links_at(links, LP.enter_radius - 0.01)  # enter
    assert _links_at(links, inside_band)  # stays linked in the band (no chatter)
    assert _links_at(links, LP.release_radius - 0.005)
    assert not _links_at(links, LP.release_radius + 0.01)  # released
    assert not _links_at(links, inside_band)  # re-entering the band does not relink


def test_a_link_follows_its_obstacle_as_it_moves():
    links = ObstacleLinks(LP, DT)
    assert _links_at(links, 0.6)
    links.links[0].side = 1.0
    for k in range(20):
        links.update(_entry(0.6, 0.004 * k, 0.2, vy=0.2), 0, 1, 0.0, 0.0, 0.3)
    assert len(links.links) == 1 and links.links[0].side == 1.0
    assert links.links[0].cy == pytest.approx(0.076, abs=1e-6)


def test_deflection_is_k_impf_times_r_imp_scaled_by_the_average_speed():
    links = ObstacleLinks(LP, DT)
    assert links.deflection == pytest.approx(LP.k_impf * LP.r_imp)  # at the reference speed
    for _ in range(48 * 20):
        links.update([], 0, 0, 0.0, 0.0, 1.0)  # fast rover
    assert links.deflection == pytest.approx(LP.k_impf * LP.k_scale_range[1] * LP.r_imp)
    for _ in range(48 * 20):
        links.update([], 0, 0, 0.0, 0.0, 0.0)  # stopped rover: floored by the body size
    assert links.deflection == pytest.approx(LP.min_clearance)


def _segment_clearance(px, py, ax, ay, cx, cy) -> float:
    ex, ey = ax - px, ay - py
    t = max(0.0, min(1.0, ((cx - px) * ex + (cy - py) * ey) / (ex * ex + ey * ey)))
    return math.hypot(px + t * ex - cx, py + t * ey - cy)


def test_steering_goes_round_the_deflection_circle_on_one_side():
    links = ObstacleLinks(LP, DT)
    links.update(_entry(0.6, 0.03, 0.2), 0, 1, 0.0, 0.0, 0.35)
    assert links.linked
    ax, ay = links.steer(0.0, 0.0, 2.0, 0.0)
    big_r = 0.2 + links.deflection
    assert _segment_clearance(0.0, 0.0, ax, ay, 0.6, 0.03) >= big_r - 1e-9
    assert ay < 0.0  # the obstacle sits left of the way, so the rover passes right of it
    assert math.hypot(ax, ay) == pytest.approx(2.0)  # same distance: same speed
    # the side is locked: with the aim now slightly left, it still passes right
    ax2, ay2 = links.steer(0.0, 0.0, 2.0, 0.1)
    assert ay2 < 0.0


def test_steering_leaves_a_clear_aim_alone_and_keeps_aims_off_the_obstacle():
    links = ObstacleLinks(LP, DT)
    links.update(_entry(0.6, 0.0, 0.2), 0, 1, 0.0, 0.0, 0.35)
    assert links.steer(0.0, 0.0, -1.0, 0.5) == (-1.0, 0.5)
    ax, ay = links.steer(0.0, 0.0, 0.6, 0.0)  # aim on the obstacle itself
    assert math.hypot(ax - 0.6, ay) >= 0.2 + links.deflection - 1e-9


def test_steering_respects_the_arena_boundary():
    links = ObstacleLinks(LP, DT, bounds=(0.0, 10.0, -3.0, 3.0))
    # rover near the lower wall; obstacle ahead slightly above its way
    links.update(_entry(1.6, -2.48, 0.15, px=1.0, py=-2.5), 0, 1, 1.0, -2.5, 0.35)
    ax, ay = links.steer(1.0, -2.5, 3.0, -2.55)
    assert ay > -2.5  # goes round on the arena side, not toward the wall
    assert links.links[0].side == 1.0


def test_tracker_drives_straight_at_a_point_ahead():
    v, w = track_point(1.0, 0.0, 1.0, 0.0, RoverTrackerParams())
    assert v == pytest.approx(0.5) and w == pytest.approx(0.0)


def test_tracker_slows_with_the_heading_error_and_turns_in_place_beyond_the_limit():
    p = RoverTrackerParams()
    v, w = track_point(1.0, 1.0, 1.0, 0.0, p)  # 45 degrees left
    assert v == pytest.approx(p.cruise_speed * math.cos(math.pi / 4) ** p.heading_exp)
    assert w == pytest.approx(p.k_heading * math.pi / 4)
    v, w = track_point(0.0, 1.0, 1.0, 0.0, p)  # 90 degrees left: turn in place
    assert v == 0.0 and w > 0.0


def test_tracker_reverses_to_a_point_close_behind():
    v, w = track_point(-0.2, 0.02, 1.0, 0.0, RoverTrackerParams())
    assert v < 0.0 and abs(w) < 0.5
    v, w = track_point(-2.0, 0.0, 1.0, 0.0, RoverTrackerParams())  # far behind: turn instead
    assert v == 0.0
    assert track_point(0.01, 0.0, 1.0, 0.0, RoverTrackerParams()) == (0.0, 0.0)


def test_moving_obstacle_check_replaces_a_colliding_command():
    check = MovingObstacleCheck(AvoidParams())
    # obstacle 1.2 m ahead coming straight at the rover at 0.3 m/s
    ob = Obstacle(1.2, 0.0, 0.2, -0.3, 0.0)
    v, w = check.choose([ob], 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, (2.0, 0.0))
    assert check.active and (v, w) != (0.5, 0.0)
    assert check.margin(arc_table(v, w, check._times), [ob], 0.0, 0.0, 1.0, 0.0) >= 0.0


def test_moving_obstacle_check_leaves_safe_commands_and_static_fields_alone():
    check = MovingObstacleCheck(AvoidParams())
    crossing_far = Obstacle(1.5, 2.0, 0.2, 0.0, 0.1)  # moving, but nowhere near the path
    assert check.choose([crossing_far], 0.0, 0.0, 1.0, 0.0, 0.4, 0.0, (2.0, 0.0)) == (0.4, 0.0)
    static = Obstacle(0.5, 0.0, 0.2, 0.0, 0.0)
    assert check.choose([static], 0.0, 0.0, 1.0, 0.0, 0.4, 0.0, (2.0, 0.0)) == (0.4, 0.0)
    assert not check.active
    off = MovingObstacleCheck(AvoidParams(enabled=False))
    head_on = Obstacle(1.2, 0.0, 0.2, -0.3, 0.0)
    assert off.choose([head_on], 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, (2.0, 0.0)) == (0.5, 0.0)


def test_brake_limits_closing_speed_toward_a_static_obstacle_ahead():
    p = BrakeParams()
    ahead = Obstacle(0.5 + 0.2, 0.0, 0.2, 0.0, 0.0)  # surface 0.5 m ahead
    assert brake([ahead], 0.0, 0.0, 1.0, 0.0, 0.5, p) == pytest.approx(p.gain * (0.5 - 0.25))
    assert brake([ahead], 0.0, 0.0, 1.0, 0.0, -0.5, p) == -0.5  # backing away is free
    beside = Obstacle(0.0, 0.6, 0.2, 0.0, 0.0)
    assert brake([beside], 0.0, 0.0, 1.0, 0.0, 0.5, p) == 0.5
    touching = Obstacle(0.2 + 0.2, 0.0, 0.2, 0.0, 0.0)
    assert brake([touching], 0.0, 0.0, 1.0, 0.0, 0.5, p) == 0.0


def test_turn_guard_stops_turning_with_a_corner_against_a_static_obstacle():
    p = BrakeParams()
    ahead = Obstacle(0.2 + 0.2, 0.0, 0.2, 0.0, 0.0)  # surface 0.2 m ahead, inside 0.24 m
    assert turn_guard([ahead], 0.0, 0.0, 1.0, 0.0, 0.0, 1.5, p) == (-p.clear_speed, 0.0)
    behind = Obstacle(-0.4, 0.0, 0.2, 0.0, 0.0)
    assert turn_guard([behind], 0.0, 0.0, 1.0, 0.0, 0.0, 1.5, p) == (p.clear_speed, 0.0)
    beside = Obstacle(0.0, 0.4, 0.2, 0.0, 0.0)
    assert turn_guard([beside], 0.0, 0.0, 1.0, 0.0, 0.3, 1.5, p) == (0.3, 0.0)
    far = Obstacle(0.0, 0.6, 0.2, 0.0, 0.0)
    assert turn_guard([far], 0.0, 0.0, 1.0, 0.0, 0.3, 1.5, p) == (0.3, 1.5)
    moving = Obstacle(0.4, 0.0, 0.2, 0.3, 0.0)  # left to the moving-obstacle check
    assert turn_guard([moving], 0.0, 0.0, 1.0, 0.0, 0.3, 1.5, p) == (0.3, 1.5)


def test_only_low_obstacles_link_unless_tall_links_are_on():
    tall = _entry(0.6, 0.0, 0.2)
    tall[6] = 0.0  # is_low = 0
    paper = ObstacleLinks(ObstacleLinkParams(tall=False), DT)
    paper.update(tall, 0, 1, 0.0, 0.0, 0.35)
    assert not paper.linked
    default = ObstacleLinks(ObstacleLinkParams(tall=True), DT)
    default.update(tall, 0, 1, 0.0, 0.0, 0.35)
    assert default.linked


def test_a_closing_mover_links_earlier_by_its_closing_speed():
    p = ObstacleLinkParams(tall=False)
    d = p.enter_radius + 0.3  # beyond the fixed trigger radius
    approaching = _entry(d, 0.0, 0.2, vx=-0.4)  # closes at 0.4 m/s: 0.4 m earlier
    links = ObstacleLinks(p, DT)
    links.update(approaching, 0, 1, 0.0, 0.0, 0.35)
    assert links.linked
    receding = _entry(d, 0.0, 0.2, vx=0.4)
    links = ObstacleLinks(p, DT)
    links.update(receding, 0, 1, 0.0, 0.0, 0.35)
    assert not links.linked
    fixed = ObstacleLinks(ObstacleLinkParams(tall=False, react_time=0.0), DT)
    fixed.update(approaching, 0, 1, 0.0, 0.0, 0.35)
    assert not fixed.linked


def _relative_clearance(links, px, py, ax, ay, ob, horizon=1.0):
    """Closest approach of the way to the aim, in the frame of the moving ``ob``."""
    rx, ry = ax - px - ob.vx * horizon, ay - py - ob.vy * horizon
    return _segment_clearance(0.0, 0.0, rx, ry, ob.cx - px, ob.cy - py)


def test_a_crossing_mover_is_passed_in_its_own_frame():
    """A mover crosses the way from the left: the chosen way keeps clear of its deflection
    circle as it moves on (a static-geometry tangent would not)."""
    links = ObstacleLinks(LP, DT)
    links.update(_entry(0.6, 0.35, 0.2, vy=-0.3), 0, 1, 0.0, 0.0, 0.35)
    assert links.linked and links.moving_linked
    ob = links.links[0]
    ax, ay = links.steer(0.0, 0.0, 0.5, 0.0)
    assert _relative_clearance(links, 0.0, 0.0, ax, ay, ob) >= 0.2 + links.deflection - 1e-6
    static = ObstacleLinks(ObstacleLinkParams(relative=False), DT)
    static.update(_entry(0.6, 0.35, 0.2, vy=-0.3), 0, 1, 0.0, 0.0, 0.35)
    sx, sy = static.steer(0.0, 0.0, 0.5, 0.0)
    assert _relative_clearance(static, 0.0, 0.0, sx, sy, ob) < 0.2 + links.deflection


def test_a_mover_that_turns_back_gets_its_side_chosen_again():
    links = ObstacleLinks(LP, DT)
    links.update(_entry(0.6, 0.3, 0.2, vy=-0.24), 0, 1, 0.0, 0.0, 0.35)
    links.steer(0.0, 0.0, 0.5, 0.0)
    assert links.links[0].side != 0.0
    links.update(_entry(0.6, 0.29, 0.2, vy=-0.24), 0, 1, 0.0, 0.0, 0.35)
    assert links.links[0].side != 0.0  # same motion: side kept
    links.update(_entry(0.6, 0.28, 0.2, vy=0.24), 0, 1, 0.0, 0.0, 0.35)
    assert links.links[0].side == 0.0  # it turned back: choose again


def test_tracker_may_reverse_to_an_aim_behind():
    p = RoverTrackerParams()
    assert track_point(-0.6, 0.1, 1.0, 0.0, p) == (
        0.0,
        pytest.approx(p.k_heading * 2.976, rel=1e-2),
    )
    v, w = track_point(-0.6, 0.1, 1.0, 0.0, p, reverse_ok=True)
    assert v < 0.0
    v, _ = track_point(1.0, 0.0, 1.0, 0.0, p, speed=0.2)  # a given speed replaces rho / tau
    assert v == pytest.approx(0.2)
