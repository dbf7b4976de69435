"""``agents.imitation.trail``: a rover learner's record of its leader's flown path."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from agents.imitation.trail import OFFSETS, LeaderTrail, trail_episode, trail_size
from hetswarm_marl.envs.layout import drone_layout, rover_layout

LAYOUT = rover_layout(k_obstacles=4, n_mates=1, diag=30.0, v_obs=3.0)


def rover_obs(x: float, y: float, yaw: float, leader: tuple[float, float]) -> np.ndarray:
    values = {name: np.zeros(shape) for name, shape in LAYOUT.shapes.items()}
    values["position"] = np.array([x, y])
    values["heading"] = np.array([np.cos(yaw), np.sin(yaw)])
    values["leader_rel"] = np.array([leader[0] - x, leader[1] - y, 1.0])
    return LAYOUT.pack(values)


def points(feats: np.ndarray) -> np.ndarray:
    """The body-frame path points of a trail's values, one row per offset."""
    return feats[:-1].reshape(len(OFFSETS), 2)


def fly(trail: LeaderTrail, leader_xy: list[tuple[float, float]], rover) -> np.ndarray:
    """Push one observation per leader position (the rover parked at ``rover``)."""
    feats = None
    for lx, ly in leader_xy:
        feats = trail.features(rover_obs(*rover, (lx, ly)))
    return feats


def leg(start, end, n: int = 21) -> list[tuple[float, float]]:
    return [tuple(start + (end - start) * f) for f in np.linspace(0, 1, n)]


def test_points_lie_on_the_flown_path_ahead_of_the_rover_in_its_frame():
    """The leader flew east 3 m; the rover at (1, 0.5) faces east: its path point is 0.5 m to
    its right, the points ahead run along the path, 2 m of path remain to the leader."""
    trail = LeaderTrail(LAYOUT)
    path = leg(np.array([0.0, 0.0]), np.array([3.0, 0.0]))
    for lx, ly in path:  # the rover drives along behind, to (1, 0.5)
        feats = trail.features(rover_obs(min(lx, 1.0), 0.5, 0.0, (lx, ly)))
    expected = np.array([[d, -0.5] for d in OFFSETS])
    np.testing.assert_allclose(points(feats), expected, atol=1e-5)
    assert feats[-1] == pytest.approx(2.0, abs=1e-5)
    assert trail.size == trail_size() == feats.size


def test_the_trail_bends_where_the_leader_turned_not_toward_the_leader():
    """East to (2, 0), then north to (2, 2): from (1.7, 0) the points ahead turn the corner
    (the rover expert's path), while the leader itself is off to the left."""
    trail = LeaderTrail(LAYOUT)
    corner = leg(np.array([0.0, 0.0]), np.array([2.0, 0.0])) + leg(
        np.array([2.0, 0.0]), np.array([2.0, 2.0])
    )
    s = 0.0
    for lx, ly in corner:  # the rover follows along the first leg
        s = min(max(s, lx - 0.3), 1.7)
        feats = trail.features(rover_obs(s, 0.0, 0.0, (lx, ly)))
    pts = points(feats)
    np.testing.assert_allclose(pts[OFFSETS.index(0.0)], [0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(pts[OFFSETS.index(0.2)], [0.2, 0.0], atol=1e-5)
    np.testing.assert_allclose(pts[OFFSETS.index(1.0)], [0.3, 0.7], atol=1e-5)
    np.testing.assert_allclose(pts[OFFSETS.index(1.5)], [0.3, 1.2], atol=1e-5)
    assert feats[-1] == pytest.approx(2.3, abs=1e-5)


def test_points_turn_with_the_rovers_heading():
    """The same path seen by a rover facing north: ahead along the path (east) is its right."""
    east, north = LeaderTrail(LAYOUT), LeaderTrail(LAYOUT)
    path = leg(np.array([0.0, 0.0]), np.array([3.0, 0.0]))
    a = fly(east, path, (0.0, 0.0, 0.0))
    b = fly(north, path, (0.0, 0.0, np.pi / 2))
    np.testing.assert_allclose(
        points(b), points(a) @ np.array([[0.0, -1.0], [1.0, 0.0]]), atol=1e-5
    )


def test_reset_forgets_the_path():
    trail = LeaderTrail(LAYOUT)
    fresh = trail.features(rover_obs(0.0, 0.0, 0.0, (5.0, 0.0)))
    fly(trail, leg(np.array([0.0, 3.0]), np.array([5.0, 3.0])), (0.0, 0.0, 0.0))
    trail.reset()
    np.testing.assert_array_equal(trail.features(rover_obs(0.0, 0.0, 0.0, (5.0, 0.0))), fresh)


def test_push_appends_and_the_space_holds_what_a_real_episode_gives():
    """In the env, with the expert driving: every pushed vector is the observation followed by
    the trail, inside the declared space."""
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    from agents.expert import make_expert_team

    team = make_expert_team(env)
    trail = LeaderTrail(env.obs_layout("rover_0"))
    space = trail.space(env.observation_space("rover_0"))
    obs, _ = env.reset(seed=3)
    gaps = []
    for _ in range(240):
        pushed = trail.push(obs["rover_0"])
        np.testing.assert_array_equal(pushed[: obs["rover_0"].size], obs["rover_0"])
        assert space.contains(pushed)
        gaps.append(pushed[-1])
        obs, *_ = env.step({a: team[a].predict(obs[a])[0] for a in env.agents})
        if not env.agents:
            break
    env.close()
    assert max(gaps) > 0.3  # the drone flew ahead along a path the rover has not covered


def test_a_drone_layout_or_a_wrong_observation_is_refused():
    with pytest.raises(ValueError, match="leader_rel"):
        LeaderTrail(drone_layout(4, 1, 30.0, 5.0, 3.0))
    with pytest.raises(ValueError, match="offsets"):
        LeaderTrail(LAYOUT, offsets=(0.0, float("nan")))
    with pytest.raises(ValueError, match=rf"shape \({LAYOUT.size},\)"):
        LeaderTrail(LAYOUT).features(np.zeros(LAYOUT.size + 1, np.float32))


def test_an_empty_recorded_episode_keeps_the_trails_width():
    empty = trail_episode(LAYOUT, np.zeros((0, LAYOUT.size), np.float32))
    assert empty.shape == (0, LAYOUT.size + trail_size())
