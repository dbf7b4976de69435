"""train.evaluate reads the env's numeric termination codes as names."""

from __future__ import annotations

from dataclasses import replace

import hetswarm_marl
from agents.base import ZeroPolicy
from train.evaluate import evaluate


def test_episodes_report_their_outcome_by_name(open_field):
    short = replace(open_field, time_limit_s=0.25)
    at_start = replace(  # goals at the starts: the team is at its goals after one step
        open_field,
        name="at-start",
        drones=(replace(open_field.drones[0], goal=open_field.drones[0].start),),
        rovers=(replace(open_field.rovers[0], goal=open_field.rovers[0].start),),
    )
    env = hetswarm_marl.parallel_env(scenario=open_field)
    team = {"drone_0": ZeroPolicy(3), "rover_0": ZeroPolicy(2)}
    try:
        timed_out, reached = evaluate(env, team, [short, at_start], seed=0)
    finally:
        env.close()
    assert (timed_out.reason, timed_out.success, timed_out.steps) == ("time_limit", False, 12)
    assert (reached.reason, reached.success, reached.steps) == ("goal", True, 1)
