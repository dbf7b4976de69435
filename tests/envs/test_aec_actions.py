"""The AEC env (``hetswarm_marl.env()``) checks each agent's action at that agent's own step:
a bad one raises naming that agent, is not kept, and the env goes on as if it was never given
(the same agent is still to act); what the env then does is what the parallel env does."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import api_test

import hetswarm_marl


def _cycle(aec, actions: dict[str, np.ndarray]) -> None:
    for a in list(aec.agents):
        assert aec.agent_selection == a
        aec.step(actions[a])


def _assert_like_parallel(aec, par, actions) -> None:
    par_obs = par.step(actions)[0]
    for a in par.possible_agents:
        assert aec.observe(a).tobytes() == par_obs[a].tobytes(), a


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        (np.zeros(7), r"action of 'drone_0' has shape \(7,\); expected \(3,\)"),
        (np.zeros(2), r"action of 'drone_0' has shape \(2,\)"),  # a rover's action
        (np.array([np.nan, 0.0, 0.0]), "action of 'drone_0' contains NaN or inf"),
        (np.array([0.0, np.inf, 0.0]), "action of 'drone_0' contains NaN or inf"),
        (np.array(["a", "b", "c"]), "action of 'drone_0' is not numeric"),
        (None, "action of 'drone_0' is None"),
    ],
    ids=["shape-7", "rover-shape", "nan", "inf", "str", "none"],
)
def test_bad_action_is_refused_at_its_own_step_and_the_env_goes_on(open_field, bad, match):
    aec = hetswarm_marl.env(scenario=open_field)
    par = hetswarm_marl.parallel_env(scenario=open_field)
    aec.reset(seed=0)
    par.reset(seed=0)
    good = {"drone_0": np.array([0.5, 0.1, 0.0]), "rover_0": np.array([0.4, -0.2])}
    with pytest.raises(ValueError, match=match):
        aec.step(bad)
    assert aec.agent_selection == "drone_0"  # still its turn; nothing was buffered
    for _ in range(3):
        _cycle(aec, good)
        _assert_like_parallel(aec, par, good)
    aec.close()
    par.close()


def test_bad_rover_action_names_the_rover_not_the_drone(open_field):
    aec = hetswarm_marl.env(scenario=open_field)
    aec.reset(seed=0)
    aec.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"action of 'rover_0' has shape \(3,\)"):
        aec.step(np.zeros(3))
    assert aec.agent_selection == "rover_0"
    aec.step(np.zeros(2))
    assert aec.agent_selection == "drone_0"
    aec.close()


def test_an_action_buffer_reused_across_agents_is_not_aliased():
    """Two drones' actions written into one array in turn: each keeps its own."""
    kw = {"scenario": "static", "n_drones": 2, "n_rovers": 1}
    aec, par = hetswarm_marl.env(**kw), hetswarm_marl.parallel_env(**kw)
    aec.reset(seed=3)
    par.reset(seed=3)
    acts = {"drone_0": [0.8, 0.0, 0.0], "drone_1": [-0.8, 0.5, 0.2], "rover_0": [0.3, 0.0]}
    buf = np.zeros(3)
    for a in list(aec.agents):
        if a.startswith("drone"):
            buf[:] = acts[a]
            aec.step(buf)
        else:
            aec.step(np.array(acts[a]))
    _assert_like_parallel(aec, par, {a: np.array(v) for a, v in acts.items()})
    aec.close()
    par.close()


def test_done_agents_step_with_none_only(open_field):
    aec = hetswarm_marl.env(scenario=open_field, max_cycles=1)
    aec.reset(seed=0)
    _cycle(aec, {"drone_0": np.zeros(3), "rover_0": np.zeros(2)})
    agent = aec.agent_selection
    assert aec.truncations[agent]
    with pytest.raises(ValueError, match=rf"'{agent}' is done.*takes None"):
        aec.step(np.zeros(aec.action_space(agent).shape))
    while aec.agents:
        aec.step(None)
    aec.close()


def test_the_aec_env_itself_passes_pettingzoos_api_test(quick_dynamic):
    env = hetswarm_marl.env(scenario=quick_dynamic, n_drones=2, n_rovers=2)
    api_test(env, num_cycles=100)
    env.close()


def test_observe_of_an_unknown_agent_names_the_agents():
    """PettingZoo's conversion raised a bare KeyError: 'x'."""
    env = hetswarm_marl.env()
    env.reset(seed=0)
    assert env.observe("drone_0").shape == env.observation_space("drone_0").shape
    with pytest.raises(KeyError, match=r"'x' is no agent of this env; agents are \['drone_0'"):
        env.observe("x")
    env.close()
