"""The default reward ranks outcomes as a user expects: the team's successes above collisions."""

from __future__ import annotations

import hetswarm_marl
from agents.expert import make_expert_team
from hetswarm_marl.scenarios.suites import get_suite


def _team_return(env, team, spec, seed):
    obs, _ = env.reset(seed=seed, options={"scenario": spec})
    for p in team.values():
        p.reset()
    total, infos = 0.0, {}
    while env.agents:
        obs, rewards, _, _, infos = env.step({a: team[a].predict(obs[a])[0] for a in env.agents})
        total += sum(rewards.values())
    return next(iter(infos.values()))["termination_reason"], total


def test_expert_successes_score_above_its_collisions():
    env = hetswarm_marl.parallel_env(scenario="failure")
    team = make_expert_team(env)
    specs = get_suite("failure", 10, seed=1000)  # mixed outcomes for the expert
    outcomes = [_team_return(env, team, s, 1000 + i) for i, s in enumerate(specs)]
    env.close()
    wins = [r for reason, r in outcomes if reason == "goal"]
    crashes = [r for reason, r in outcomes if reason == "collision"]
    assert wins and crashes, outcomes
    assert min(wins) > max(crashes), outcomes
