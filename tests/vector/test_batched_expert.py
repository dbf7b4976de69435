"""The batched experts equal the scalar experts row by row, on real rollouts of a vector env
driven by them (through autoresets, with the drone's stall escape engaging)."""

from __future__ import annotations

import numpy as np
import pytest

import agents.batched.rover as batched_rover
import hetswarm_marl
from agents.batched import BatchedDronePolicy, BatchedRoverPolicy, make_batched_expert_team
from agents.expert import make_expert_team
from hetswarm_marl.scenarios import AgentSpec, ObstacleSpec, ScenarioSpec


@pytest.fixture
def trap(mixed_scenario) -> ScenarioSpec:
    """The mixed scenario plus a wall straight across the drones' way: the APF stalls in
    front of it (a local minimum) and, with the escape on, slides round it."""
    wall = ObstacleSpec(kind="tall", position=(2.8, 0.6), shape="box", half_extents=(0.1, 1.1))
    return ScenarioSpec(
        name="trap",
        drones=(AgentSpec(start=(1.0, 0.6), goal=(9.0, 0.6)),),
        rovers=(AgentSpec(start=(1.0, -1.2), goal=(9.0, -1.2)),),
        obstacles=(wall, *mixed_scenario.obstacles[1:]),
        time_limit_s=20.0,
    )


@pytest.fixture(params=["vector", "rows"])
def rover_mode(request, monkeypatch) -> str:
    """Run the batched rover vectorised (``VectorRover``) or per row (``_ScalarRows``)."""
    monkeypatch.setattr(batched_rover, "VECTOR_MIN_ROWS", 1 if request.param == "vector" else 999)
    return request.param


@pytest.mark.parametrize("team", [(1, 1), (2, 2)], ids=["1+1", "2+2"])
@pytest.mark.parametrize("profile", ["default", "paper"])
def test_rows_equal_scalar_experts(trap, team, profile, rover_mode):
    n = 3
    vec = hetswarm_marl.vector_env(
        num_envs=n, scenario=trap, n_drones=team[0], n_rovers=team[1], max_cycles=320
    )
    batched = make_batched_expert_team(vec, n, profile)
    assert all(
        p.vectorised == (rover_mode == "vector")
        for p in batched.values()
        if isinstance(p, BatchedRoverPolicy)
    )
    scalar = [make_expert_team(vec, profile) for _ in range(n)]
    obs, _ = vec.reset(seed=2)
    starts = np.ones(n, bool)
    escaped = False
    for _ in range(340):
        acts = {a: batched[a].predict(obs[a], episode_start=starts)[0] for a in vec.agents}
        for i in range(n):
            for a in vec.agents:
                if starts[i]:
                    scalar[i][a].reset()
                want = scalar[i][a].predict(obs[a][i])[0]
                assert acts[a][i].tobytes() == want.tobytes(), (a, i)
        drones = [p for p in batched.values() if isinstance(p, BatchedDronePolicy)]
        escaped |= any(p.escaping.any() for p in drones)
        obs, _, term, trunc, _ = vec.step(acts)
        starts = term["drone_0"] | trunc["drone_0"]
    assert escaped == (profile == "default")
    vec.close()


def test_batch_size_and_resets():
    vec = hetswarm_marl.vector_env(num_envs=2)
    obs, _ = vec.reset(seed=0)
    drone = make_batched_expert_team(vec, 2)["drone_0"]
    with pytest.raises(ValueError, match=r"expected \(2, "):
        drone.predict(obs["drone_0"][:1])
    with pytest.raises(ValueError, match="batch_size"):
        make_batched_expert_team(vec, 0)
    drone._state["hold"][:] = 1.0
    drone.predict(obs["drone_0"], episode_start=np.array([True, False]))
    assert drone.escaping.tolist() == [False, True]
    # rows: only those rows' state moves
    before = {k: v.copy() for k, v in drone._state.items()}
    drone.predict(obs["drone_0"][1:], rows=np.array([1]))
    assert all(drone._state[k][0] == before[k][0] for k in before)
    assert drone._state["hold"][1] < before["hold"][1]
    vec.close()


def _rollout(vec, batched, scalar, steps: int, seed: int) -> dict[str, int]:
    """Drive ``vec`` by ``batched``, assert every rover row equals its scalar expert bit for
    bit; counts of the rover branches seen (in the scalar experts)."""
    n = vec.num_envs
    seen = dict.fromkeys(("linked", "moving_linked", "evading", "reconnect", "ends"), 0)
    obs, _ = vec.reset(seed=seed)
    starts = np.ones(n, bool)
    for t in range(steps):
        acts = {a: batched[a].predict(obs[a], episode_start=starts)[0] for a in vec.agents}
        for i in range(n):
            for a in vec.agents:
                if not a.startswith("rover"):
                    continue
                e = scalar[i][a]
                if starts[i]:
                    e.reset()
                was = e.disconnected
                want = e.predict(obs[a][i])[0]
                assert acts[a][i].tobytes() == want.tobytes(), (a, i, t)
                seen["linked"] += e.linked_to_obstacle
                seen["moving_linked"] += e._obstacles.moving_linked
                seen["evading"] += e._check.active
                seen["reconnect"] += was and not e.disconnected
        obs, _, term, trunc, _ = vec.step(acts)
        starts = term["drone_0"] | trunc["drone_0"]
        seen["ends"] += int(starts.sum())
    return seen


