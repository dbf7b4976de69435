"""The batched experts equal the scalar experts row by row, on real rollouts of a vector env
driven by them (through autoresets, with the drone's stall escape engaging)."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from agents.batched import BatchedDronePolicy, make_batched_expert_team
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


@pytest.mark.parametrize("team", [(1, 1), (2, 2)], ids=["1+1", "2+2"])
@pytest.mark.parametrize("profile", ["default", "paper"])
def test_rows_equal_scalar_experts(trap, team, profile):
    n = 3
    vec = hetswarm_marl.vector_env(
        num_envs=n, scenario=trap, n_drones=team[0], n_rovers=team[1], max_cycles=320
    )
    batched = make_batched_expert_team(vec, n, profile)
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
