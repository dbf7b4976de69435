"""The TorchRL ``EnvBase`` over a vector env: specs, rollouts across resets, the same
trajectory as the single env."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torchrl")

import torch  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import hetswarm_marl  # noqa: E402
from hetswarm_marl.envs.vector.torchrl_env import HetSwarmTorchRLEnv  # noqa: E402


def _env(n: int = 3, **kw) -> HetSwarmTorchRLEnv:
    return HetSwarmTorchRLEnv(hetswarm_marl.vector_env(num_envs=n, n_rovers=2, **kw))


def test_specs():
    env = _env()
    check_env_specs(env)
    assert env.batch_size == torch.Size([3])
    assert env.full_action_spec["rover", "action"].shape == (3, 2, 2)
    assert set(env.observation_spec["drone", "info"].keys()) == set(hetswarm_marl.INFO_KEYS)
    state_dim = env.observation_spec["state"].shape
    assert state_dim == (3, env.vec.envs[0].state_space.shape[0])
    env.close()


def test_rollout_crosses_resets_like_the_single_env():
    """World 1 of a rollout with random actions is the single env reset with seed + 1, across
    an episode end (``"next"`` holds the last observation, the next step starts afresh)."""
    env = _env(max_cycles=12)
    env.set_seed(5)
    td = env.rollout(30, break_when_any_done=False)
    assert td.batch_size == torch.Size([3, 30])
    done = td["next", "done"][1, :, 0]
    assert done.sum() == 2 and done[11] and done[23]
    single = hetswarm_marl.parallel_env(n_rovers=2, max_cycles=12)
    obs, _ = single.reset(seed=6)
    for t in range(30):
        for group, agents in env.group_map.items():
            want = np.stack([obs[a] for a in agents])
            assert np.array_equal(td[group, "observation"][1, t].numpy(), want), (t, group)
        assert np.array_equal(td["state"][1, t].numpy(), single.state()), t
        acts = {}
        for group, agents in env.group_map.items():
            for k, a in enumerate(agents):
                acts[a] = td[group, "action"][1, t, k].numpy()
        obs, rew, term, trunc, _ = single.step(acts)
        last = td["next", "rover", "observation"][1, t, 0].numpy()
        assert np.array_equal(last, obs["rover_0"]), t
        final_state = np.concatenate([obs[a] for a in single.possible_agents])
        assert np.array_equal(td["next", "state"][1, t].numpy(), final_state), t
        assert td["next", "rover", "reward"][1, t, 1, 0].item() == pytest.approx(rew["rover_1"])
        if not single.agents:
            obs, _ = single.reset()
    single.close()
    env.close()


def test_a_missing_group_action_names_the_group():
    env = _env(n=2)
    td = env.rand_action(env.reset())
    del td["rover", "action"]
    with pytest.raises(KeyError, match=r"no \('rover', 'action'\) entry"):
        env.step(td)
    env.close()


def test_only_a_vector_env_is_wrapped():
    with pytest.raises(TypeError, match="must be a hetswarm_marl.vector_env.*HetSwarmParallelEnv"):
        HetSwarmTorchRLEnv(hetswarm_marl.parallel_env())
