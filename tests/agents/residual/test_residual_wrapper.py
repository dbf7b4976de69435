"""ResidualActionWrapper: clip(base + scale * delta); a zero residual is the base, exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hetswarm_marl
from agents.base import ZeroPolicy
from agents.expert import make_expert_team
from agents.residual import ResidualActionWrapper, ResidualPolicy, ResidualVecAdapter, compose
from agents.residual.compose import MAX_SCALE
from hetswarm_marl.wrappers import SingleAgentEnv


class ConstantPolicy(ZeroPolicy):
    """A fixed action, counting its calls (a stand-in for a base policy)."""

    def __init__(self, action):
        super().__init__(len(action))
        self._zero = np.asarray(action, np.float32)
        self.calls = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return super().predict(observation)


def _view(learner="drone_0", partner=None):
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    partners = {
        a: partner or ZeroPolicy(env.action_space(a).shape[0])
        for a in env.possible_agents
        if a != learner
    }
    return SingleAgentEnv(env, learner, partners)


def test_compose_clips_into_the_action_box():
    out = compose(np.array([0.9, -0.9, 0.0]), np.array([1.0, -1.0, 0.5]), 0.5)
    np.testing.assert_array_equal(out, np.array([1.0, -1.0, 0.25], np.float32))
    assert out.dtype == np.float32


@pytest.mark.parametrize("include", [False, True])
def test_residual_view_passes_gymnasium_and_sb3_checks(include):
    view = ResidualActionWrapper(_view(), ConstantPolicy([0.3, 0.0, 0.0]), 0.5, include)
    n = view.env.observation_space.shape[0]
    assert view.observation_space.shape == (n + 3 * include,)
    gym_check_env(view, skip_render_check=True)
    sb3_check_env(view, warn=True)
    view.close()


def test_base_action_is_in_the_observation_and_executed_action_composed():
    base = ConstantPolicy([0.3, -0.2, 0.0])
    view = ResidualActionWrapper(_view(), base, 0.5, include_base_action=True)
    obs, _ = view.reset(seed=0)
    np.testing.assert_allclose(obs[-3:], [0.3, -0.2, 0.0], atol=1e-7)
    _, _, _, _, info = view.step(np.array([1.0, 1.0, 0.0], np.float32))
    np.testing.assert_allclose(info["executed_action"], [0.8, 0.3, 0.0], atol=1e-7)
    assert base.calls == 2  # once per observation: reset and the step


def test_bad_scale_is_rejected():
    with pytest.raises(ValueError, match="scale must be > 0"):
        ResidualActionWrapper(_view(), ConstantPolicy([0, 0, 0]), 0.0)


@pytest.mark.parametrize("scale", [1e300, math.inf, math.nan, -0.5, "0.5", True])
def test_a_scale_that_is_no_float32_number_is_rejected_everywhere(scale):
    """1e300 is inf in float32: a zero correction then composed to inf * 0 = NaN."""
    zero = ConstantPolicy([0, 0, 0])
    with pytest.raises(ValueError, match="residual scale must be > 0 and at most"):
        ResidualActionWrapper(_view(), zero, scale)
    with pytest.raises(ValueError, match="residual scale must be > 0 and at most"):
        ResidualPolicy(zero, zero, scale)
    space = spaces.Box(-1.0, 1.0, (3,), np.float32)
    with pytest.raises(ValueError, match="residual scale must be > 0 and at most"):
        ResidualVecAdapter(zero, 2, space, space, scale)


def test_the_largest_scale_composes_finite_actions():
    base = np.array([0.2, -0.3, 0.0], np.float32)
    policy = ResidualPolicy(ConstantPolicy(base), ConstantPolicy([0, 0, 0]), MAX_SCALE)
    np.testing.assert_array_equal(policy.predict(np.zeros(4, np.float32))[0], base)


def _expert_rollout(seed: int, n: int):
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    team = make_expert_team(env)
    obs, _ = env.reset(seed=seed)
    actions, observations = [], []
    for _ in range(n):
        act = {a: team[a].predict(obs[a])[0] for a in env.agents}
        actions.append(act["drone_0"])
        obs, *_ = env.step(act)
        observations.append(obs["drone_0"])
        if not env.agents:
            break
    env.close()
    return actions, observations


@pytest.mark.parametrize("learner", ["drone_0", "rover_0"])
def test_zero_residual_reproduces_the_expert_exactly(learner):
    seed, n = 7, 150
    ref_actions, ref_obs = _expert_rollout(seed, n)
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    team = make_expert_team(env)
    partners = {a: p for a, p in team.items() if a != learner}
    view = ResidualActionWrapper(SingleAgentEnv(env, learner, partners), team[learner], 0.5)
    view.reset(seed=seed)
    zero = np.zeros(view.action_space.shape, np.float32)
    for t in range(len(ref_actions)):
        _, _, term, trunc, info = view.step(zero)
        drone_obs = env._observations()["drone_0"]
        np.testing.assert_array_equal(drone_obs, ref_obs[t])
        if learner == "drone_0":
            np.testing.assert_array_equal(info["executed_action"], ref_actions[t])
        if term or trunc:
            break
    view.close()


def test_base_sees_the_raw_observation_below_normalisation():
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    seen = []

    class Spy(ConstantPolicy):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            seen.append(np.array(observation))
            return super().predict(observation)

    inner = _view()
    venv = VecNormalize(
        DummyVecEnv([lambda: ResidualActionWrapper(inner, Spy([0, 0, 0]), 0.5, True)])
    )
    venv.seed(0)
    normalized = venv.reset()
    raw = inner.env._observations()["drone_0"]
    np.testing.assert_array_equal(seen[-1], raw)
    assert not np.allclose(normalized[0][:-3], raw)
    venv.close()


@pytest.mark.parametrize("repeat", [float("nan"), float("inf"), True, "2", 0])
def test_a_residual_policy_refuses_a_repeat_that_is_no_whole_number(repeat):
    """nan raised a raw ValueError from int(), inf an OverflowError, naming nothing."""
    with pytest.raises(ValueError, match="repeat must be an integer >= 1"):
        ResidualPolicy(ZeroPolicy(2), ZeroPolicy(2), 0.5, repeat=repeat)
