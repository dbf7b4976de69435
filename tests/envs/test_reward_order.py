"""The default reward ranks outcomes as a user expects: any team success above any collision.

Stated from the reward weights, not from a seed that happens to have both outcomes: the
slowest success the scenarios allow (the whole time limit, the rover at its formation distance
from the leader) must score above the best collision there can be (all the progress made, the
crash on the first step, so no time penalty). Both episodes are scored by the env's own
``rewards`` and ``team_outcome``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hetswarm_marl.config import RewardConfig, SimConfig
from hetswarm_marl.envs.context import StepContext
from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.reward import rewards, team_outcome
from hetswarm_marl.scenarios.suites import get_suite

N_DRONES = 1
FORMATION_M = 0.5  # the expert rover's distance behind its leader


def _ctx(goal_dist: float, hit: str | None = None, at_goal: bool = False) -> StepContext:
    a = 2  # drone_0, rover_0
    return StepContext(
        t=0.0,
        pos=np.zeros((a, 3)),
        vel=np.zeros((a, 3)),
        yaw=np.zeros(a),
        yaw_rate=np.zeros(a),
        near=np.zeros((a, 0, 2)),
        dist=np.zeros((a, 0)),
        obstacle_vel=np.zeros((0, 2)),
        collided_with=[hit, None],
        goal_dist=np.full(a, goal_dist),
        at_goal=np.full(a, at_goal),
        out_of_arena=np.zeros(a, bool),
        min_clearance=np.full(a, np.inf),
        link_length=np.array([np.nan, FORMATION_M]),
    )


def _team_return(contexts: list[StepContext], start_dist: float, cfg: RewardConfig) -> float:
    total, prev = 0.0, np.full(2, start_dist)
    for ctx in contexts:
        total += float(rewards(ctx, prev, team_outcome(ctx, None), N_DRONES, cfg).sum())
        prev = ctx.goal_dist
    return total


def slowest_success(route_m: float, steps: int, tol: float, cfg: RewardConfig) -> float:
    dists = np.linspace(route_m, 0.0, steps + 1)[1:]
    ctxs = [_ctx(d, at_goal=(k == steps - 1)) for k, d in enumerate(dists)]
    assert team_outcome(ctxs[-1], None) == "goal" and team_outcome(ctxs[-2], None) is None
    return _team_return(ctxs, route_m + tol, cfg)


def best_collision(route_m: float, tol: float, cfg: RewardConfig) -> float:
    ctx = _ctx(0.0, hit="tall")
    assert team_outcome(ctx, None) == "collision"
    return _team_return([ctx], route_m + tol, cfg)


def _longest_time_limit_s() -> float:
    specs = [load_builtin(n) for n in builtin_names()]
    for suite in ("paper-dynamic", "failure"):
        specs += get_suite(suite, 3, seed=0)
    return max(s.time_limit_s for s in specs)


@pytest.mark.parametrize("route_m", [3.0, 9.0, 20.0])
def test_the_slowest_success_scores_above_the_best_collision(route_m):
    cfg, steps = RewardConfig(), math.ceil(_longest_time_limit_s() * SimConfig().ctrl_hz)
    tol = 0.3
    assert slowest_success(route_m, steps, tol, cfg) > best_collision(route_m, tol, cfg)


def test_the_check_catches_weights_that_rank_a_slow_success_below_a_crash():
    """The weights of an earlier version (-0.01 per step, -0.05 per m of link) did."""
    old = RewardConfig(time=-0.01, link=-0.05, link_slack_m=0.0)
    steps = math.ceil(_longest_time_limit_s() * SimConfig().ctrl_hz)
    assert slowest_success(9.0, steps, 0.3, old) < best_collision(9.0, 0.3, old)
