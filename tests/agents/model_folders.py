"""Model folders as training writes them (config.yaml, model.zip, .pkl and .npz statistics),
with random weights and non-trivial statistics, for the loading tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from agents.model_stats import save_stats
from agents.sb3 import algo_class, learner_spaces


class SpacesOnly(gym.Env):
    """A stand-in env with a learner's spaces, to build and save SB3 models."""

    def __init__(self, obs_space, act_space):
        self.observation_space, self.action_space = obs_space, act_space

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


def spaces_venv(obs_space, act_space):
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: SpacesOnly(obs_space, act_space)])


def write_model_folder(
    out: Path, env: Any, cfg: dict[str, Any], seed: int = 0, stats_seed: int = 3
) -> Path:
    """A model folder for ``cfg`` (its ``algo``, ``learner`` and ``hyper.policy_kwargs``) in
    ``out``: weights of ``seed``, observation statistics of ``stats_seed`` (random means and
    variances, clipping at 5)."""
    from stable_baselines3.common.vec_env import VecNormalize

    algo = cfg["algo"]
    obs_space, act_space = learner_spaces(env, cfg["learner"], cfg)
    stats = VecNormalize(spaces_venv(obs_space, act_space), norm_reward=False, clip_obs=5.0)
    rng = np.random.default_rng(stats_seed)
    stats.obs_rms.mean = rng.normal(0.0, 2.0, obs_space.shape)
    stats.obs_rms.var = rng.uniform(0.05, 4.0, obs_space.shape)
    extra = {} if algo == "ppo" else {"buffer_size": 64, "learning_starts": 0}
    kwargs = cfg["hyper"]["policy_kwargs"]
    model = algo_class(algo)(
        "MlpPolicy", stats, seed=seed, device="cpu", policy_kwargs=kwargs, **extra
    )
    out.mkdir(parents=True)
    model.save(out / "model.zip")
    stats.save(str(out / "vecnormalize.pkl"))
    save_stats(stats, out / "vecnormalize.npz")
    (out / "config.yaml").write_text(yaml.safe_dump(cfg))
    return out