@pytest.mark.parametrize(
    ("scenario", "team", "profile"),
    [
        ("dynamic", (1, 1), "default"),
        ("paper-dynamic-dense", (2, 2), "default"),
        ("paper-dynamic-dense", (2, 2), "paper"),
        ("failure", (1, 1), "default"),
    ],
)
def test_vector_rover_dense_rollouts(monkeypatch, scenario, team, profile):
    """Long rollouts through dense moving obstacles (generated families, autoresets): obstacle
    links to static and moving obstacles, disconnection and reconnection, evasions all occur,
    and the vectorised rover stays bit-identical to the scalar experts."""
    monkeypatch.setattr(batched_rover, "VECTOR_MIN_ROWS", 1)
    n = 4
    vec = hetswarm_marl.vector_env(
        num_envs=n, scenario=scenario, n_drones=team[0], n_rovers=team[1], max_cycles=450
    )
    batched = make_batched_expert_team(vec, n, profile)
    scalar = [make_expert_team(vec, profile) for _ in range(n)]
    seen = _rollout(vec, batched, scalar, 700, seed=5)
    vec.close()
    assert seen["linked"] > 100 and seen["ends"] > 0, seen
    if profile == "default":
        assert seen["evading"] > 100, seen
    if team == (1, 1):
        assert seen["moving_linked"] > 100, seen
    if scenario == "failure":  # reconnections are rare: this seed has one
        assert seen["reconnect"] > 0, seen


def test_vector_rover_rows_and_fallback(monkeypatch):
    """``rows`` moves only those rows; a world-frame formation runs per row."""
    monkeypatch.setattr(batched_rover, "VECTOR_MIN_ROWS", 1)
    vec = hetswarm_marl.vector_env(num_envs=3, scenario="paper-dynamic-dense")
    obs, _ = vec.reset(seed=1)
    rover = make_batched_expert_team(vec, 3)["rover_0"]
    scalar = [make_expert_team(vec)["rover_0"] for _ in range(3)]
    for t in range(60):
        sub = np.array([0, 2]) if t % 3 else np.array([1])
        got = rover.predict(obs["rover_0"][sub], rows=sub)[0]
        for k, i in enumerate(sub.tolist()):
            assert got[k].tobytes() == scalar[i].predict(obs["rover_0"][i])[0].tobytes()
        obs = vec.step({a: np.zeros((3, *vec.single_action_space(a).shape)) for a in vec.agents})[0]
    with pytest.raises(ValueError, match=r"expected \(3, "):
        rover.predict(obs["rover_0"][:2])
    world = make_batched_expert_team(vec, 3, overrides={"formation.frame": "world"})["rover_0"]
    assert rover.vectorised and not world.vectorised
    vec.close()


@pytest.fixture
def batched_team(rover_mode):
    """A vector env of 3 worlds, reset, and its batched expert team (rover in both modes)."""
    vec = hetswarm_marl.vector_env(num_envs=3)
    obs, _ = vec.reset(seed=0)
    yield make_batched_expert_team(vec, 3), obs
    vec.close()


@pytest.mark.parametrize("agent", ["drone_0", "rover_0"])
def test_bad_observations_are_refused_naming_the_rows(batched_team, agent):
    team, obs = batched_team
    policy, good = team[agent], obs[agent]
    for value, row in ((np.nan, 1), (np.inf, 2)):
        bad = good.copy()
        bad[row, 0] = value
        with pytest.raises(
            ValueError, match=rf"observation contains NaN or inf in row\(s\) \[{row}\]"
        ):
            policy.predict(bad)
    for bad in (good.astype(str), good.astype(complex)):
        with pytest.raises(ValueError, match="observation is not numeric"):
            policy.predict(bad)
    assert np.isfinite(policy.predict(good)[0]).all()  # nothing refused was kept


@pytest.mark.parametrize("agent", ["drone_0", "rover_0"])
def test_bad_rows_and_episode_starts_are_refused(batched_team, agent):
    team, obs = batched_team
    policy, good = team[agent], obs[agent]
    two = good[:2]
    cases = [
        (np.array([0, 3]), r"rows \[3\] are outside \[0, 3\)"),
        (np.array([0, -1]), r"rows \[-1\] are outside"),  # numpy would take the last row
        (np.array([1, 1]), "rows must be distinct"),
        (np.array([0.0, 1.0]), "integer row indices"),
        (np.array([True, True]), "np.flatnonzero"),  # numpy would read it as rows 1 and 1
    ]
    for rows, match in cases:
        with pytest.raises(ValueError, match=match):
            policy.predict(two, rows=rows)
    with pytest.raises(ValueError, match=r"episode_start has shape \(2,\); expected \(3,\)"):
        policy.predict(good, episode_start=np.array([True, False]))
    with pytest.raises(ValueError, match="episode_start is not numeric"):
        policy.predict(good, episode_start=np.array(["no", "no", "no"]))
    with pytest.raises(ValueError, match=r"rows \[5\] are outside"):
        policy.reset(np.array([5]))
    with pytest.raises(ValueError, match=r"bool mask must have shape \(3,\)"):
        policy.reset(np.array([True]))
    policy.reset(np.array([True, False, True]))
    assert policy.predict(two, rows=np.array([2, 0]))[0].shape[0] == 2


def test_batch_size_is_bounded_and_takes_numpy_integers():
    env = hetswarm_marl.parallel_env()
    with pytest.raises(ValueError, match=r"batch_size must be an integer in \[1, 1024\]"):
        make_batched_expert_team(env, 10**9)  # refused before 10**9 teams are built
    with pytest.raises(ValueError, match="batch_size must be an integer"):
        make_batched_expert_team(env, True)
    team = make_batched_expert_team(env, np.int64(2))
    assert team["drone_0"].batch_size == team["rover_0"].batch_size == 2
