"""The scripted fast-obstacle check on the expert drone (``expert+check``): it keeps the
expert's command unless a fast obstacle is predicted in the way, and then the drone it commands
stays clear of that obstacle where the expert's command would meet it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from agents.residual.threat_check import (
    ThreatCheckDrone,
    ThreatCheckParams,
    make_threat_check_team,
)
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES


@pytest.fixture(scope="module")
def drone_case():
    env = hetswarm_marl.parallel_env(scenario="failure")
    obs, _ = env.reset(seed=3)
    layout = env.obs_layout("drone_0")
    vmax = float(env.config.drone.max_speed_xy)
    yield env, np.asarray(obs["drone_0"], np.float64), layout, vmax
    env.close()


def _with_obstacle(obs, layout, centre, velocity, radius=0.25, low=0.0):
    """``obs`` with its obstacle table replaced by one obstacle (centre relative to the drone)."""
    out = obs.copy()
    k, f = layout.shapes["obstacles"]
    start = layout.slices["obstacles"].start
    rows = np.zeros((k, f))
    d = math.hypot(*centre)
    surface = d - radius
    row = dict.fromkeys(OBSTACLE_FEATURES, 0.0) | {
        "near_dx": centre[0] * surface / d,
        "near_dy": centre[1] * surface / d,
        "dist": surface,
        "vx": velocity[0],
        "vy": velocity[1],
        "radius": radius,
        "is_low": low,
        "valid": 1.0,
    }
    rows[0] = [row[name] for name in OBSTACLE_FEATURES]
    out[start : start + k * f] = rows.ravel()
    return out


def _expert_drone(env):
    return make_expert_team(env)["drone_0"]


def _closest(velocity, centre, obstacle_velocity, radius, horizon=2.5):
    """Smallest distance (m) from the drone's centre to the obstacle's surface, both moving
    straight, sampled finely: an independent check of the prediction."""
    t = np.linspace(0.0, horizon, 2001)
    x = centre[0] + (obstacle_velocity[0] - velocity[0]) * t
    y = centre[1] + (obstacle_velocity[1] - velocity[1]) * t
    return float(np.min(np.hypot(x, y)) - radius)


def _crossing(obs, layout, env, speed=1.2, meet_s=1.0):
    """A fast obstacle timed to cross the expert's planar course ``meet_s`` seconds ahead."""
    expert = _expert_drone(env)
    free = _with_obstacle(obs, layout, (0.0, 5.0), (0.0, 0.0), low=1.0)  # nothing in the way
    act = expert.predict(free)[0].astype(np.float64)
    vmax = float(env.config.drone.max_speed_xy)
    v = act[:2] * vmax
    u = v / np.linalg.norm(v)
    meet = v * meet_s
    side = np.array([-u[1], u[0]])
    centre = meet + side * speed * meet_s
    return centre, -side * speed, v


def test_without_a_fast_obstacle_the_expert_command_is_kept(drone_case):
    env, obs, layout, vmax = drone_case
    slow = _with_obstacle(obs, layout, (0.8, 0.0), (0.0, 0.24))  # background mover speed
    low = _with_obstacle(obs, layout, (0.8, 0.0), (0.0, 1.2), low=1.0)  # the drone flies over
    for case in (obs, slow, low):
        checked = ThreatCheckDrone(_expert_drone(env), layout, vmax)
        want = _expert_drone(env).predict(case)[0]
        got = checked.predict(case)[0]
        assert got.dtype == np.float32 and np.array_equal(got, want)
        assert checked.corrections == 0


def test_a_fast_crossing_obstacle_is_avoided(drone_case):
    env, obs, layout, vmax = drone_case
    centre, ob_v, v_expert = _crossing(obs, layout, env)
    case = _with_obstacle(obs, layout, tuple(centre), tuple(ob_v))
    assert _closest(v_expert, centre, ob_v, 0.25) < 0.05, "the expert's course meets it"
    checked = ThreatCheckDrone(_expert_drone(env), layout, vmax)
    act = checked.predict(case)[0]
    v = act[:2].astype(np.float64) * vmax
    clear = _closest(v, centre, ob_v, 0.25)
    assert clear >= checked.params.body_radius, "no contact with the drone's body"
    assert clear > _closest(v_expert, centre, ob_v, 0.25) + 0.15
    assert checked.corrections == 1
    want = _expert_drone(env).predict(case)[0]
    assert act[2] == want[2], "the height command is the expert's"
    assert np.all(np.abs(act) <= 1.0)


def test_a_batch_gives_each_row_its_own_correction(drone_case):
    env, obs, layout, vmax = drone_case
    centre, ob_v, _ = _crossing(obs, layout, env)
    rows = np.stack([obs, _with_obstacle(obs, layout, tuple(centre), tuple(ob_v))])
    batch = ThreatCheckDrone(_expert_drone(env), layout, vmax).predict(rows)[0]
    for row, got in zip(rows, batch, strict=True):
        assert np.array_equal(
            ThreatCheckDrone(_expert_drone(env), layout, vmax).predict(row)[0], got
        )


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("horizon_s", 0.0),
        ("horizon_s", float("nan")),
        ("safe_margin", -0.1),
        ("samples", 1),
        ("scales", (0.5, 1.0)),
        ("scales", (1.0, float("inf"))),
    ],
)
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"threat_check.{field}"):
        ThreatCheckParams(**{field: value})


def test_the_team_wraps_drones_only(drone_case):
    env = drone_case[0]
    team = make_threat_check_team(env)
    assert isinstance(team["drone_0"], ThreatCheckDrone)
    assert type(team["rover_0"]).__name__ == "ExpertRoverPolicy"
