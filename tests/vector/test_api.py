"""The vector env's API: spaces, shapes and dtypes, argument errors, close()."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.sim.bullet import p

N = 3


@pytest.fixture(scope="module")
def vec():
    v = hetswarm_marl.vector_env(num_envs=N, n_drones=2, n_rovers=1)
    v.reset(seed=0)
    yield v
    v.close()


def _zeros(v) -> dict[str, np.ndarray]:
    return {a: np.zeros((N, *v.single_action_space(a).shape), np.float32) for a in v.agents}


def test_spaces_are_the_single_envs(vec):
    single = hetswarm_marl.parallel_env(n_drones=2, n_rovers=1)
    assert vec.possible_agents == single.possible_agents == ["drone_0", "drone_1", "rover_0"]
    for a in vec.possible_agents:
        assert vec.single_observation_space(a) == single.observation_space(a)
        assert vec.single_action_space(a) == single.action_space(a)
        assert vec.single_observation_space(a) is vec.single_observation_space(a)
        assert vec.observation_space(a).shape == (N, *single.observation_space(a).shape)
        assert vec.action_space(a).shape == (N, *single.action_space(a).shape)
    assert vec.autoreset_mode.name == "SAME_STEP"


def test_shapes_and_dtypes(vec):
    obs, rew, term, trunc, infos = vec.step(_zeros(vec))
    for a in vec.possible_agents:
        space = vec.single_observation_space(a)
        assert obs[a].shape == (N, *space.shape) and obs[a].dtype == np.float32
        assert all(space.contains(row) for row in obs[a])
        assert rew[a].shape == (N,) and rew[a].dtype == np.float64
        assert term[a].shape == trunc[a].shape == (N,) and term[a].dtype == bool
        assert set(infos[a]) == set(hetswarm_marl.INFO_KEYS)
        for key, value in infos[a].items():
            want = (N, 3) if key in ("position", "velocity") else (N,)
            assert value.shape == want, key
            assert np.isfinite(value).all(), key
        assert infos[a]["termination_reason"].dtype == np.int64
        assert np.allclose(infos[a]["t"], 1 / 48)


@pytest.mark.parametrize("n", [0, -2, 1.5, True, "4", None])
def test_bad_num_envs(n):
    with pytest.raises(ValueError, match="num_envs"):
        hetswarm_marl.vector_env(num_envs=n)


def test_bad_env_arguments_are_the_single_envs():
    with pytest.raises(TypeError, match="unknown env argument"):
        hetswarm_marl.vector_env(num_envs=2, n_drone=2)
    with pytest.raises(ValueError, match="render_mode"):
        hetswarm_marl.vector_env(num_envs=2, render_mode="rgb_array")


def test_bad_actions_name_the_agent(vec):
    acts = _zeros(vec)
    acts["drone_1"] = np.zeros((N - 1, 3))
    with pytest.raises(ValueError, match=r"actions\['drone_1'\] has shape \(2, 3\)"):
        vec.step(acts)
    acts = _zeros(vec)
    acts["rover_0"] = np.zeros(2)
    with pytest.raises(ValueError, match="rover_0"):
        vec.step(acts)
    acts = _zeros(vec)
    acts["drone_0"][1, 2] = np.nan
    with pytest.raises(ValueError, match=r"drone_0.*NaN.*world\(s\) \[1\]"):
        vec.step(acts)
    acts = _zeros(vec)
    acts["rover_0"] = [["a", "b"]] * N
    with pytest.raises(ValueError, match="rover_0.*not numeric"):
        vec.step(acts)
    acts = _zeros(vec)
    del acts["drone_0"]
    with pytest.raises(KeyError, match="drone_0"):
        vec.step(acts)
    with pytest.raises(TypeError, match="dict"):
        vec.step([np.zeros(3)])


def test_bad_seeds(vec):
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=-1)
    with pytest.raises(ValueError, match="2 seeds for 3 worlds"):
        vec.reset(seed=[1, 2])
    obs, _ = vec.reset(seed=[7, 8, 9])
    single = hetswarm_marl.parallel_env(n_drones=2, n_rovers=1)
    assert np.array_equal(obs["rover_0"][2], single.reset(seed=9)[0]["rover_0"])
    single.close()


def test_step_before_reset_and_after_close():
    v = hetswarm_marl.vector_env(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        v.step(_zeros_n(v, 2))
    v.reset(seed=1)
    clients = [e.world.client for e in v.envs]
    assert len(set(clients)) == 2
    v.close()
    v.close()  # idempotent
    for c in clients:
        assert not p.getConnectionInfo(physicsClientId=c)["isConnected"]
    assert v.closed
    with pytest.raises(RuntimeError, match="closed"):
        v.step(_zeros_n(v, 2))
    with pytest.raises(RuntimeError, match="closed"):
        v.reset()


def _zeros_n(v, n: int) -> dict[str, np.ndarray]:
    return {a: np.zeros((n, *v.single_action_space(a).shape)) for a in v.possible_agents}


def test_worlds_differ_and_pickle_rebuilds():
    import pickle

    v = hetswarm_marl.vector_env(num_envs=2, scenario="dynamic")
    obs, _ = v.reset(seed=4)
    assert not np.array_equal(obs["drone_0"][0], obs["drone_0"][1])
    copy = pickle.loads(pickle.dumps(v))
    assert copy.num_envs == 2 and copy.config == v.config
    assert np.array_equal(copy.reset(seed=4)[0]["drone_0"], obs["drone_0"])
    copy.close()
    v.close()


def test_reset_some_worlds(vec):
    obs, _ = vec.reset(seed=0)
    vec.step(_zeros(vec))
    before = vec.step(_zeros(vec))[0]
    mask = np.array([False, True, False])
    again, infos = vec.reset_worlds(mask, seed=[None, 9, None])
    single = hetswarm_marl.parallel_env(n_drones=2, n_rovers=1)
    assert np.array_equal(again["drone_1"][1], single.reset(seed=9)[0]["drone_1"])
    assert np.array_equal(again["drone_1"][0], before["drone_1"][0])
    assert infos["rover_0"]["t"].tolist()[1] == 0.0 and infos["rover_0"]["t"][0] > 0
    with pytest.raises(ValueError, match="mask"):
        vec.reset_worlds(np.ones(2, bool))
    single.close()


@pytest.mark.parametrize("n", [1025, 10**5, 10**12])
def test_num_envs_beyond_memory_is_refused_before_any_world_is_built(n):
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1, 1024\]"):
        hetswarm_marl.vector_env(num_envs=n)
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1, 1024\]"):
        hetswarm_marl.subproc_vector_env(n, 2)


def test_a_seed_whose_last_world_is_past_the_seed_range_names_the_rule():
    v = hetswarm_marl.vector_env(num_envs=2)
    try:
        with pytest.raises(
            ValueError, match=r"world i is reset with seed \+ i, and .* \+ 1 is not"
        ):
            v.reset(seed=2**128 - 1)
        obs, _ = v.reset(seed=2**128 - 2)  # the last seed for the second world
        assert obs["drone_0"].shape[0] == 2
    finally:
        v.close()


def test_complex_and_string_actions_are_refused_naming_the_agent(vec):
    acts = _zeros(vec)
    acts["drone_1"] = np.zeros((N, 3), complex)  # numpy would drop the imaginary part
    with pytest.raises(ValueError, match=r"actions\['drone_1'\] is not numeric.*complex"):
        vec.step(acts)
    acts = _zeros(vec)
    acts["rover_0"] = np.full((N, 2), "0.5")  # numpy would read these as 0.5
    with pytest.raises(ValueError, match=r"actions\['rover_0'\] is not numeric"):
        vec.step(acts)
    assert not vec.needs_reset  # refused before any world moved


def test_seeds_as_a_numpy_array_are_one_per_world(vec):
    a, _ = vec.reset(seed=np.arange(5, 5 + N))
    b, _ = vec.reset(seed=[5, 6, 7])
    assert all(np.array_equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match="expected an integer seed, got 5.0"):
        vec.reset(seed=np.arange(5.0, 5.0 + N))


def test_config_must_be_an_envconfig():
    with pytest.raises(TypeError, match="config must be an EnvConfig.*got dict"):
        hetswarm_marl.vector_env(num_envs=2, config={"n_drones": 2})
