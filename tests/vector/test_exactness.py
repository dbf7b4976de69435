"""Every world of a vector env is bit-identical to ``parallel_env(same args)`` reset with
``seed + i`` under the same actions: observations, rewards, terminations, truncations and
infos, through autoresets."""

from __future__ import annotations

import pytest

TEAMS = [(1, 1), (2, 2)]


@pytest.mark.parametrize("mode", ["velocity", "low_level"])
@pytest.mark.parametrize("team", TEAMS, ids=["1+1", "2+2"])
def test_generated_layouts(compare_rollout, mode, team):
    """Generated dynamic layouts (a new one per reset); short episodes force autoresets."""
    kwargs = {"scenario": "failure", "n_drones": team[0], "n_rovers": team[1]}
    ends = compare_rollout({**kwargs, "action_mode": mode, "max_cycles": 70}, 3, 150)
    assert ends >= 3


@pytest.mark.parametrize("mode", ["velocity", "low_level"])
@pytest.mark.parametrize("team", TEAMS, ids=["1+1", "2+2"])
def test_every_geometry_and_motion(compare_rollout, mixed_scenario, mode, team):
    """Boxes, circles, waypoint loops, obstacles re-posed every substep, a link limit; the
    vehicles head into the obstacles (contacts of every kind end the episodes)."""
    kwargs = {
        "scenario": mixed_scenario,
        "n_drones": team[0],
        "n_rovers": team[1],
        "action_mode": mode,
        "link_break_m": 2.5,
        "sim": {"obstacle_update": "substep"},
        "max_cycles": 100,
    }
    assert compare_rollout(kwargs, 2, 160, seed=11, forward=0.6) >= 2


def test_reward_weights_and_long_episode(compare_rollout):
    """Custom reward weights and a long uninterrupted stretch of one layout."""
    kwargs = {"scenario": "paper-dynamic-dense", "reward": {"time": 0.0, "link": -0.05}}
    compare_rollout(kwargs, 2, 250, seed=5)


@pytest.mark.parametrize("mode", ["velocity", "low_level"])
def test_idle_worlds_hold_still(compare_rollout, mixed_scenario, mode):
    """``step(actions, active=mask)``: the idle worlds do not move and the others go on
    exactly as their single envs (the batched pieces work on row subsets too)."""
    kwargs = {"scenario": mixed_scenario, "n_drones": 2, "n_rovers": 2, "action_mode": mode}
    compare_rollout({**kwargs, "max_cycles": 60}, 4, 150, seed=8, forward=0.5, idle=0.3)
