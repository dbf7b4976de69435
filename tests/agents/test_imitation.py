"""Behaviour cloning, DAgger and the frame stack on SB3's own policy classes (tiny budgets)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

import hetswarm_marl
from agents.expert import make_expert_team
from agents.imitation.bc import (
    BCConfig,
    action_mse,
    behaviour_clone,
    make_model,
    observation_stats,
    predict_actions,
)
from agents.imitation.dagger import DAggerConfig, dagger, relabelled_rollout
from agents.imitation.data import Demonstrations
from agents.imitation.history import (
    FrameHistory,
    HistoryObservation,
    stack_episode,
    stacked_space,
)
from hetswarm_marl.scenarios.suites import get_suite
from hetswarm_marl.wrappers import ActionRepeat, SingleAgentEnv

PPO_KWARGS = {"policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0}}


pytestmark = pytest.mark.usefixtures("one_thread")


def make_view(learner: str, time_limit_s: float = 2.0) -> tuple[SingleAgentEnv, object]:
    """A short-episode smoke view of ``learner`` (partners: the expert) and its expert."""
    env = hetswarm_marl.parallel_env(scenario="failure")
    team = make_expert_team(env)
    specs = [dataclasses.replace(s, time_limit_s=time_limit_s) for s in get_suite("smoke", 4)]
    partners = {a: p for a, p in team.items() if a != learner}

    def sampler(rng):
        return specs[int(rng.integers(len(specs)))]

    return SingleAgentEnv(env, learner, partners, "team", sampler), team[learner]


def expert_episode(view, expert, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(T+1 raw observations, T expert actions) of one expert-driven episode."""
    obs, _ = view.reset(seed=seed)
    expert.reset()
    observations, actions = [obs], []
    for _ in range(10_000):
        action = expert.predict(obs)[0]
        obs, _, terminated, truncated, _ = view.step(action)
        observations.append(obs)
        actions.append(action)
        if terminated or truncated:
            break
    return np.stack(observations), np.stack(actions)


@pytest.fixture(scope="module")
def rover_demos() -> tuple[Demonstrations, object]:
    """A few hundred rover expert pairs (4 episodes of 2 s), 2-frame history; and the view."""
    view, expert = make_view("rover_0")
    parts = []
    for seed in range(4):
        obs, actions = expert_episode(view, expert, seed)
        parts.append(Demonstrations(stack_episode(obs[:-1], 2), actions))
    demos = parts[0]
    for p in parts[1:]:
        demos = demos.concat(p)
    yield demos, view
    view.close()


def _clone_model(view, history: int, algo: str = "ppo", seed: int = 0):
    hyper = PPO_KWARGS if algo == "ppo" else {"policy_kwargs": {"net_arch": [64, 64]}}
    space = stacked_space(view.observation_space, history)
    return make_model(algo, space, view.action_space, hyper, seed)


# --- the frame stack ------------------------------------------------------------------------


