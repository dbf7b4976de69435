"""CBS team in the env: drones and rovers reach their goals on the builtin static scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hetswarm_marl
from agents.base import Policy
from agents.cbs.team import make_cbs_team
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.scenarios.suites import get_suite

STATIC = get_suite("paper-static")


def _run(env, team, max_steps: int) -> dict:
    """One episode; per agent: travelled planar path (m), smallest clearance (m)."""
    obs, infos = env.reset(seed=0)
    for p in team.values():
        p.reset()
    travelled = dict.fromkeys(env.possible_agents, 0.0)
    clearance = dict.fromkeys(env.possible_agents, math.inf)
    last = {a: infos[a]["position"][:2].copy() for a in env.possible_agents}
    for _ in range(max_steps):
        actions = {}
        for a in env.agents:
            act, _ = team[a].predict(obs[a])
            space = env.action_space(a)
            assert act.dtype == np.float32 and act.shape == space.shape and space.contains(act)
            actions[a] = act
        obs, _, term, trunc, infos = env.step(actions)
        for a, info in infos.items():
            xy = info["position"][:2]
            travelled[a] += float(np.linalg.norm(xy - last[a]))
            last[a] = xy.copy()
            clearance[a] = min(clearance[a], info["min_clearance"])
        if not env.agents:
            break
    return {"infos": infos, "travelled": travelled, "clearance": clearance}


@pytest.mark.parametrize("spec", STATIC, ids=[s.name for s in STATIC])
def test_cbs_drone_and_rover_reach_their_goals(spec):
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        team = make_cbs_team(env, spec)
        assert set(team) == set(env.possible_agents)
        assert all(isinstance(p, Policy) for p in team.values())
        z = team["drone_0"].route.line.points[:, 2]
        assert np.allclose(z, spec.flight_height_m), "drones hold the scenario's flight height"
        limit = int(spec.time_limit_s * env.config.sim.ctrl_hz) + 5
        out = _run(env, team, limit)
    finally:
        env.close()
    infos = out["infos"]
    reasons = {
        a: hetswarm_marl.termination_reason_name(i["termination_reason"]) for a, i in infos.items()
    }
    assert set(reasons.values()) == {"goal"}, reasons
    for info in infos.values():
        assert hetswarm_marl.collision_kind_name(info["collided_with"]) is None
        assert info["goal_distance"] < spec.goal_tolerance_m
        assert info["t"] < spec.time_limit_s
    d, r = spec.drones[0], spec.rovers[0]
    assert out["travelled"]["drone_0"] < 1.25 * math.dist(d.start, d.goal)
    assert out["travelled"]["rover_0"] < 1.35 * math.dist(r.start, r.goal)
    assert out["clearance"]["rover_0"] > 0.22, "rover body (0.22 m radius) kept off obstacles"
    assert out["clearance"]["drone_0"] > 0.06, "drone (0.06 m radius) kept off tall obstacles"


def test_two_drones_two_rovers_joint_plans_reach_goals_without_collision():
    spec = STATIC[0]
    env = hetswarm_marl.parallel_env(scenario=spec, n_drones=2, n_rovers=2)
    try:
        team = make_cbs_team(env)  # the env's current scenario, expanded to the team size
        routes = {a: p.route for a, p in team.items()}
        assert routes["rover_0"].step_dt is not None, "a shared layer follows the plan's timing"
        out = _run(env, team, int(spec.time_limit_s * env.config.sim.ctrl_hz) + 5)
    finally:
        env.close()
    reasons = {
        a: hetswarm_marl.termination_reason_name(i["termination_reason"])
        for a, i in out["infos"].items()
    }
    assert set(reasons.values()) == {"goal"}, reasons


def test_team_from_config_matches_env_layouts_and_replays_after_reset():
    spec = STATIC[1]
    cfg = EnvConfig(scenario=spec)
    team = make_cbs_team(cfg, spec)
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        for a, p in team.items():
            assert p.layout.size == env.obs_layout(a).size
            assert p.layout.names == env.obs_layout(a).names
        limit = int(spec.time_limit_s * env.config.sim.ctrl_hz) + 5
        first = _run(env, team, limit)["infos"]["drone_0"]["t"]
        second = _run(env, team, limit)["infos"]["drone_0"]["t"]
    finally:
        env.close()
    assert second == pytest.approx(first), "reset() restarts the plan: the episode repeats"
