"""ThreatView: goal-frame features (a rotated world gives the same view), corrections rotated."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from agents.residual import ThreatView
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES

VECTOR_FIELDS = ("velocity", "goal_rel", "heading", "leader_rel", "leader_vel")


def _rot(v, c, s):
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _observation(layout, angle: float) -> np.ndarray:
    """A drone/rover observation whose planar vectors are all turned by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, layout.size).astype(np.float64)
    vals = layout.unpack(obs)
    base = {
        "velocity": [0.3, 0.1],
        "goal_rel": [4.0, 1.0],
        "heading": [0.8, 0.6],
        "leader_rel": [0.5, 0.4],
        "leader_vel": [0.2, -0.1],
    }
    for name in VECTOR_FIELDS:
        if name in vals:
            vals[name][:2] = _rot(base[name], c, s)
    rows = np.zeros(layout.shapes["obstacles"])
    f = {n: i for i, n in enumerate(OBSTACLE_FEATURES)}
    for j, (near, dist, vel) in enumerate(
        [((0.3, 0.4), 0.5, (0.0, 0.0)), ((1.0, -0.5), 1.1, (0.0, 1.2)), ((2.0, 0.0), 2.0, (0.3, 0))]
    ):
        rows[j, [f["near_dx"], f["near_dy"]]] = _rot(near, c, s)
        rows[j, [f["vx"], f["vy"]]] = _rot(vel, c, s)
        rows[j, [f["dist"], f["radius"], f["valid"]]] = (dist, 0.25, 1.0)
    vals["obstacles"] = rows
    vals["time_left_frac"] = np.array([0.7])
    return layout.pack(vals).astype(np.float64)


@pytest.mark.parametrize("agent", ["drone_0", "rover_0"])
def test_the_view_does_not_change_when_the_world_turns(agent):
    env = hetswarm_marl.parallel_env(scenario="failure")
    layout = env.obs_layout(agent)
    view = ThreatView(layout, n_threats=2, min_speed=0.35)
    n_act = env.action_space(agent).shape[0]
    views = []
    for angle in (0.0, 1.1, -2.5):
        obs = _observation(layout, angle)
        base = np.array([0.3, 0.1, 0.05][:n_act])
        if agent == "drone_0":
            base[:2] = _rot(base[:2], np.cos(angle), np.sin(angle))
        views.append(view.observe(obs, base))
    assert views[0].shape == view.observation_space.shape
    np.testing.assert_allclose(views[1], views[0], atol=1e-5)
    np.testing.assert_allclose(views[2], views[0], atol=1e-5)
    # the 1.2 m/s obstacle is the one threat (0.3 m/s is below min_speed); second slot padded
    t0 = 3 + (2 if agent == "rover_0" else 3) + (6 if agent == "rover_0" else 0)
    threat, pad = views[0][t0 : t0 + 7], views[0][t0 + 7 : t0 + 14]
    assert threat[2] == pytest.approx(1.1) and np.hypot(threat[3], threat[4]) == pytest.approx(1.2)
    assert threat[6] == 1.0 and not pad.any()
    env.close()


def test_a_drone_correction_along_the_route_points_at_the_goal():
    env = hetswarm_marl.parallel_env(scenario="failure")
    layout = env.obs_layout("drone_0")
    view = ThreatView(layout)
    obs = _observation(layout, 0.9)
    goal = layout.unpack(obs)["goal_rel"][:2]
    world = view.to_world(np.array([1.0, 0.0, 0.2], np.float32), obs)
    np.testing.assert_allclose(world[:2], goal / np.linalg.norm(goal), atol=1e-6)
    assert world[2] == pytest.approx(0.2)
    left = view.to_world(np.array([0.0, 1.0, 0.0], np.float32), obs)
    assert goal[0] * left[1] - goal[1] * left[0] > 0  # frame y is to the left of the route
    rover = ThreatView(env.obs_layout("rover_0"))
    delta = np.array([0.5, -0.2], np.float32)
    np.testing.assert_array_equal(rover.to_world(delta, obs), delta)  # body frame already
    env.close()
