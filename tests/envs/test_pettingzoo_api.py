"""The ecosystem's own checkers, plus the checks they skip (obs in space, multi-step seeding)."""

from __future__ import annotations

import numpy as np
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

import hetswarm_marl
from hetswarm_marl.envs import hetswarm_v0


def test_parallel_api(quick_dynamic):
    env = hetswarm_marl.parallel_env(scenario=quick_dynamic)
    parallel_api_test(env, num_cycles=300)
    env.close()


def test_aec_api_by_conversion(quick_dynamic):
    env = parallel_to_aec(hetswarm_marl.parallel_env(scenario=quick_dynamic))
    api_test(env, num_cycles=200)
    env.close()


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
