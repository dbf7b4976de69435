"""agents.sb3.load_policy: a trained run (or model zip) is a Policy; bad files fail at load."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hetswarm_marl
from agents.base import Policy
from agents.expert import make_expert_team
from agents.residual import ResidualPolicy
from agents.sb3 import SB3Policy, latest_checkpoint, load_policy

REPO = Path(__file__).resolve().parents[2]


def _train(out: Path, mode: str, learner: str) -> Path:
    """A tiny run through the CLI (``train`` is a program of the repo, not installed)."""
    cmd = [
        sys.executable,
        "-m",
        "train",
        "--config",
        "train/configs/smoke.yaml",
        "--mode",
        mode,
        "--learner",
        learner,
        "--out",
        str(out),
    ]
    subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, timeout=120)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {
        "residual": _train(root / "res", "residual", "drone_0"),
        "replace": _train(root / "rep", "replace", "rover_0"),
    }


@pytest.fixture()
def env():
    e = hetswarm_marl.parallel_env(scenario="dynamic")
    yield e
    e.close()


def test_residual_run_is_a_policy_composing_the_expert(runs, env):
    policy = load_policy(runs["residual"], env, "drone_0")
    assert isinstance(policy, Policy) and isinstance(policy, ResidualPolicy)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs["drone_0"])
    assert env.action_space("drone_0").contains(action)


def test_replace_run_and_checkpoint_zip_load(runs, env):
    policy = load_policy(runs["replace"], env, "rover_0")
    assert isinstance(policy, SB3Policy)
    ckpt = latest_checkpoint(runs["replace"])
    from_zip = load_policy(ckpt, env, "rover_0")
    obs, _ = env.reset(seed=0)
    a, _ = from_zip.predict(obs["rover_0"])
    assert a.shape == (2,) and a.dtype == np.float32


def test_policy_holds_its_decision_for_the_action_repeat(runs, env):
    policy = load_policy(runs["replace"], env, "rover_0")
    assert policy.repeat == 2
    obs, _ = env.reset(seed=0)
    first, _ = policy.predict(obs["rover_0"])
    held, _ = policy.predict(obs["rover_0"] * 0.5)
    np.testing.assert_array_equal(first, held)


def test_wrong_agent_is_a_clear_error(runs, env):
    with pytest.raises(ValueError, match="trained for 'drone_0', not 'rover_0'"):
        load_policy(runs["residual"], env, "rover_0")


def test_mismatched_spaces_are_a_clear_error(runs):
    other = hetswarm_marl.parallel_env(scenario="dynamic", obs={"k_obstacles": 4})
    with pytest.raises(ValueError, match="do not match 'drone_0'"):
        load_policy(runs["residual"], other, "drone_0")


def test_corrupt_model_file_is_a_clear_error(runs, env, tmp_path):
    bad = tmp_path / "run"
    shutil.copytree(runs["replace"], bad)
    (bad / "best" / "model.zip").write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="cannot load ppo model from .*model.zip"):
        load_policy(bad, env, "rover_0")


def test_missing_path_and_missing_config_are_clear_errors(env, tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_policy(tmp_path / "nope", env, "drone_0")
    (tmp_path / "model.zip").write_bytes(b"x")
    with pytest.raises(ValueError, match="no config.yaml"):
        load_policy(tmp_path, env, "drone_0")


def test_zero_residual_policy_is_the_expert(env):
    class Zero:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(3, np.float32), state

        def reset(self):
            return None

    expert = make_expert_team(env)["drone_0"]
    twin = make_expert_team(env)["drone_0"]
    policy = ResidualPolicy(twin, Zero(), 0.5, include_base_action=True, repeat=3)
    policy.reset()
    expert.reset()
    obs, _ = env.reset(seed=2)
    for _ in range(10):
        a, _ = policy.predict(obs["drone_0"])
        b, _ = expert.predict(obs["drone_0"])
        np.testing.assert_array_equal(a, b)
        obs, *_ = env.step({"drone_0": a, "rover_0": np.zeros(2, np.float32)})
