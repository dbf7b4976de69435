"""Physics sanity: free fall, hover, velocity tracking, rover tracking (what a user would see)."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl

DT = 1.0 / 48


def _run(env, actions: dict, steps: int):
    traj = []
    for _ in range(steps):
        _, _, _, _, infos = env.step(actions)
        traj.append({a: (infos[a]["position"], infos[a]["velocity"]) for a in infos})
    return traj


def test_free_fall_follows_gravity(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field, action_mode="low_level")
    env.reset(seed=0)
    # -1 = motors stopped; the rover stands still
    traj = _run(env, {"drone_0": -np.ones(4), "rover_0": np.zeros(2)}, 12)
    t = 12 * DT
    z = traj[-1]["drone_0"][0][2]
    assert z == pytest.approx(1.0 - 0.5 * 9.81 * t**2, abs=0.01)
    assert traj[-1]["drone_0"][1][2] == pytest.approx(-9.81 * t, abs=0.02)
    env.close()


def test_zero_action_hovers_within_2cm(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    env.reset(seed=0)
    traj = _run(env, {"drone_0": np.zeros(3), "rover_0": np.zeros(2)}, 240)
    pos = np.array([s["drone_0"][0] for s in traj])
    assert np.abs(pos - [1.0, 0.0, 1.0]).max() < 0.02
    env.close()


def test_hover_rpm_motors_give_hover_in_low_level_mode(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field, action_mode="low_level")
    env.reset(seed=0)
    traj = _run(env, {"drone_0": np.zeros(4), "rover_0": np.zeros(2)}, 48)
    assert abs(traj[-1]["drone_0"][0][2] - 1.0) < 0.01
    env.close()


@pytest.mark.parametrize("axis,scale", [(0, 1.0), (1, 1.0), (2, 0.5)])
def test_velocity_step_is_tracked_without_sustained_oscillation(open_field, axis, scale):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    env.reset(seed=0)
    act = np.zeros(3, np.float32)
    act[axis] = 0.5
    traj = _run(env, {"drone_0": act, "rover_0": np.zeros(2)}, 144)
    v = np.array([s["drone_0"][1][axis] for s in traj])
    target = 0.5 * scale
    settled = v[-48:]
    assert abs(settled.mean() - target) < 0.03 * max(target, 0.5)
    assert settled.std() < 0.01
    assert v.max() < 1.3 * target  # bounded overshoot
    env.close()


def test_speed_and_tilt_limits(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    env.reset(seed=0)
    drone = env.drones[0]
    tilts, speeds = [], []
    for _ in range(96):
        _, _, _, _, infos = env.step({"drone_0": np.array([1.0, 1.0, 0.0]), "rover_0": np.zeros(2)})
        speeds.append(np.linalg.norm(infos["drone_0"]["velocity"][:2]))
        _, quat, _, _ = drone.read_state()
        x, y, z, w = quat
        tilts.append(np.arccos(np.clip(1 - 2 * (x * x + y * y), -1, 1)))
    cfg = env.config.drone
    assert max(speeds) < 1.15 * cfg.max_speed_xy
    assert np.mean(speeds[-24:]) > 0.9 * cfg.max_speed_xy
    assert max(tilts) <= cfg.max_tilt_rad + 0.05
    env.close()


def test_rover_tracks_speed_and_yaw_rate(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    obs, _ = env.reset(seed=0)
    layout = env.obs_layout("rover_0")
    for _ in range(96):
        obs, *_ = env.step({"drone_0": np.zeros(3), "rover_0": np.array([0.5, 0.0])})
    assert layout.unpack(obs["rover_0"])["speed"][0] == pytest.approx(0.4, abs=0.02)
    for _ in range(96):
        obs, *_ = env.step({"drone_0": np.zeros(3), "rover_0": np.array([0.25, 0.4])})
    f = layout.unpack(obs["rover_0"])
    assert f["speed"][0] == pytest.approx(0.2, abs=0.02)
    assert f["yaw_rate"][0] == pytest.approx(0.8, abs=0.05)
    env.close()


def test_rover_reaches_heading_with_pd_on_observation(open_field):
    """A simple heading loop closed through the observation turns the rover to +90 degrees."""
    env = hetswarm_marl.parallel_env(scenario=open_field)
    obs, _ = env.reset(seed=0)
    layout = env.obs_layout("rover_0")
    for _ in range(144):
        c, s = layout.unpack(obs["rover_0"])["heading"]
        err = np.arctan2(np.cos(0) * 1 - 0, 0) - np.arctan2(s, c)  # target yaw pi/2
        obs, *_ = env.step(
            {"drone_0": np.zeros(3), "rover_0": np.array([0.0, np.clip(err, -1, 1)])}
        )
    c, s = layout.unpack(obs["rover_0"])["heading"]
    assert np.arctan2(s, c) == pytest.approx(np.pi / 2, abs=0.05)
    env.close()
