"""The rover's link state on synthetic observations: it follows the leader's path, links to
low obstacles (and moving ones) only in the paper profile, disconnects from the leader while
linked, reconnects from where it is, and reports all of it in ``diagnostics``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.expert import ExpertDronePolicy, ExpertRoverPolicy
from agents.expert.expert import DRONE_DIAGNOSTICS, ROVER_DIAGNOSTICS
from agents.expert.profiles import resolve_profile
from hetswarm_marl.envs.layout import drone_layout, rover_layout

K, DIAG = 8, 12.0
ROVER = rover_layout(K, 1, DIAG, 3.0)
DRONE = drone_layout(K, 1, DIAG, 3.0, 3.0)
DT = 1.0 / 48.0
V = 0.35


def _rover(profile: str = "paper", **overrides) -> ExpertRoverPolicy:
    c = resolve_profile(profile, overrides)
    return ExpertRoverPolicy(
        ROVER, c.impedance, c.links, c.tracker, c.formation, c.avoid, c.brake, dt=DT
    )


def _obs(rover, leader, obstacles=(), leader_vel=(V, 0.0), goal=(9.3, -0.5), vel=(V, 0.0)):
    """Rover observation: rover (x, y), leader (x, y); obstacles (cx, cy, r, low, vx, vy)."""
    rx, ry = rover
    rows = np.zeros((K, 8), np.float32)
    rows[:, 2] = DIAG
    for k, (cx, cy, r, low, vx, vy) in enumerate(obstacles):
        dx, dy = cx - rx, cy - ry
        d = math.hypot(dx, dy)
        rows[k] = (dx / d * (d - r), dy / d * (d - r), d - r, vx, vy, r, float(low), 1.0)
    return ROVER.pack(
        {
            "position": (rx, ry),
            "heading": (1.0, 0.0),
            "velocity": vel,
            "speed": math.hypot(*vel),
            "yaw_rate": 0.0,
            "goal_rel": (goal[0] - rx, goal[1] - ry),
            "leader_rel": (leader[0] - rx, leader[1] - ry, 1.0),
            "leader_vel": (*leader_vel, 0.0),
            "obstacles": rows,
            "teammates": np.zeros((1, 5), np.float32),
            "time_left_frac": 1.0,
        }
    )


def _drive(policy, steps, obstacles=(), start=0, swerve_at=None, rover_y=0.0, lag=0.5):
    """The leader flies along y = 0 at V (from x = 0.5; after ``swerve_at`` it turns to +y);
    the rover moves along y = ``rover_y`` ``lag`` m behind it. Returns the diagnostics per
    step."""
    out = []
    for n in range(start, start + steps):
        lx, ly, lv = 0.5 + V * n * DT, 0.0, (V, 0.0)
        if swerve_at is not None and n >= swerve_at:
            lx, ly, lv = 0.5 + V * swerve_at * DT, V * 3 * (n - swerve_at) * DT, (0.0, 3 * V)
        rover = (0.5 - lag + V * n * DT, rover_y)
        policy.predict(_obs(rover, (lx, ly), obstacles, leader_vel=lv))
        out.append(dict(policy.diagnostics))
    return out


LOW = (2.0, 0.05, 0.2, True, 0.0, 0.0)  # low obstacle on the way
TALL = (2.0, 0.05, 0.2, False, 0.0, 0.0)


def test_diagnostics_have_fixed_float_keys_for_both_agents():
    rover = _rover()
    diag = _drive(rover, 3)[-1]
    assert tuple(diag) == ROVER_DIAGNOSTICS
    assert all(isinstance(v, float) and math.isfinite(v) for v in diag.values())
    drone = ExpertDronePolicy(DRONE)
    obs = DRONE.pack(
        {
            "position": (1.0, 0.0, 1.0),
            "velocity": (0.0, 0.0, 0.0),
            "goal_rel": (5.0, 0.0, 0.0),
            "obstacles": np.tile([0, 0, DIAG, 0, 0, 0, 0, 0], (K, 1)).astype(np.float32),
            "teammates": np.zeros((1, 7), np.float32),
            "time_left_frac": 1.0,
        }
    )
    drone.predict(obs)
    assert tuple(drone.diagnostics) == DRONE_DIAGNOSTICS
    d = drone.diagnostics
    assert d["commanded_speed"] == pytest.approx(0.35)
    assert d["apf_force"] == pytest.approx(1.5)
    assert (d["planned_x"], d["planned_y"]) == pytest.approx((1.0 + 0.35 * DT, 0.0))


def test_planned_position_follows_the_leader_path_behind_it():
    diags = _drive(_rover(), 48 * 4)
    last = diags[-1]
    leader_x = 0.5 + V * (48 * 4 - 1) * DT
    # on the path (y = 0), trail + cruise lag d v / k behind the leader
    assert last["planned_y"] == pytest.approx(0.0, abs=1e-9)
    lag = 0.3 + 5.0 * V / 9.0
    assert leader_x - last["planned_x"] == pytest.approx(lag, abs=0.02)
    assert last["desired_x"] == pytest.approx(leader_x - 0.3, abs=1e-6)
    assert last["link_dx"] == pytest.approx(-5.0 * V / 9.0, abs=0.02)
    assert last["link_state"] == 0.0 and last["linked_obstacles"] == 0.0


def test_a_low_obstacle_links_and_disconnects_the_rover():
    diags = _drive(_rover(), 48 * 10, obstacles=[LOW])
    states = [d["link_state"] for d in diags]
    first = states.index(1.0)
    assert 0 < first < len(states) - 1
    assert diags[first]["linked_obstacles"] == 1.0
    assert states[-1] == 0.0  # released beyond the release radius, reconnected


def test_paper_rover_leaves_static_tall_obstacles_to_the_drone_default_links_them():
    paper = [d["link_state"] for d in _drive(_rover("paper"), 48 * 6, obstacles=[TALL])]
    default = [d["link_state"] for d in _drive(_rover("default"), 48 * 6, obstacles=[TALL])]
    assert max(paper) == 0.0
    assert max(default) == 1.0
    moving_tall = (2.0, 0.05, 0.2, False, 0.0, 0.2)  # moves after the drone passed
    moving = [d["link_state"] for d in _drive(_rover("paper"), 48 * 6, obstacles=[moving_tall])]
    assert max(moving) == 1.0


def test_while_disconnected_the_aim_no_longer_follows_the_leader():
    """Two runs identical until the rover links to a low obstacle; then one leader swerves.
    While linked, both rovers aim at the same point although their desired points part."""
    a, b = _rover(), _rover()
    straight = _drive(a, 48 * 6, obstacles=[LOW])
    first = [d["link_state"] for d in straight].index(1.0)
    b_diags = _drive(b, first + 15, obstacles=[LOW], swerve_at=first)
    for n in range(first, first + 15):
        assert b_diags[n]["link_state"] == 1.0
        assert b_diags[n]["aim_x"] == pytest.approx(straight[n]["aim_x"], abs=1e-9)
        assert b_diags[n]["aim_y"] == pytest.approx(straight[n]["aim_y"], abs=1e-9)
    desired_gap = math.hypot(
        b_diags[-1]["desired_x"] - straight[first + 14]["desired_x"],
        b_diags[-1]["desired_y"] - straight[first + 14]["desired_y"],
    )
    assert desired_gap > 0.1
    # the planned position keeps integrating with the leader while disconnected
    assert b_diags[-1]["planned_x"] != pytest.approx(straight[first + 14]["planned_x"], abs=1e-3)


def test_reconnection_restarts_the_link_from_the_rover():
    """The rover passes the obstacle 0.6 m beside the path, 1 m behind the leader; when the
    link is released its reference restarts where the rover is (0.5 m behind the planned
    position), then converges back to the planned position."""
    policy = _rover()
    diags = _drive(policy, 48 * 14, obstacles=[LOW], rover_y=-0.6, lag=1.0)
    states = [d["link_state"] for d in diags]
    first = states.index(1.0)
    back = first + states[first:].index(0.0)
    rover_x = -0.5 + V * back * DT
    assert diags[back]["reference_x"] == pytest.approx(rover_x + V * DT, abs=0.02)
    gap = [abs(d["reference_x"] - d["planned_x"]) for d in diags[back:]]
    assert gap[0] > 0.4
    assert gap[-1] < 0.02


def test_without_disconnect_the_reference_stays_the_planned_one():
    diags = _drive(_rover(**{"links.disconnect": False}), 48 * 6, obstacles=[LOW])
    assert max(d["link_state"] for d in diags) == 0.0
    assert max(d["linked_obstacles"] for d in diags) == 1.0
    for d in diags:
        assert d["reference_x"] == pytest.approx(d["planned_x"], abs=1e-9)
