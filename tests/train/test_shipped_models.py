"""Every model shipped under ``models/`` loads as a Policy and acts inside its agent's space."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hetswarm_marl
from agents.sb3 import load_policy, read_config

MODELS = sorted(p for p in (Path(__file__).parents[2] / "models").iterdir() if p.is_dir())


def test_models_are_shipped():
    assert MODELS, "models/ holds no model directory"


@pytest.mark.parametrize("path", MODELS, ids=[p.name for p in MODELS])
def test_shipped_model_loads_and_acts(path):
    assert (path / "README.md").is_file(), "each model documents the command that made it"
    agent = read_config(path / "config.yaml")["learner"]
    env = hetswarm_marl.parallel_env(scenario="failure")
    policy = load_policy(path, env, agent)
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        action, _ = policy.predict(obs[agent])
        assert env.action_space(agent).contains(action) and np.all(np.isfinite(action))
        obs, *_ = env.step(
            {
                a: np.zeros(env.action_space(a).shape, np.float32) if a != agent else action
                for a in env.agents
            }
        )
        if not env.agents:
            break
    env.close()
