"""The expert as Policy objects: actions in the action space, finite, reset, batches, teams."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

import hetswarm_marl
from agents.base import Policy
from agents.expert import (
    APFParams,
    ExpertDronePolicy,
    ExpertRoverPolicy,
    FormationParams,
    make_expert_team,
)
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.layout import drone_layout, rover_layout

K, DIAG = 8, 12.0
DRONE = drone_layout(K, 1, DIAG, 3.0, 3.0)
ROVER = rover_layout(K, 1, DIAG, 3.0)
ACT = {3: spaces.Box(-1.0, 1.0, (3,), np.float32), 2: spaces.Box(-1.0, 1.0, (2,), np.float32)}


def _random_obstacles(rng: np.random.Generator, n_valid: int, low_ok: bool) -> np.ndarray:
    rows = np.zeros((K, 8), np.float32)
    rows[:, 2] = DIAG
    dist = np.sort(rng.uniform(-0.1, 4.0, n_valid))
    ang = rng.uniform(-np.pi, np.pi, n_valid)
    rows[:n_valid, 0] = np.abs(dist) * np.cos(ang)
    rows[:n_valid, 1] = np.abs(dist) * np.sin(ang)
    rows[:n_valid, 2] = dist
    rows[:n_valid, 3:5] = rng.uniform(-0.6, 0.6, (n_valid, 2)) * (
        rng.uniform(size=(n_valid, 1)) < 0.3
    )
    rows[:n_valid, 5] = rng.choice([0.15, 0.2, 0.25], n_valid)
    rows[:n_valid, 6] = (rng.uniform(size=n_valid) < 0.5) if low_ok else 0.0
    rows[:n_valid, 7] = 1.0
    return rows


def _drone_obs(rng: np.random.Generator) -> np.ndarray:
    return DRONE.pack(
        {
            "position": rng.uniform([0, -3, 0], [10, 3, 2]),
            "velocity": rng.uniform(-1, 1, 3),
            "goal_rel": rng.uniform(-9, 9, 3) * [1, 1, 0.2],
            "obstacles": _random_obstacles(rng, int(rng.integers(0, K + 1)), low_ok=False),
            "teammates": np.r_[rng.uniform(-2, 2, 6), float(rng.integers(0, 2))][None],
            "time_left_frac": rng.uniform(),
        }
    )


def _rover_obs(rng: np.random.Generator) -> np.ndarray:
    yaw = rng.uniform(-np.pi, np.pi)
    return ROVER.pack(
        {
            "position": rng.uniform([0, -3], [10, 3]),
            "heading": (np.cos(yaw), np.sin(yaw)),
            "velocity": rng.uniform(-0.8, 0.8, 2),
            "speed": rng.uniform(-0.8, 0.8),
            "yaw_rate": rng.uniform(-2, 2),
            "goal_rel": rng.uniform(-9, 9, 2),
            "leader_rel": rng.uniform(-3, 3, 3),
            "leader_vel": rng.uniform(-1, 1, 3),
            "obstacles": _random_obstacles(rng, int(rng.integers(0, K + 1)), low_ok=True),
            "teammates": np.r_[rng.uniform(-2, 2, 4), float(rng.integers(0, 2))][None],
            "time_left_frac": rng.uniform(),
        }
    )


@pytest.mark.parametrize(
    ("make_policy", "make_obs", "dim"),
    [
        (lambda: ExpertDronePolicy(DRONE), _drone_obs, 3),
        (lambda: ExpertDronePolicy(DRONE, APFParams(escape=True)), _drone_obs, 3),
        (lambda: ExpertRoverPolicy(ROVER, bounds=(0, 10, -3, 3)), _rover_obs, 2),
        (lambda: ExpertRoverPolicy(ROVER), _rover_obs, 2),
    ],
)
def test_actions_lie_in_the_action_space_for_random_valid_observations(make_policy, make_obs, dim):
    rng = np.random.default_rng(0)
    policy = make_policy()
    assert isinstance(policy, Policy)
    for _ in range(400):
        act, state = policy.predict(make_obs(rng))
        assert state is None
        assert act.dtype == np.float32 and act.shape == (dim,)
        assert np.isfinite(act).all() and ACT[dim].contains(act)


@pytest.mark.parametrize(
    ("make_policy", "make_obs"),
    [
        (lambda: ExpertDronePolicy(DRONE, APFParams(escape=True)), _drone_obs),
        (lambda: ExpertRoverPolicy(ROVER), _rover_obs),
    ],
)
def test_reset_restores_the_zero_state(make_policy, make_obs):
    rng = np.random.default_rng(1)
    stream = [make_obs(rng) for _ in range(300)]
    policy = make_policy()
    first = [policy.predict(o)[0] for o in stream]
    policy.reset()
    again = [policy.predict(o)[0] for o in stream]
    np.testing.assert_array_equal(first, again)
    fresh = make_policy()
    np.testing.assert_array_equal(first, [fresh.predict(o)[0] for o in stream])


def test_episode_start_resets_like_reset():
    rng = np.random.default_rng(2)
    stream = [_rover_obs(rng) for _ in range(100)]
    a, b = ExpertRoverPolicy(ROVER), ExpertRoverPolicy(ROVER)
    for o in stream:
        a.predict(o)
    a.predict(stream[0], episode_start=np.array([True]))
    b.predict(stream[0])
    for o in stream[1:]:
        np.testing.assert_array_equal(a.predict(o)[0], b.predict(o)[0])


@pytest.mark.parametrize(
    ("make_policy", "make_obs"),
    [
        (lambda: ExpertDronePolicy(DRONE), _drone_obs),
        (lambda: ExpertRoverPolicy(ROVER), _rover_obs),
    ],
)
@pytest.mark.parametrize("bad", ["nan", "inf", "text"])
def test_a_bad_observation_is_refused_and_leaves_the_expert_as_it_was(make_policy, make_obs, bad):
    """NaN used to come back as NaN actions from the drone, and broke the rover for good: its
    leader path took the NaN and every later call raised IndexError."""
    rng = np.random.default_rng(4)
    stream = [make_obs(rng) for _ in range(60)]
    policy, clean = make_policy(), make_policy()
    for o in stream[:30]:
        policy.predict(o)
        clean.predict(o)
    obs = stream[30].copy()
    poisoned = obs.astype(str) if bad == "text" else obs
    if bad != "text":
        poisoned[3] = np.nan if bad == "nan" else np.inf
    with pytest.raises(ValueError, match="NaN or inf" if bad != "text" else "not numeric"):
        policy.predict(poisoned)
    with pytest.raises(ValueError, match="NaN or inf" if bad != "text" else "not numeric"):
        policy.predict(np.stack([obs, poisoned]) if bad != "text" else poisoned[None])
    for o in stream[30:]:
        np.testing.assert_array_equal(policy.predict(o)[0], clean.predict(o)[0])


def test_batched_observations_give_one_action_per_row():
    rng = np.random.default_rng(3)
    batch = np.stack([_drone_obs(rng) for _ in range(5)])
    act, _ = ExpertDronePolicy(DRONE).predict(batch)
    assert act.shape == (5, 3) and act.dtype == np.float32
    single = [ExpertDronePolicy(DRONE).predict(o)[0] for o in batch]
    np.testing.assert_array_equal(act, single)
    with pytest.raises(ValueError, match="layout"):
        ExpertDronePolicy(DRONE).predict(np.zeros(5, np.float32))


def test_formation_offsets_alternate_sides_per_follower():
    f = FormationParams()
    assert [f.offset_for(k) for k in range(4)] == [
        (0.0, -0.5),
        (-0.0, 0.5),
        (0.0, -1.0),
        (-0.0, 1.0),
    ]


@pytest.mark.parametrize(("n_drones", "n_rovers"), [(1, 1), (2, 2), (1, 2)])
def test_team_covers_every_agent_and_acts_in_its_space(n_drones, n_rovers):
    env = hetswarm_marl.parallel_env(
        scenario="paper-static-a", n_drones=n_drones, n_rovers=n_rovers
    )
    try:
        team = make_expert_team(env)
        assert sorted(team) == sorted(env.possible_agents)
        obs, _ = env.reset(seed=0)
        for _ in range(20):
            actions = {}
            for a in env.agents:
                act, _ = team[a].predict(obs[a])
                assert env.action_space(a).contains(act)
                actions[a] = act
            obs, *_ = env.step(actions)
        trails = [team[r]._trail for r in env.possible_agents if r.startswith("rover")]
        assert len(set(trails)) == (1 if n_drones == n_rovers else n_rovers)
    finally:
        env.close()


def test_team_needs_the_velocity_action_mode():
    class FakeEnv:
        config = EnvConfig(action_mode="low_level")
        possible_agents = ["drone_0", "rover_0"]

    with pytest.raises(ValueError, match="velocity"):
        make_expert_team(FakeEnv())


def test_paper_faithful_team_drops_the_additions():
    env = hetswarm_marl.parallel_env(scenario="paper-static-a")
    try:
        tuned, paper = make_expert_team(env), make_expert_team(env, paper_faithful=True)
        assert tuned["drone_0"].params.escape and not paper["drone_0"].params.escape
        assert tuned["rover_0"].avoid.enabled and not paper["rover_0"].avoid.enabled
        assert not paper["rover_0"].brake.enabled
        assert paper["rover_0"].impedance == tuned["rover_0"].impedance
    finally:
        env.close()
