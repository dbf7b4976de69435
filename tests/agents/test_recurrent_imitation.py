"""Recurrent learners (sb3-contrib's RecurrentPPO): cloning on sequences, the deployed policy's
state, pickle-free loading, DAgger's sequences."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.imitation.bc import BCConfig, action_mse, behaviour_clone, make_model
from agents.imitation.dagger import PolicyActor
from agents.imitation.data import Demonstrations, episode_pairs
from agents.imitation.sequences import sequence_actions, window_states, windows
from agents.sb3 import SB3Policy, build_network, check_shapes, network_shape, policy_kwargs

pytest.importorskip("sb3_contrib")

OBS = gym.spaces.Box(-10.0, 10.0, (3,), np.float32)
ACT = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
HYPER = {"policy_kwargs": {"net_arch": [32], "lstm_hidden_size": 16}, "n_steps": 64}


pytestmark = pytest.mark.usefixtures("one_thread")


def cue_episodes(n: int, length: int, seed: int) -> Demonstrations:
    """Episodes whose action is, at every step, the sign shown in the first observation only
    (then zeros): a policy without memory cannot do better than 0 (MSE 1)."""
    rng = np.random.default_rng(seed)
    obs, act, starts = [], [], []
    for _ in range(n):
        sign = rng.choice([-1.0, 1.0])
        o = np.zeros((length, 3), np.float32)
        o[0, 0] = sign
        o[:, 2] = rng.normal(size=length)  # noise, no information
        obs.append(o)
        act.append(np.full((length, 1), 0.8 * sign, np.float32))
        s = np.zeros(length, bool)
        s[0] = True
        starts.append(s)
    return Demonstrations(np.concatenate(obs), np.concatenate(act), np.concatenate(starts))


def recurrent_policy(seed: int = 0):
    return make_model("recurrent_ppo", OBS, ACT, HYPER, seed).policy


def test_windows_cut_every_sequence_without_crossing_a_start():
    cut = windows([(0, 5), (5, 12)], 3)
    assert cut.tolist() == [[0, 3], [3, 2], [5, 3], [8, 3], [11, 1]]


def test_the_lstm_learns_a_cue_it_must_carry_across_training_windows():
    """Episodes of 40 decisions in windows of 8: the cue is in the first window only, and
    the clone acts on it over the whole episode (a policy without memory: MSE 0.64)."""
    train, test = cue_episodes(24, 40, 0), cue_episodes(8, 40, 1)
    policy = recurrent_policy()
    cfg = BCConfig(epochs=60, batch_size=64, learning_rate=3e-3, seq_len=8, seed=0)
    before = action_mse(policy, test.observations, test.actions, test.starts)
    losses = behaviour_clone(policy, train.observations, train.actions, cfg, train.starts)
    after = action_mse(policy, test.observations, test.actions, test.starts)
    late = np.arange(len(test)) % 40 >= 8  # the steps after the first window
    pred = sequence_actions(policy, test.observations, test.starts)
    late_mse = float(np.mean((np.clip(pred, -1, 1) - test.actions)[late] ** 2))
    assert losses[-1] < losses[0]
    assert after < 0.05 < before
    assert late_mse < 0.05  # 0.64 for a policy that forgot the cue


def test_a_window_starts_from_the_state_the_lstm_reaches_there():
    """The stored state of each window is the actor LSTM's state after the decisions of its
    sequence before it (from zero at the sequence's start), not a fresh zero state."""
    data = cue_episodes(2, 20, 5)
    policy = recurrent_policy(3)
    obs = torch.as_tensor(data.observations)
    h, c = window_states(policy, obs, [(0, 20), (20, 40)], 8)
    assert h.shape == (1, 6, 16)  # windows 0-8, 8-16, 16-20, then the same in episode 2
    with torch.no_grad():
        zero = torch.zeros(1, 1, 16)
        _, (h16, c16) = policy.lstm_actor(obs[20:36].unsqueeze(1), (zero, zero))
    torch.testing.assert_close(h[:, 5], h16[:, 0])
    torch.testing.assert_close(c[:, 5], c16[:, 0])
    assert torch.count_nonzero(h[:, 3]) == 0  # episode 2 starts from zero


def test_bc_refuses_a_recurrent_policy_without_sequences():
    data = cue_episodes(2, 10, 0)
    with pytest.raises(ValueError, match="episode starts"):
        behaviour_clone(recurrent_policy(), data.observations, data.actions, BCConfig(epochs=1))


def test_the_deployed_policy_carries_its_state_and_resets_it():
    """``SB3Policy`` step by step takes the actions of the whole-sequence pass, and after
    ``reset`` the same observations give the same actions again."""
    data = cue_episodes(1, 12, 3)
    policy = recurrent_policy(1)
    deployed = SB3Policy(policy)
    expected = np.clip(sequence_actions(policy, data.observations, data.starts), -1, 1)
    for _ in range(2):
        got = np.stack([deployed.predict(o)[0] for o in data.observations])
        np.testing.assert_allclose(got, expected, atol=1e-5)
        deployed.reset()
    actor = PolicyActor(policy, _IdentityStats())
    got = np.stack([actor(o) for o in data.observations])
    np.testing.assert_allclose(got, expected, atol=1e-5)


class _IdentityStats:
    def normalize_obs(self, obs):
        return obs


def test_weights_rebuild_without_pickle_and_a_wrong_lstm_size_is_named(tmp_path):
    policy = recurrent_policy(2)
    state = policy.state_dict()
    shape = network_shape("recurrent_ppo", state)
    assert shape["obs_dim"] == 3 and shape["lstm"]["lstm_hidden_size"] == 16
    cfg = {"hyper": dict(HYPER)}
    kwargs = policy_kwargs(cfg, "recurrent_ppo", shape, tmp_path / "config.yaml")
    rebuilt = build_network("recurrent_ppo", state, OBS, ACT, kwargs, tmp_path)
    data = cue_episodes(1, 10, 4)
    np.testing.assert_array_equal(
        sequence_actions(rebuilt, data.observations, data.starts),
        sequence_actions(policy, data.observations, data.starts),
    )
    wrong = {"hyper": {"policy_kwargs": {"net_arch": [32], "lstm_hidden_size": 8}}}
    with pytest.raises(ValueError, match="lstm_hidden_size"):
        policy_kwargs(wrong, "recurrent_ppo", shape, tmp_path / "config.yaml")


class _Episode:
    def __init__(self, n: int):
        self.id = 0
        self.observations = np.arange(3 * (n + 1), dtype=np.float32).reshape(n + 1, 3)
        self.actions = np.arange(n, dtype=np.float32).reshape(n, 1)


def test_an_episode_under_an_action_repeat_is_one_sequence_per_phase():
    pairs = episode_pairs(_Episode(7), history=1, stride=2, repeat=2)
    assert pairs.actions[:, 0].tolist() == [0, 2, 4, 6, 1, 3, 5]
    assert pairs.starts.tolist() == [True, False, False, False, True, False, False]
    assert episode_pairs(_Episode(7), 1, 1).starts is None


def test_feed_forward_weights_are_not_taken_for_a_recurrent_network():
    """A folder whose config says recurrent_ppo but whose weights are a plain PPO policy's
    (or the other way round) is refused, naming the algorithm, before anything is built."""
    plain = make_model("ppo", OBS, ACT, {"policy_kwargs": {"net_arch": [32]}}, 0).policy
    with pytest.raises(ValueError, match="recurrent_ppo MlpLstmPolicy"):
        network_shape("recurrent_ppo", plain.state_dict())
    lstm = recurrent_policy().state_dict()
    assert network_shape("ppo", lstm)["obs_dim"] == 16  # the LSTM's output, not the obs
    with pytest.raises(ValueError, match="do not match"):
        shape = network_shape("ppo", lstm)
        check_shapes((shape["obs_dim"],), (shape["act_dim"],), OBS, ACT, "rover_0", None)


@pytest.mark.parametrize(
    "edit,message",
    [
        (
            {"lstm_actor.weight_ih_l0": torch.zeros(1).expand(4 * 5000, 3)},
            r"lstm_actor: hidden size 5000 and 1 layers; at most 4096",
        ),
        (
            {"lstm_actor.weight_hh_l0": torch.zeros(64, 0)},
            r"lstm_actor.weight_hh_l0 has shape \(64, 0\), expected \(64, 16\)",
        ),
        (
            {"lstm_actor.weight_ih_l40": torch.zeros(64, 16)},
            r"lstm_actor.weight_ih_l1 is missing \(lstm_actor of 2 layers\)",
        ),
        (
            {"lstm_critic.weight_ih_l0": torch.zeros(1).expand(64, 10**6)},
            r"lstm_critic.weight_ih_l0 has shape \(64, 1000000\), expected \(64, 3\)",
        ),
        (
            {"mlp_extractor.policy_net.0.weight": torch.zeros(32, 17)},
            r"policy_net.0.weight has shape \(32, 17\): it takes 17 inputs where the layer "
            r"before gives 16",
        ),
    ],
    ids=["hidden too wide", "empty hh", "layer gap", "critic input", "mlp after the lstm"],
)
def test_hostile_lstm_sizes_are_refused_from_the_shapes(edit, message):
    """LSTM sizes a hostile folder's weights claim are checked before anything is built:
    hidden size and layers within the limits, every layer's weights of an ``nn.LSTM``'s shapes,
    the actor's MLP taking the LSTM's output."""
    state = recurrent_policy().state_dict() | edit
    with pytest.raises(ValueError, match=message):
        network_shape("recurrent_ppo", state)
