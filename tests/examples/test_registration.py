"""hetswarm_v0 in PettingZoo's registry, its single-agent views in Gymnasium's."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pettingzoo
import pytest

import agents.registration as gym_reg
import hetswarm_marl
import hetswarm_marl.registration as reg
from hetswarm_marl.scenarios import family_config

QUICK = family_config("dynamic", time_limit_s=0.5)


@pytest.mark.skipif(not hasattr(pettingzoo, "register"), reason="PettingZoo has no registry")
def test_pettingzoo_make_parallel_and_aec():
    par = pettingzoo.make("parallel", "hetswarm_v0", scenario=QUICK, n_rovers=2)
    assert isinstance(par, pettingzoo.ParallelEnv)
    assert par.metadata["name"] == "hetswarm_v0"
    assert par.possible_agents == ["drone_0", "rover_0", "rover_1"]
    obs, _ = par.reset(seed=0)
    assert obs["drone_0"].shape == par.observation_space("drone_0").shape
    par.close()
    aec = pettingzoo.make("aec", "hetswarm_v0", scenario=QUICK)
    assert isinstance(aec, pettingzoo.AECEnv)
    aec.reset(seed=0)
    assert aec.agent_selection == "drone_0"
    aec.close()


@pytest.mark.parametrize(("env_id", "learner"), sorted(gym_reg.GYMNASIUM_IDS.items()))
@pytest.mark.parametrize("partners", ["expert", "zero", "random"])
def test_gymnasium_make_single_agent_views(env_id, learner, partners):
    env = gymnasium.make(env_id, scenario=QUICK, partners=partners, seed=1)
    base = env.unwrapped
    assert base.learner == learner
    assert env.observation_space.shape == base.env.observation_space(learner).shape
    assert env.action_space.shape == base.env.action_space(learner).shape
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        if terminated or truncated:
            break
    assert terminated or truncated  # 0.5 s at 48 Hz: 24 steps
    assert hetswarm_marl.termination_reason_name(info["termination_reason"]) is not None
    env.close()


def test_gymnasium_module_prefix_imports_the_registration():
    code = (
        "import gymnasium\n"
        "e = gymnasium.make('agents.registration:HetSwarm/Drone-v0', partners='zero')\n"
        "print(e.observation_space.shape, e.action_space.shape)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert out.stdout.strip().splitlines()[-1] == "(81,) (3,)"


def test_registration_is_idempotent():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # re-registering would warn ("Overriding environment")
        assert reg.register_envs() == {"pettingzoo": True}
        assert gym_reg.register_gymnasium() == list(gym_reg.GYMNASIUM_IDS)


def test_unknown_partner_kind_and_learner():
    with pytest.raises(ValueError, match="unknown partners"):
        gym_reg.make_single_agent_env(partners="nobody", scenario=QUICK)
    with pytest.raises(ValueError, match="unknown learner"):
        gym_reg.make_single_agent_env(learner="rover_7", scenario=QUICK)


def test_pettingzoo_without_registry_is_skipped(monkeypatch):
    monkeypatch.delattr(pettingzoo, "register", raising=False)
    assert reg.register_pettingzoo() is False
