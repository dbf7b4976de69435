"""Episode semantics: determinism, termination reasons, truncation, teams of several agents."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.scenarios import ObstacleSpec


def _rollout(env, seed: int, steps: int = 200) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = []
    for _ in range(steps):
        if not env.agents:
            break
        acts = {
            a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32) for a in env.agents
        }
        obs, rew, *_ = env.step(acts)
        out.append(np.concatenate([obs[a] for a in sorted(obs)] + [[rew[a] for a in sorted(rew)]]))
    return np.array(out)


def test_same_seed_gives_bitwise_identical_200_step_trajectories():
    env_a, env_b = hetswarm_marl.parallel_env(), hetswarm_marl.parallel_env()
    first = _rollout(env_a, seed=3)
    _rollout(env_a, seed=11)  # history must not leak into the next episode
    again = _rollout(env_a, seed=3)
    fresh = _rollout(env_b, seed=3)
    assert first.shape[0] == 200
    assert np.array_equal(first, again)
    assert np.array_equal(first, fresh)
    env_a.close()
    env_b.close()


def test_another_seed_gives_another_layout():
    env = hetswarm_marl.parallel_env()
    env.reset(seed=1)
    a = env.scenario
    env.reset(seed=2)
    b = env.scenario
    assert [o.position for o in a.obstacles] != [o.position for o in b.obstacles]
    env.close()


def _drive(env, action: dict, max_steps: int):
    for _ in range(max_steps):
        obs, rew, term, trunc, infos = env.step(action)
        if not env.agents:
            return rew, term, trunc, infos
    raise AssertionError("episode did not end")


def test_drone_flying_into_tall_obstacle_terminates_with_collision(wall_ahead):
    env = hetswarm_marl.parallel_env(scenario=wall_ahead)
    env.reset(seed=0)
    rew, term, trunc, infos = _drive(
        env, {"drone_0": np.array([0.6, 0, 0]), "rover_0": np.zeros(2)}, 200
    )
    assert term == {"drone_0": True, "rover_0": True} and not any(trunc.values())
    assert infos["drone_0"]["termination_reason"] == "collision"
    assert infos["drone_0"]["collided_with"] == "tall"
    assert infos["rover_0"]["collided_with"] is None
    assert rew["drone_0"] < -5 and rew["rover_0"] > -5
    env.close()


def test_rover_hits_low_obstacle_but_drone_flies_over_it(wall_ahead):
    spec = replace(
        wall_ahead,
        drones=(replace(wall_ahead.drones[0], start=(1.0, -1.5), goal=(9.0, -1.5)),),
        rovers=(replace(wall_ahead.rovers[0], start=(1.0, -0.3), goal=(9.0, -0.3)),),
    )
    spec = replace(
        spec,
        obstacles=(
            ObstacleSpec(kind="low", position=(2.0, -1.5), radius=0.3),
            ObstacleSpec(kind="low", position=(3.0, -0.3), radius=0.2),
        ),
    )
    env = hetswarm_marl.parallel_env(scenario=spec)
    env.reset(seed=0)
    # the drone passes above the low obstacle at x=2 long before the rover reaches its own at x=3
    _, term, _, infos = _drive(
        env, {"drone_0": np.array([0.5, 0, 0]), "rover_0": np.array([0.5, 0])}, 300
    )
    assert infos["rover_0"]["collided_with"] == "low"
    assert infos["drone_0"]["collided_with"] is None
    assert infos["drone_0"]["position"][0] > 2.5  # the drone flew over the low obstacle
    env.close()


def test_leaving_the_arena_terminates(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    env.reset(seed=0)
    _, term, trunc, infos = _drive(
        env, {"drone_0": np.array([-1.0, 0, 0]), "rover_0": np.zeros(2)}, 300
    )
    assert all(term.values()) and not any(trunc.values())
    assert infos["drone_0"]["termination_reason"] == "out_of_arena"
    env.close()


def test_time_limit_truncates_only(open_field):
    env = hetswarm_marl.parallel_env(scenario=replace(open_field, time_limit_s=1.0))
    env.reset(seed=0)
    n = 0
    while env.agents:
        _, _, term, trunc, infos = env.step({"drone_0": np.zeros(3), "rover_0": np.zeros(2)})
        n += 1
        assert n <= 48
    assert n == 48
    assert all(trunc.values()) and not any(term.values())
    assert infos["rover_0"]["termination_reason"] == "time_limit"
    env.close()


def test_team_reaching_goals_terminates_with_goal(open_field):
    spec = replace(open_field, goal_tolerance_m=0.5)
    env = hetswarm_marl.parallel_env(scenario=spec)
    env.reset(seed=0)
    env.scenario = replace(env.scenario)  # no-op: goals are checked against env._goals
    env._goals[:, 0] = [1.3, 1.3]
    env._goals[:, 1] = [0.0, -0.5]
    _, term, _, infos = _drive(env, {"drone_0": np.zeros(3), "rover_0": np.array([0.2, 0.0])}, 100)
    assert infos["drone_0"]["termination_reason"] == "goal" and all(term.values())
    env.close()


def test_two_drones_two_rovers_run_and_can_collide_with_each_other():
    env = hetswarm_marl.parallel_env(n_drones=2, n_rovers=2)
    obs, _ = env.reset(seed=0)
    assert env.agents == ["drone_0", "drone_1", "rover_0", "rover_1"]
    assert env.leader_of("rover_1") == "drone_1"
    rng = np.random.default_rng(0)
    for _ in range(100):
        if not env.agents:
            break
        obs, *_ = env.step({a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.agents})
    mates = env.obs_layout("drone_0").unpack(obs["drone_0"])["teammates"]
    assert mates[0, -1] == 1.0  # the other drone is listed
    env.close()
    # two drones flying head-on collide with each other
    env = hetswarm_marl.parallel_env(n_drones=2, n_rovers=1, scenario="paper-static-a")
    env.reset(seed=0)
    d0, d1 = env.drones
    gap = np.array(d1.read_state()[0]) - np.array(d0.read_state()[0])
    v = gap / np.linalg.norm(gap)
    act = {
        "drone_0": np.array([v[0], v[1], 0]) * 0.5,
        "drone_1": -np.array([v[0], v[1], 0]) * 0.5,
        "rover_0": np.zeros(2),
    }
    _, _, _, infos = _drive(env, act, 200)
    assert infos["drone_0"]["collided_with"] == "drone"
    env.close()


@pytest.mark.parametrize(
    "scenario", ["static", "failure", "paper-dynamic-dense", "failure-crossing"]
)
def test_families_and_builtins_load_and_step(scenario):
    env = hetswarm_marl.parallel_env(scenario=scenario)
    env.reset(seed=0)
    assert len(env.scenario.obstacles) >= 10
    env.step({a: env.action_space(a).sample() for a in env.agents})
    env.close()
