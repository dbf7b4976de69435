"""The expert team in the env: both profiles solve every builtin static scenario without a
collision, and (slow) the default one the 30-run dynamic sweep at the paper's success rate."""

from __future__ import annotations

import math

import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from hetswarm_marl.scenarios import get_suite


def _episode(env, spec, profile: str = "default") -> dict:
    """One bounded episode of the expert team; outcome and per-agent smallest clearance (m)."""
    team = make_expert_team(env, profile)
    obs, infos = env.reset(seed=0, options={"scenario": spec})
    clearance = dict.fromkeys(env.possible_agents, math.inf)
    reason = None
    for _ in range(int(math.ceil(spec.time_limit_s * env.config.sim.ctrl_hz)) + 1):
        actions = {}
        for a in env.agents:
            act, _ = team[a].predict(obs[a])
            assert env.action_space(a).contains(act)
            actions[a] = act
        obs, _, _, _, infos = env.step(actions)
        for a, info in infos.items():
            clearance[a] = min(clearance[a], info["min_clearance"])
        reason = hetswarm_marl.termination_reason_name(
            infos[env.possible_agents[0]]["termination_reason"]
        )
        if not env.agents:
            break
    return {"reason": reason, "clearance": clearance, "t": infos["drone_0"]["t"]}


@pytest.fixture(scope="module")
def env():
    e = hetswarm_marl.parallel_env(scenario="paper-static-a")
    yield e
    e.close()


@pytest.mark.parametrize("profile", ["default", "paper"])
@pytest.mark.parametrize("spec", get_suite("paper-static"), ids=lambda s: s.name)
def test_expert_solves_every_static_scenario(env, spec, profile):
    out = _episode(env, spec, profile)
    assert out["reason"] == "goal", out
    assert min(out["clearance"].values()) > 0.15
    assert out["t"] < 45.0  # paper: about 25 s for 8-9 m routes


@pytest.mark.slow
def test_expert_dynamic_sweep_reaches_the_paper_success_rate(env):
    specs = get_suite("paper-dynamic", episodes=30)
    outcomes = [_episode(env, s)["reason"] for s in specs]
    assert sum(r == "goal" for r in outcomes) >= 27, outcomes  # paper: 27/30


@pytest.mark.slow
def test_expert_fails_more_often_when_obstacles_outrun_it(env):
    specs = get_suite("failure")
    goals: dict[float, int] = {}
    for s in specs:
        goals[s.speed_ratio] = goals.get(s.speed_ratio, 0) + (_episode(env, s)["reason"] == "goal")
    ratios = sorted(goals)
    assert goals[ratios[-1]] < goals[ratios[0]], goals
