"""The batched single-agent VecEnv equals SB3's DummyVecEnv over the single-env stack (env ->
SingleAgentEnv -> residual -> ActionRepeat), world by world; PPO trains on it."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from train.config import TrainConfig, load_yaml, merge
from train.envs import make_single_env
from train.runner import train
from train.vector import make_batched_vec_env

N = 3


def _cfg(**over) -> TrainConfig:
    raw = {"suite": "failure", "num_envs": N, **over}
    return TrainConfig.from_dict(raw)


@pytest.mark.parametrize(
    "over",
    [
        {"mode": "replace", "learner": "rover_0", "env": {"reward": "agent"}},
        {"mode": "residual", "learner": "drone_0", "residual": {"include_base_action": True}},
    ],
    ids=["replace-rover", "residual-drone"],
)
def test_equals_dummy_vec_env(over):
    cfg = _cfg(**{**over, "env": {"time_limit_s": 2.6, "action_repeat": 4, **over.get("env", {})}})
    single = DummyVecEnv([lambda: make_single_env(cfg, monitor=False) for _ in range(N)])
    batched = make_batched_vec_env(cfg).venv  # below VecMonitor
    assert batched.observation_space == single.observation_space
    assert batched.action_space == single.action_space
    single.seed(7)
    batched.seed(7)
    assert np.array_equal(single.reset(), batched.reset())
    rng = np.random.default_rng(0)
    ends = 0
    for step in range(60):
        act = rng.uniform(-1, 1, (N, *single.action_space.shape)).astype(np.float32)
        s_obs, s_rew, s_done, s_info = single.step(act)
        b_obs, b_rew, b_done, b_info = batched.step(act)
        where = f"decision {step}"
        assert s_obs.tobytes() == b_obs.tobytes(), where
        assert s_rew.dtype == b_rew.dtype and s_rew.tobytes() == b_rew.tobytes(), where
        assert s_done.tolist() == b_done.tolist(), where
        for i in range(N):
            assert s_info[i]["env_steps"] == b_info[i]["env_steps"], where
            if s_done[i]:
                ends += 1
                for key in ("terminal_observation", "is_success", "TimeLimit.truncated"):
                    assert np.array_equal(s_info[i][key], b_info[i][key]), (where, key)
    assert ends >= 3
    single.close()
    batched.close()


def test_ppo_trains_on_batched_worlds(tmp_path):
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(tmp_path / "run")})
    raw |= {"num_envs": 4, "mode": "replace", "learner": "rover_0", "steps": 256}
    raw["hyper"] = {"n_steps": 16, "batch_size": 32, "n_epochs": 1}
    raw["eval"] = {"every": 0}
    out = train(TrainConfig.from_dict(raw))
    assert (out / "model.zip").is_file() and (out / "vecnormalize.npz").is_file()
    assert load_yaml(out / "config.yaml")["num_envs"] == 4


def test_num_envs_refuses_what_it_cannot_batch():
    with pytest.raises(ValueError, match="num_envs"):
        TrainConfig.from_dict({"num_envs": 0})
    with pytest.raises(ValueError, match="residual.gate"):
        TrainConfig.from_dict({"num_envs": 4, "residual": {"gate": True}})
    with pytest.raises(ValueError, match="env.history"):
        TrainConfig.from_dict({"num_envs": 2, "mode": "replace", "env": {"history": 3}})


def test_cli_flag():
    from train.cli import parser, resolve_config

    cfg = resolve_config(parser().parse_args(["--num-envs", "8", "--mode", "replace"]))
    assert cfg.num_envs == 8
    assert resolve_config(parser().parse_args([])).num_envs == 1
