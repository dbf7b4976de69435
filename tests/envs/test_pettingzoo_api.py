"""The ecosystem's own checkers, plus the checks they skip (obs in space, multi-step seeding)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    seed_test,
)
from pettingzoo.utils.conversions import parallel_to_aec

import hetswarm_marl
from hetswarm_marl.envs import hetswarm_v0

CONFIGS = [
    pytest.param(mode, n_drones, n_rovers, id=f"{mode}-{n_drones}+{n_rovers}")
    for mode in ("velocity", "low_level")
    for n_drones, n_rovers in ((1, 1), (2, 2), (1, 3))
]
"""Action mode x team size (drones + rovers): every checker runs on each."""


@pytest.mark.parametrize(("mode", "n_drones", "n_rovers"), CONFIGS)
def test_parallel_api(quick_dynamic, mode, n_drones, n_rovers):
    env = hetswarm_marl.parallel_env(
        scenario=quick_dynamic, action_mode=mode, n_drones=n_drones, n_rovers=n_rovers
    )
    assert len(env.possible_agents) == n_drones + n_rovers
    parallel_api_test(env, num_cycles=300)
    env.close()


@pytest.mark.parametrize(("mode", "n_drones", "n_rovers"), CONFIGS)
def test_aec_api_by_conversion(quick_dynamic, mode, n_drones, n_rovers):
    env = parallel_to_aec(
        hetswarm_marl.parallel_env(
            scenario=quick_dynamic, action_mode=mode, n_drones=n_drones, n_rovers=n_rovers
        )
    )
    api_test(env, num_cycles=200)
    env.close()


@pytest.mark.parametrize(("mode", "n_drones", "n_rovers"), CONFIGS)
def test_pettingzoo_parallel_seed_test(quick_dynamic, mode, n_drones, n_rovers):
    """Two envs seeded alike give equal observations, rewards and infos, reset included (a NaN
    info once made "Incorrect infos after reset")."""
    make = functools.partial(
        hetswarm_marl.parallel_env,
        scenario=quick_dynamic,
        action_mode=mode,
        n_drones=n_drones,
        n_rovers=n_rovers,
    )
    parallel_seed_test(make, num_cycles=100)


@pytest.mark.parametrize(("mode", "n_drones", "n_rovers"), CONFIGS)
def test_pettingzoo_aec_seed_test(quick_dynamic, mode, n_drones, n_rovers):
    make = functools.partial(
        hetswarm_marl.env,
        scenario=quick_dynamic,
        action_mode=mode,
        n_drones=n_drones,
        n_rovers=n_rovers,
    )
    seed_test(make, num_cycles=50)


def test_max_cycles():
    max_cycles_test(hetswarm_v0)


def test_callable_without_arguments_and_metadata():
    env = hetswarm_marl.parallel_env()
    assert env.metadata["name"] == "hetswarm_v0"
    assert env.metadata["is_parallelizable"] is True
    assert set(env.metadata["render_modes"]) == {"rgb_array", "human"}
    assert env.possible_agents == ["drone_0", "rover_0"]
    aec = hetswarm_marl.env()
    aec.reset(seed=1)
    assert aec.agent_selection in ("drone_0", "rover_0")
    aec.close()
    env.close()


def test_observations_stay_in_their_spaces(quick_dynamic):
    env = hetswarm_marl.parallel_env(scenario=quick_dynamic)
    rng = np.random.default_rng(0)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(150):
            for a, o in obs.items():
                assert env.observation_space(a).contains(o), (a, o)
            if not env.agents:
                break
            obs, *_ = env.step(
                {a: rng.uniform(-1.5, 1.5, env.action_space(a).shape) for a in env.agents}
            )
    assert env.observation_space("drone_0") is env.observation_space("drone_0")
    assert env.action_space("rover_0") is env.action_space("rover_0")
    env.close()


def test_state_matches_state_space(quick_dynamic):
    env = hetswarm_marl.parallel_env(scenario=quick_dynamic)
    env.reset(seed=0)
    s = env.state()
    assert s.shape == env.state_space.shape and env.state_space.contains(s)
    env.close()
