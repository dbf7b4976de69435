"""SingleAgentEnv: one learner, partners driven by policies; passes Gymnasium and SB3 checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hetswarm_marl
from agents.base import ZeroPolicy
from agents.expert import make_expert_team
from hetswarm_marl.wrappers import ActionRepeat, SingleAgentEnv


def _env():
    return hetswarm_marl.parallel_env(scenario="dynamic")


def _zero_partners(env, learner):
    return {
        a: ZeroPolicy(env.action_space(a).shape[0]) for a in env.possible_agents if a != learner
    }


@pytest.mark.parametrize("learner", ["drone_0", "rover_0"])
def test_passes_gymnasium_check_with_expert_partner(learner):
    """Includes gymnasium's step-determinism check: reset(seed) must forget the contact state
    of the previous episode (it once did not, for the rover)."""
    env = _env()
    team = make_expert_team(env)
    view = SingleAgentEnv(env, learner, {a: p for a, p in team.items() if a != learner})
    assert view.observation_space is env.observation_space(learner)
    assert view.action_space is env.action_space(learner)
    gym_check_env(view, skip_render_check=True)
    view.close()


@pytest.mark.parametrize("learner", ["drone_0", "rover_0"])
def test_passes_sb3_check_with_expert_partner(learner):
    env = _env()
    team = make_expert_team(env)
    view = SingleAgentEnv(env, learner, {a: p for a, p in team.items() if a != learner})
    sb3_check_env(view, warn=True)
    view.close()


def test_unknown_learner_lists_valid_agents():
    env = _env()
    with pytest.raises(ValueError, match=r"unknown learner 'drone_7'.*drone_0.*rover_0"):
        SingleAgentEnv(env, "drone_7", {})


def test_partners_must_cover_the_other_agents():
    env = _env()
    with pytest.raises(ValueError, match=r"missing \['rover_0'\]"):
        SingleAgentEnv(env, "drone_0", {})
    with pytest.raises(ValueError, match="unknown reward mode"):
        SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"), reward="mine")


def test_team_reward_is_the_sum_and_episode_end_reports_success():
    env = _env()
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"), reward="team")
    view.reset(seed=3)
    _, r, term, trunc, info = view.step(np.array([1.0, 0.0, 0.0], np.float32))
    assert r == pytest.approx(sum(info["team_rewards"].values()))
    assert not (term or trunc) and "is_success" not in info
    view.close()


def test_partner_sees_its_own_raw_observation():
    env = _env()
    seen = []

    class Spy(ZeroPolicy):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            seen.append(np.array(observation))
            return super().predict(observation)

    view = SingleAgentEnv(env, "drone_0", {"rover_0": Spy(2)})
    view.reset(seed=1)
    first = env._observations()["rover_0"]
    view.step(np.zeros(3, np.float32))
    np.testing.assert_array_equal(seen[0], first)
    view.close()


def test_action_repeat_sums_rewards_and_counts_steps():
    env = _env()
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"))
    rep = ActionRepeat(view, 3)
    rep.reset(seed=0)
    _, r, _, _, info = rep.step(np.array([0.5, 0.0, 0.0], np.float32))
    assert info["env_steps"] == 3 and env.steps == 3
    assert np.isfinite(r)
    with pytest.raises(ValueError, match="integer >= 1"):
        ActionRepeat(view, 0)
    rep.close()


def test_episode_ends_with_is_success_flag():
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"))
    view.reset(seed=0)
    view.env.reset(seed=0)  # the partners' reset already happened; shorten the episode:
    view.env._max_steps = 5
    view._obs = view.env._observations()
    done, info = False, {}
    for _ in range(10):
        _, _, term, trunc, info = view.step(np.zeros(3, np.float32))
        if term or trunc:
            done = True
            break
    assert done and info["is_success"] is False
    assert hetswarm_marl.termination_reason_name(info["termination_reason"]) == "time_limit"
    view.close()


def test_team_at_its_goals_ends_with_is_success_true(open_field):
    """``is_success`` decodes the env's numeric ``termination_reason``."""
    env = hetswarm_marl.parallel_env(scenario=replace(open_field, goal_tolerance_m=0.5))
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"))
    view.reset(seed=0)
    env._goals[:, :2] = [[1.0, 0.0], [1.0, -0.5]]  # the starts: every agent is at its goal
    _, _, terminated, truncated, info = view.step(np.zeros(3, np.float32))
    assert terminated and not truncated
    assert info["is_success"] is True
    assert hetswarm_marl.termination_reason_name(info["termination_reason"]) == "goal"
    view.close()


def test_partners_are_a_mapping_of_policies():
    env = _env()
    with pytest.raises(TypeError, match="partners must be a mapping.*got list"):
        SingleAgentEnv(env, "drone_0", ["rover_0"])
    with pytest.raises(TypeError, match=r"partner of 'rover_0' \(int\) has no callable predict"):
        SingleAgentEnv(env, "drone_0", {"rover_0": 3})


def test_bad_reset_options_and_learner_actions_are_named(open_field):
    env = hetswarm_marl.parallel_env(scenario=open_field)
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"))
    with pytest.raises(ValueError, match="reset\\(\\) argument options: expected a dict"):
        view.reset(seed=0, options=[("scenario", "static")])
    first, _ = view.reset(seed=np.int64(3))  # a numpy seed, as the env takes it
    assert np.array_equal(first, env.reset(seed=3)[0]["drone_0"])
    view.reset(seed=0)
    for bad in (np.array(["1", "0", "0"]), np.zeros(3, complex)):
        with pytest.raises(ValueError, match="action of 'drone_0' is not numeric"):
            view.step(bad)
    view.step([1, 0, 0])
    view.close()


@pytest.mark.parametrize("repeat", [True, "2", None, float("nan"), float("inf"), 0, 1.5])
def test_action_repeat_must_be_a_whole_number(repeat):
    env = _env()
    view = SingleAgentEnv(env, "drone_0", _zero_partners(env, "drone_0"))
    with pytest.raises(ValueError, match=f"action repeat must be an integer >= 1, got {repeat!r}"):
        ActionRepeat(view, repeat)
    assert ActionRepeat(view, np.int64(2)).repeat == ActionRepeat(view, 2.0).repeat == 2