class CountingEnv(gym.Env):
    """Observation ``[t, -t]`` after ``t`` steps; ends after ``length`` steps (9)."""

    observation_space = gym.spaces.Box(-100.0, 100.0, (2,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, length: int = 9):
        self.length = length

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        self.t += 1
        return self._obs(), 0.0, self.t >= self.length, False, {}

    def _obs(self):
        return np.array([self.t, -self.t], np.float32)


def test_history_wrapper_matches_gymnasium_frame_stack():
    ours = HistoryObservation(CountingEnv(), 3)
    theirs = gym.wrappers.FlattenObservation(
        gym.wrappers.FrameStackObservation(CountingEnv(), 3, padding_type="reset")
    )
    assert ours.observation_space.shape == theirs.observation_space.shape == (6,)
    for _ in range(2):  # a second episode starts from a fresh stack
        a, _ = ours.reset()
        b, _ = theirs.reset()
        np.testing.assert_array_equal(a, b)
        for _ in range(5):
            a = ours.step(np.zeros(1))[0]
            b = theirs.step(np.zeros(1))[0]
            np.testing.assert_array_equal(a, b)


def test_wrapper_above_action_repeat_stacks_like_the_loader():
    """The env wrapper above ActionRepeat(2), and the loader with stride 2 on raw frames,
    give the same stacks at the learner's decisions."""
    env = HistoryObservation(ActionRepeat(CountingEnv(), 2), 3)
    raw = np.array([[t, -t] for t in range(10)], np.float32)
    offline = stack_episode(raw, 3, stride=2)
    obs, _ = env.reset()
    for t in (0, 2, 4, 6, 8):
        np.testing.assert_array_equal(obs, offline[t])
        obs = env.step(np.zeros(1))[0]
    history = FrameHistory(3)
    online = [history.push(raw[t]) for t in (0, 2, 4)]
    np.testing.assert_array_equal(online, offline[[0, 2, 4]])


@pytest.mark.parametrize("k,stride", [(1, 1), (1, 3), (2, 1), (3, 4), (4, 2), (5, 7)])
def test_the_pushed_history_is_the_loaders_stack_of_the_decisions(k, stride):
    """``FrameHistory(k, stride)`` pushed one decision observation at a time gives the rows
    of ``stack_episode(decisions, k, stride)``, across two episodes (a reset forgets)."""
    rng = np.random.default_rng([k, stride])
    history = FrameHistory(k, stride)
    assert history.size == (k - 1) * stride + 1
    for length in (40, 3):  # the second episode is shorter than the stack's span
        decisions = rng.normal(size=(length, 5)).astype(np.float32)
        history.reset()
        online = np.stack([history.push(o) for o in decisions])
        np.testing.assert_array_equal(online, stack_episode(decisions, k, stride))


def test_a_strided_history_holds_frames_stride_decisions_apart():
    """Stride 3, 3 frames: decision 7 sees decisions 1, 4, 7 (oldest first); decision 4 sees
    0 (decision -2, clamped to the episode start), 1, 4; decision 0 sees 0 in every slot."""
    history = FrameHistory(3, 3)
    seen = [history.push(np.array([t, -t], np.float32)) for t in range(8)]
    np.testing.assert_array_equal(seen[0], [0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(seen[4], [0, 0, 1, -1, 4, -4])
    np.testing.assert_array_equal(seen[7], [1, -1, 4, -4, 7, -7])


def test_strided_wrapper_above_action_repeat_stacks_like_the_loader():
    """History 3 with stride 4 above ActionRepeat(2): frames 8 env steps apart, the loader's
    ``stack_episode(raw, 3, stride=2 * 4)`` at the learner's decisions, over two episodes."""
    env = HistoryObservation(ActionRepeat(CountingEnv(40), 2), 3, stride=4)
    assert env.observation_space.shape == (6,)
    raw = np.array([[t, -t] for t in range(41)], np.float32)
    offline = stack_episode(raw, 3, stride=8)
    for _ in range(2):
        obs, _ = env.reset()
        for t in range(0, 40, 2):
            np.testing.assert_array_equal(obs, offline[t])
            obs = env.step(np.zeros(1))[0]
    np.testing.assert_array_equal(offline[20], [4, -4, 12, -12, 20, -20])


@pytest.mark.parametrize("k", [0, -1, 1.5, True])
def test_a_bad_history_length_is_refused(k):
    with pytest.raises(ValueError, match="history"):
        FrameHistory(k)


@pytest.mark.parametrize("stride", [0, -2, 2.0, "2", True])
def test_a_bad_history_stride_is_refused(stride):
    with pytest.raises(ValueError, match="history_stride"):
        FrameHistory(3, stride)
    with pytest.raises(ValueError, match="history_stride"):
        HistoryObservation(CountingEnv(), 3, stride)


# --- behaviour cloning ----------------------------------------------------------------------


def test_bc_fits_the_experts_actions(rover_demos):
    """A few hundred expert pairs: the clone's action error falls by over 100x and every
    action lies within 0.1 of the expert's on the training observations."""
    demos, view = rover_demos
    assert 300 <= len(demos) <= 1000
    model = _clone_model(view, 2)
    stats, _ = observation_stats(demos.observations)
    obs = stats.normalize_obs(demos.observations)
    before = action_mse(model.policy, obs, demos.actions)
    losses = behaviour_clone(model.policy, obs, demos.actions, BCConfig(epochs=50, batch_size=64))
    after = action_mse(model.policy, obs, demos.actions)
    assert losses[-1] < losses[0]
    assert after < before / 100, (before, after)
    error = np.abs(predict_actions(model.policy, obs) - demos.actions)
    assert error.max() < 0.1, error.max()


def test_nll_loss_learns_the_mean_and_narrows_the_distribution(rover_demos):
    demos, view = rover_demos
    model = _clone_model(view, 2)
    stats, _ = observation_stats(demos.observations)
    obs = stats.normalize_obs(demos.observations)
    before = action_mse(model.policy, obs, demos.actions)
    log_std = model.policy.log_std.detach().clone()
    behaviour_clone(model.policy, obs, demos.actions, BCConfig(epochs=20, loss="nll"))
    assert action_mse(model.policy, obs, demos.actions) < before / 10
    assert torch.all(model.policy.log_std < log_std)


def test_sac_actor_clones_too(rover_demos):
    demos, view = rover_demos
    model = _clone_model(view, 2, algo="sac")
    stats, _ = observation_stats(demos.observations)
    obs = stats.normalize_obs(demos.observations)
    before = action_mse(model.policy, obs, demos.actions)
    behaviour_clone(model.policy, obs, demos.actions, BCConfig(epochs=20, batch_size=64))
    assert action_mse(model.policy, obs, demos.actions) < before / 10


def test_bc_is_deterministic_for_a_seed(rover_demos):
    demos, view = rover_demos
    stats, _ = observation_stats(demos.observations)
    obs = stats.normalize_obs(demos.observations)
    weights = []
    for seed in (3, 3, 4):
        model = _clone_model(view, 2)
        behaviour_clone(model.policy, obs, demos.actions, BCConfig(epochs=2, seed=seed))
        weights.append(torch.cat([p.detach().flatten() for p in model.policy.parameters()]))
    assert torch.equal(weights[0], weights[1])
    assert not torch.equal(weights[0], weights[2])


def test_bc_refuses_pairs_that_do_not_fit_the_policy(rover_demos):
    demos, view = rover_demos
    model = _clone_model(view, 3)  # a 3-frame policy, 2-frame data
    with pytest.raises(ValueError, match="do not fit"):
        behaviour_clone(model.policy, demos.observations, demos.actions, BCConfig(epochs=1))
    with pytest.raises(ValueError, match="bc.loss"):
        BCConfig(loss="l1")


# --- DAgger ---------------------------------------------------------------------------------


def test_rollout_with_beta_one_is_the_experts_episode():
    """With beta 1 the learner is still asked at every decision (a recurrent learner's state
    must follow the episode) but never drives: the episode is the expert's."""
    view, expert = make_view("drone_0")
    obs, actions = expert_episode(view, expert, seed=2)
    rng = np.random.default_rng(0)
    asked = []

    def ignored(stacked):
        asked.append(stacked)
        return np.full(3, 0.9, np.float32)

    ro = relabelled_rollout(view, expert, ignored, 1, 1, 1.0, rng, seed=2)
    view.close()
    np.testing.assert_array_equal(ro.pairs.observations, obs[:-1])
    np.testing.assert_array_equal(ro.pairs.actions, actions)
    assert ro.expert_decisions == len(actions) == ro.env_steps == len(asked)
    assert ro.pairs.starts.tolist() == [True] + [False] * (len(actions) - 1)


class RecordingView(gym.Wrapper):
    """Keeps every raw observation the wrapped view returns."""

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.seen = [obs]
        return obs, info

    def step(self, action):
        out = self.env.step(action)
        self.seen.append(out[0])
        return out


def test_labels_come_from_an_expert_that_follows_the_learners_trajectory():
    """The learner drives (beta 0, a fixed turn held 3 steps): each label is what a fresh
    expert says when it is fed every observation of that path in order, between decisions
    too (its state followed the path the learner drove)."""
    view, expert = make_view("rover_0")
    expert_obs, _ = expert_episode(view, expert, seed=1)
    recording = RecordingView(view)
    turn = np.array([0.3, 0.8], np.float32)
    rng = np.random.default_rng(0)
    ro = relabelled_rollout(recording, expert, lambda s: turn, 1, 3, 0.0, rng, seed=1)
    view.close()
    assert ro.expert_decisions == 0
    path = np.stack(recording.seen[:-1])
    n = min(len(path), len(expert_obs))
    assert not np.allclose(path[:n], expert_obs[:n])  # the learner went its own way
    np.testing.assert_array_equal(ro.pairs.observations, path[::3])
    fresh = make_expert_team(hetswarm_marl.parallel_env(scenario="failure"))["rover_0"]
    fresh.reset()
    relabels = np.stack([fresh.predict(o)[0] for o in path])
    np.testing.assert_array_equal(relabels[::3], ro.pairs.actions)


def test_rollout_decides_every_repeat_steps_on_stacked_frames():
    view, expert = make_view("rover_0")
    rng = np.random.default_rng(0)
    decided = []

    def learner(stacked):
        decided.append(stacked)
        return np.zeros(2, np.float32)

    ro = relabelled_rollout(view, expert, learner, 3, 4, 0.0, rng, seed=0)
    view.close()
    assert len(ro.pairs) == len(decided) == -(-ro.env_steps // 4)
    assert ro.pairs.observations.shape[1] == 3 * view.observation_space.shape[0]
    np.testing.assert_array_equal(np.stack(decided), ro.pairs.observations)


def test_rollout_stacks_decisions_a_history_stride_apart_like_the_loader():
    """Repeat 2, history 3, stride 3: each decision's stack is the loader's row of the raw path
    driven (frames 6 env steps apart), and what the learner was shown."""
    view, expert = make_view("rover_0")
    recording = RecordingView(view)
    rng = np.random.default_rng(0)
    decided = []

    def learner(stacked):
        decided.append(stacked)
        return np.array([0.2, -0.5], np.float32)

    ro = relabelled_rollout(recording, expert, learner, 3, 2, 0.0, rng, seed=0, history_stride=3)
    view.close()
    path = np.stack(recording.seen[: ro.env_steps])
    assert len(ro.pairs) > 10
    np.testing.assert_array_equal(ro.pairs.observations, stack_episode(path, 3, 6)[::2])
    np.testing.assert_array_equal(np.stack(decided), ro.pairs.observations)


def test_one_dagger_round_aggregates_relabelled_data_and_retrains(rover_demos):
    demos, view = rover_demos
    model = _clone_model(view, 2)
    stats, _ = observation_stats(demos.observations)
    bc = BCConfig(epochs=3, batch_size=64)
    behaviour_clone(model.policy, stats.normalize_obs(demos.observations), demos.actions, bc)
    before = [p.detach().clone() for p in model.policy.parameters()]
    _, expert = make_view("rover_0")
    seen = []
    cfg = DAggerConfig(rounds=1, episodes_per_round=1, beta=0.5, seed=50)
    data, records = dagger(
        model.policy,
        stats,
        demos,
        view,
        expert,
        cfg,
        bc,
        2,
        2,
        on_round=lambda r, rec: seen.append(r),
    )
    assert seen == [1] and len(records) == 1
    rec = records[0]
    assert rec["relabelled"] > 0
    assert len(data) == rec["aggregated"] == len(demos) + rec["relabelled"]
    np.testing.assert_array_equal(data.observations[: len(demos)], demos.observations)
    after = list(model.policy.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    assert rec["mse_visited_after"] < rec["mse_visited_before"]


@pytest.mark.parametrize(
    "kwargs,message",
    [({"beta": 1.5}, "dagger.beta"), ({"rounds": -1}, "dagger.rounds"), ({"seed": -2}, "seed")],
)
def test_bad_dagger_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DAggerConfig(**kwargs)
