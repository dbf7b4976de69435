"""SuperSuit + SB3 example: padded spaces, the VecEnv adapters, a tiny parameter-shared PPO."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl

pytest.importorskip("supersuit")
pytest.importorskip("stable_baselines3")

import sb3_parameter_sharing as ex  # noqa: E402


def test_padding_makes_the_spaces_identical():
    env = ex.make_homogeneous_env(time_limit_s=0.5)
    spaces = {a: (env.observation_space(a), env.action_space(a)) for a in env.possible_agents}
    (obs_d, act_d), (obs_r, act_r) = spaces["drone_0"], spaces["rover_0"]
    assert obs_d == obs_r and act_d == act_r
    assert obs_d.shape == (86 + 2,)  # rover's 86 + a drone/rover type indicator
    assert act_d.shape == (3,)
    obs, _ = env.reset(seed=0)
    assert obs["drone_0"][-2] > 0 and obs["drone_0"][-1] == 0
    assert obs["rover_0"][-2] == 0 and obs["rover_0"][-1] > 0
    env.close()


def test_own_vec_env_autoresets_and_keeps_the_episode_outcome():
    venv = ex.ParallelVecEnv([lambda: ex.make_homogeneous_env(time_limit_s=0.25)] * 2)
    assert venv.num_envs == 4
    venv.seed(7)
    first = venv.reset()
    venv.seed(7)
    assert np.array_equal(first, venv.reset())  # seeding works
    for _ in range(30):  # 0.25 s = 12 steps, then a time-limit truncation
        obs, rewards, dones, infos = venv.step(np.zeros((4, 3), np.float32))
        if dones.any():
            break
    assert dones.all()
    for info in infos:
        assert hetswarm_marl.termination_reason_name(info["termination_reason"]) == "time_limit"
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == venv.observation_space.shape
    assert obs.shape == (4, 88) and rewards.dtype == np.float32
    venv.close()


@pytest.mark.parametrize("vec", ["own", "supersuit"])
def test_tiny_parameter_shared_ppo(vec, tmp_path):
    stats = ex.main(["--vec", vec, "--steps", "256", "--save", str(tmp_path / "ppo.zip")])
    assert stats["timesteps"] >= 256
    assert stats["action_dim"] == 3
    assert (tmp_path / "ppo.zip").exists()


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--n-envs", "0"], "--n-envs must be an integer in [1, 64], got 0"),
        (["--lr", "1e308"], "--lr must be a finite number in (0, 1]"),
        (["--time-limit", "nan"], "--time-limit must be a finite number > 0"),
    ],
)
def test_bad_flags_are_named_before_training(flags, named, capsys):
    with pytest.raises(SystemExit):
        ex.main(flags)
    assert named in capsys.readouterr().err


def test_save_never_replaces_an_existing_model(tmp_path, capsys):
    kept = tmp_path / "ppo.zip"
    kept.write_bytes(b"an earlier model")
    for target in (kept, tmp_path / "ppo"):  # SB3 appends .zip to a bare name
        with pytest.raises(SystemExit):
            ex.main(["--steps", "64", "--save", str(target)])
        assert "exists (nothing was overwritten)" in capsys.readouterr().err
    assert kept.read_bytes() == b"an earlier model"
