"""Episode semantics: determinism, termination reasons, truncation, teams of several agents."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl import collision_kind_name, termination_reason_name
from hetswarm_marl.scenarios import AgentSpec, ObstacleSpec, ScenarioSpec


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


def test_bodies_parked_from_earlier_layouts_leave_the_physics_unchanged():
    """Each new obstacle geometry adds a body to the pool, parked when unused; an env whose
    pool grew over many layouts must step exactly as a fresh one."""
    grown, fresh = hetswarm_marl.parallel_env(), hetswarm_marl.parallel_env()
    for seed in range(40):
        grown.reset(seed=seed)
    assert len(grown.obstacles.bodies) < sum(map(len, grown.obstacles._pool.values()))
    assert np.array_equal(_rollout(grown, seed=3), _rollout(fresh, seed=3))
    grown.close()
    fresh.close()


def test_another_seed_gives_another_layout():
    env = hetswarm_marl.parallel_env()
    env.reset(seed=1)
    a = env.scenario
    env.reset(seed=2)
    b = env.scenario
    assert [o.position for o in a.obstacles] != [o.position for o in b.obstacles]
    env.close()


def _reason(infos: dict, agent: str = "drone_0") -> str | None:
    return termination_reason_name(infos[agent]["termination_reason"])


def _hit(infos: dict, agent: str) -> str | None:
    return collision_kind_name(infos[agent]["collided_with"])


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
    assert _reason(infos) == "collision"
    assert _hit(infos, "drone_0") == "tall"
    assert _hit(infos, "rover_0") is None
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
    assert _hit(infos, "rover_0") == "low"
    assert _hit(infos, "drone_0") is None
    assert infos["drone_0"]["position"][0] > 2.5  # the drone flew over the low obstacle
    env.close()


def test_leaving_the_arena_terminates(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    env.reset(seed=0)
    _, term, trunc, infos = _drive(
        env, {"drone_0": np.array([-1.0, 0, 0]), "rover_0": np.zeros(2)}, 300
    )
    assert all(term.values()) and not any(trunc.values())
    assert _reason(infos) == "out_of_arena"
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
    assert _reason(infos, "rover_0") == "time_limit"
    env.close()


def test_team_reaching_goals_terminates_with_goal(open_field):
    spec = replace(open_field, goal_tolerance_m=0.5)
    env = hetswarm_marl.parallel_env(scenario=spec)
    env.reset(seed=0)
    env.scenario = replace(env.scenario)  # no-op: goals are checked against env._goals
    env._goals[:, 0] = [1.3, 1.3]
    env._goals[:, 1] = [0.0, -0.5]
    _, term, _, infos = _drive(env, {"drone_0": np.zeros(3), "rover_0": np.array([0.2, 0.0])}, 100)
    assert _reason(infos) == "goal" and all(term.values())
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
    assert _hit(infos, "drone_0") == "drone"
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


# ---------------------------------------------------------------------- numeric infos
def _assert_numeric_infos(infos: dict, agents: list[str]) -> None:
    """Every agent's info has the keys INFO_KEYS, each a finite number or a finite (3,) float
    array: what TorchRL's PettingZooWrapper and PettingZoo's seed tests need."""
    assert list(infos) == agents
    for agent, info in infos.items():
        assert tuple(info) == hetswarm_marl.INFO_KEYS, agent
        for key, value in info.items():
            if key in ("position", "velocity"):
                assert isinstance(value, np.ndarray) and value.shape == (3,), (agent, key)
                assert value.dtype == np.float64 and np.isfinite(value).all(), (agent, key)
            else:
                assert isinstance(value, int | float) and not isinstance(value, bool), (agent, key)
                assert math.isfinite(value), (agent, key, value)
        assert info["link_valid"] == int(agent.startswith("rover"))
        assert info["at_goal"] in (0, 1) and info["clearance_valid"] in (0, 1)


def _head_on(n_drones: int, n_rovers: int) -> ScenarioSpec:
    """Two drones (or two rovers) 1.5 m apart facing each other; the rest far away."""
    far_d, far_r = AgentSpec((1.0, 3.0), (9.0, 3.0)), AgentSpec((1.0, -3.0), (9.0, -3.0))
    pair = (AgentSpec((1.0, 0.0), (9.0, 0.0)), AgentSpec((2.5, 0.0), (9.0, 1.0), math.pi))
    return ScenarioSpec(
        name="head-on",
        drones=pair if n_drones == 2 else (far_d,),
        rovers=pair if n_rovers == 2 else (far_r,),
        time_limit_s=20.0,
    )


def _goal_case(open_field):
    env = hetswarm_marl.parallel_env(scenario=replace(open_field, goal_tolerance_m=0.5))
    infos = env.reset(seed=0)[1]
    env._goals[:, 0] = [1.3, 1.3]
    env._goals[:, 1] = [0.0, -0.5]
    return env, infos, {"drone_0": np.zeros(3), "rover_0": np.array([0.2, 0.0])}


EPISODE_ENDS = {
    # case: (scenario fixture, env kwargs, actions, termination reason, {agent: collided_with})
    "tall": ("wall_ahead", {}, {"drone_0": [0.6, 0, 0], "rover_0": [0, 0]}, "collision", "tall"),
    "ground": ("open_field", {}, {"drone_0": [0, 0, -1], "rover_0": [0, 0]}, "collision", "ground"),
    "out_of_arena": ("open_field", {}, {"drone_0": [-1, 0, 0], "rover_0": [0, 0]}, "out_of_arena"),
    "link_broken": (
        "open_field",
        {"link_break_m": 1.0},
        {"drone_0": [0, 0, 0], "rover_0": [1, 0]},
        "link_broken",
    ),
    "drone": (
        _head_on(2, 1),
        {"n_drones": 2},
        {"drone_0": [0.5, 0, 0], "drone_1": [-0.5, 0, 0], "rover_0": [0, 0]},
        "collision",
        "drone",
    ),
    "rover": (
        _head_on(1, 2),
        {"n_rovers": 2},
        {"drone_0": [0, 0, 0], "rover_0": [0.6, 0], "rover_1": [0.6, 0]},
        "collision",
        "rover",
    ),
}


@pytest.mark.parametrize("case", [*EPISODE_ENDS, "time_limit", "goal"])
def test_infos_are_finite_numbers_with_fixed_keys_to_the_last_step(case, request, open_field):
    hit = None
    if case == "goal":
        env, infos, actions = _goal_case(open_field)
        reason = "goal"
    elif case == "time_limit":
        env = hetswarm_marl.parallel_env(scenario=replace(open_field, time_limit_s=0.5))
        infos = env.reset(seed=0)[1]
        actions, reason = {"drone_0": np.zeros(3), "rover_0": np.zeros(2)}, "time_limit"
    else:
        scenario, kwargs, actions, reason, *kind = EPISODE_ENDS[case]
        if isinstance(scenario, str):
            scenario = request.getfixturevalue(scenario)
        env = hetswarm_marl.parallel_env(scenario=scenario, **kwargs)
        infos = env.reset(seed=0)[1]
        hit = kind[0] if kind else None
    agents = list(env.possible_agents)
    _assert_numeric_infos(infos, agents)
    assert all(_reason(infos, a) is None for a in agents)  # code 0 at reset
    actions = {a: np.asarray(v, np.float32) for a, v in actions.items()}
    for _ in range(400):
        _, _, term, trunc, infos = env.step(actions)
        _assert_numeric_infos(infos, agents)
        if not env.agents:
            break
    assert not env.agents, "episode did not end"
    assert {_reason(infos, a) for a in agents} == {reason}
    assert all(term.values()) == (reason != "time_limit") and all(trunc.values()) != all(
        term.values()
    )
    hits = {a: _hit(infos, a) for a in agents}
    if hit is None:
        assert set(hits.values()) == {None}
    else:
        assert hit in hits.values(), hits
    if reason == "goal":
        assert all(info["at_goal"] == 1 for info in infos.values())
    env.close()


def test_clearance_without_obstacles_is_a_flagged_finite_sentinel(open_field, wall_ahead):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    _, infos = env.reset(seed=0)
    arena = env.scenario.arena
    for info in infos.values():
        assert info["clearance_valid"] == 0
        assert info["min_clearance"] == pytest.approx(arena.diagonal + 1.0)
    env.close()
    env = hetswarm_marl.parallel_env(scenario=wall_ahead)
    _, infos = env.reset(seed=0)
    assert infos["drone_0"]["clearance_valid"] == 1
    assert infos["drone_0"]["min_clearance"] == pytest.approx(0.75, abs=0.05)  # 1 m - 0.25 m
    assert infos["rover_0"]["link_length"] == pytest.approx(1.5, abs=0.01)
    assert infos["drone_0"]["link_length"] == 0.0 and infos["drone_0"]["link_valid"] == 0
    env.close()
