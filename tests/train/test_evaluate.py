"""train.evaluate reads the env's numeric termination codes as names."""

from __future__ import annotations

from dataclasses import replace

import hetswarm_marl
from agents.expert import make_expert_team
from train.evaluate import evaluate


def test_episodes_report_their_outcome_by_name(open_field):
    short = replace(open_field, time_limit_s=0.25)
    at_start = replace(  # goals just past the tolerance, where the team starts
        open_field,
        name="at-start",
        goal_tolerance_m=0.3,
        drones=(replace(open_field.drones[0], start=(8.65, 0.0)),),
        rovers=(replace(open_field.rovers[0], start=(8.65, -0.5)),),
    )
    env = hetswarm_marl.parallel_env(scenario=open_field)
    team = make_expert_team(env)
    try:
        timed_out, reached = evaluate(env, team, [short, at_start], seed=0)
    finally:
        env.close()
    assert (timed_out.reason, timed_out.success, timed_out.steps) == ("time_limit", False, 12)
    assert (reached.reason, reached.success) == ("goal", True)
    assert 1 < reached.steps < 5 * 48, "0.35 m from their goals, the team arrives in seconds"
