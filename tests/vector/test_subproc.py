"""SubprocVectorEnv: the worlds over worker processes give what the in-process vector env
gives, bit for bit; bad input, worker errors and dead workers raise in the parent."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.envs.vector.subproc import SubprocVectorEnv, WorkerDied

N, K = 4, 2
SHORT = {"scenario": "failure", "max_cycles": 40}  # episodes end within the rollouts
CRASHY = {**SHORT, "action_mode": "low_level"}  # random rotor commands: crashes at any step


@pytest.fixture
def pair():
    """(subprocess env of N worlds over K workers, in-process env of N worlds), same args."""
    made = []

    def make(**kwargs):
        sub = hetswarm_marl.subproc_vector_env(N, K, **kwargs)
        vec = hetswarm_marl.vector_env(num_envs=N, **kwargs)
        made.extend([sub, vec])
        return sub, vec

    yield make
    for env in made:
        env.close()


def random_batch(vec, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random actions a little beyond the bounds (clipping) for every world (as conftest's)."""
    shape = {a: (vec.num_envs, *vec.single_action_space(a).shape) for a in vec.possible_agents}
    return {a: rng.uniform(-1.1, 1.1, s).astype(np.float32) for a, s in shape.items()}


def _bits(x) -> bytes:
    return np.asarray(x).tobytes()


def _same_arrays(a: np.ndarray, b: np.ndarray, where: str) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape, where
    assert _bits(a) == _bits(b), where


def _same_infos(a: dict, b: dict, where: str) -> None:
    assert list(a) == list(b), where
    for k in a:
        if isinstance(a[k], dict):
            _same_infos(a[k], b[k], f"{where} {k}")
        else:
            _same_arrays(a[k], b[k], f"{where} {k}")


def _same(out_a: tuple, out_b: tuple, where: str) -> None:
    """Every entry of two reset or step results: same keys, dtypes, shapes and bits."""
    assert len(out_a) == len(out_b)
    for j, (a, b) in enumerate(zip(out_a[:-1], out_b[:-1], strict=True)):
        assert list(a) == list(b), where
        for agent in a:
            _same_arrays(a[agent], b[agent], f"{where}: entry {j} of {agent}")
    for agent in out_a[-1]:
        _same_infos(out_a[-1][agent], out_b[-1][agent], f"{where}: infos of {agent}")


def test_bit_identical_to_in_process_through_autoresets(pair):
    """Seeded reset, random actions, short episodes: every output equal, with the
    autoreset options asked for (in the parent, global world index) in the same order."""
    calls: dict[str, list[int]] = {"sub": [], "vec": []}

    def options(tag):
        def choose(world: int) -> dict | None:
            calls[tag].append(world)
            return {"scenario": "paper-static-a"} if world % 2 else None

        return choose

    sub, vec = pair(**CRASHY)
    sub.autoreset_options, vec.autoreset_options = options("sub"), options("vec")
    _same(sub.reset(seed=3), vec.reset(seed=3), "reset")
    rng = np.random.default_rng(3)
    ends, lone = 0, 0
    for t in range(100):
        acts = random_batch(sub, rng)
        out = sub.step(acts)
        _same(out, vec.step(acts), f"step {t}")
        if "final_obs" in out[4]["drone_0"]:
            ended = out[4]["drone_0"]["_final_obs"]
            ends += int(ended.sum())
            lone += int(ended[:2].any() != ended[2:].any())  # one block ended, not the other
    assert ends >= 4 and lone >= 1
    assert calls["sub"] == calls["vec"] and set(calls["sub"]) == set(range(N))
    assert [s.name for s in sub.scenarios()] == [e.scenario.name for e in vec.envs]


def test_active_mask_and_seed_lists(pair, mixed_scenario):
    """A scenario of every geometry and motion kind (a ScenarioSpec sent to the workers)."""
    sub, vec = pair(scenario=mixed_scenario, max_cycles=40)
    _same(sub.reset(seed=[5, 6, 7, 8]), vec.reset(seed=[5, 6, 7, 8]), "reset")
    seeds = [None, 1, None, 2]  # None: the world's seeded stream goes on
    _same(sub.reset(seed=seeds), vec.reset(seed=seeds), "reset again")
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(90):
        acts = random_batch(sub, rng)
        active = rng.random(N) < 0.6
        out = sub.step(acts, active=active)
        _same(out, vec.step(acts, active=active), f"step {t}")
        ends += int(out[4]["rover_0"].get("_final_obs", np.zeros(N, bool)).sum())
    assert ends >= 2
    none = np.zeros(N, bool)
    acts = random_batch(sub, rng)
    _same(sub.step(acts, active=none), vec.step(acts, active=none), "all idle")


def test_reset_worlds_and_options(pair):
    sub, vec = pair(scenario="failure")
    opts = [None, {"scenario": "paper-static-a"}, None, {"scenario": "paper-static-b"}]
    _same(sub.reset(seed=0, options=opts), vec.reset(seed=0, options=opts), "reset")
    zeros = {a: np.zeros((N, *sub.single_action_space(a).shape)) for a in sub.possible_agents}
    for _ in range(3):
        _same(sub.step(zeros), vec.step(zeros), "step")
    mask = np.array([False, True, True, False])  # one world of each block
    args = {"seed": [None, 9, 10, None], "options": {"scenario": "paper-static-a"}}
    _same(sub.reset_worlds(mask, **args), vec.reset_worlds(mask, **args), "reset_worlds")
    _same(sub.reset_worlds(mask, seed=4), vec.reset_worlds(mask, seed=4), "int seed")
    _same(sub.step(zeros), vec.step(zeros), "step after")
    with pytest.raises(ValueError, match="mask"):
        sub.reset_worlds(np.ones(N - 1, bool))


def test_api_matches_in_process(pair):
    sub, vec = pair(n_drones=2, n_rovers=1)
    for name in ("possible_agents", "agents", "drone_ids", "rover_ids", "num_envs", "config"):
        assert getattr(sub, name) == getattr(vec, name), name
    assert sub.autoreset_mode == vec.autoreset_mode and sub.metadata == vec.metadata
    for a in sub.possible_agents:
        assert sub.single_observation_space(a) == vec.single_observation_space(a)
        assert sub.single_action_space(a) == vec.single_action_space(a)
        assert sub.observation_space(a) == vec.observation_space(a)
        assert sub.action_space(a) == vec.action_space(a)
        assert sub.obs_layout(a).fields == vec.obs_layout(a).fields
    assert sub.leader_of("rover_0") == vec.leader_of("rover_0")
    assert [list(b) for b in sub.blocks] == [[0, 1], [2, 3]]
    assert sub.needs_reset and not sub.closed
    with pytest.raises(AttributeError, match="template"):
        sub.envs  # noqa: B018
    with pytest.raises(RuntimeError, match="reset"):
        sub.step(random_batch(sub, np.random.default_rng(0)))


def test_uneven_blocks_and_one_worker():
    sub = SubprocVectorEnv(3, 2, scenario="failure", start_method="spawn")
    one = hetswarm_marl.subproc_vector_env(3, 1, scenario="failure")
    vec = hetswarm_marl.vector_env(num_envs=3, scenario="failure")
    try:
        assert [len(b) for b in sub.blocks] == [2, 1]
        outs = [e.reset(seed=11) for e in (sub, one, vec)]
        _same(outs[0], outs[2], "2 workers")
        _same(outs[1], outs[2], "1 worker")
    finally:
        for e in (sub, one, vec):
            e.close()


def test_bad_input_raises_in_the_parent(pair):
    sub, vec = pair(**SHORT)
    sub.reset(seed=0)
    vec.reset(seed=0)
    acts = random_batch(sub, np.random.default_rng(0))
    acts["drone_0"][3, 1] = np.nan  # world 3: the second worker's
    with pytest.raises(ValueError) as sub_err:
        sub.step(acts)
    with pytest.raises(ValueError) as vec_err:
        vec.step(acts)
    assert str(sub_err.value) == str(vec_err.value) and "[3]" in str(sub_err.value)
    acts = random_batch(sub, np.random.default_rng(0))
    acts["rover_0"] = acts["rover_0"][:2]
    with pytest.raises(ValueError, match=r"actions\['rover_0'\] has shape \(2, 2\)"):
        sub.step(acts)
    with pytest.raises(KeyError, match="drone_0"):
        sub.step({"rover_0": acts["rover_0"]})
    with pytest.raises(ValueError, match="2 seeds for 4 worlds"):
        sub.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="seed"):
        sub.reset(seed=-1)
    with pytest.raises(ValueError, match="active"):
        sub.step(random_batch(sub, np.random.default_rng(0)), active=np.ones(N))
    with pytest.raises(TypeError, match="options: cannot be sent"):
        sub.reset(options={"scenario": lambda: None})
    _same(sub.reset(seed=2), vec.reset(seed=2), "usable after refusals")


def test_worker_errors_come_back_with_their_type(pair):
    sub, vec = pair(**SHORT)
    bad = {"scenario": "no-such-scenario"}
    with pytest.raises(ValueError) as vec_err:
        vec.reset(options=bad)
    with pytest.raises(ValueError) as sub_err:
        sub.reset(options=bad)
    assert str(sub_err.value) == str(vec_err.value)
    assert "worker 0" in "".join(sub_err.value.__notes__)
    assert sub.needs_reset
    sub.reset(seed=1)

    # raised in a worker in the middle of a step: an autoreset with a bad layout
    sub.autoreset_options = lambda world: bad
    zeros = {a: np.zeros((N, *sub.single_action_space(a).shape)) for a in sub.possible_agents}
    with pytest.raises(ValueError, match="no-such-scenario"):
        for _ in range(SHORT["max_cycles"] + 1):
            sub.step(zeros)
    assert sub.needs_reset

    # raised by the callable itself (in the parent): the workers are released, then it raises
    def broken(world: int):
        raise LookupError(f"no layout for world {world}")

    sub.autoreset_options = broken
    sub.reset(seed=1)
    with pytest.raises(LookupError, match="no layout for world 0"):
        for _ in range(SHORT["max_cycles"] + 1):
            sub.step(zeros)
    sub.autoreset_options = None
    _same(sub.reset(seed=5), vec.reset(seed=5), "usable again")
    _same(sub.step(zeros), vec.step(zeros), "step again")


def test_killed_worker_raises_not_hangs():
    sub = hetswarm_marl.subproc_vector_env(N, K, **SHORT)
    try:
        sub.reset(seed=0)
        pid = sub.worker_pids[1]
        os.kill(pid, signal.SIGKILL)
        acts = random_batch(sub, np.random.default_rng(0))
        with pytest.raises(RuntimeError, match=rf"worker 1 \(pid {pid}, worlds 2\.\.3\) died"):
            sub.step(acts)
        with pytest.raises(WorkerDied, match="worker 1"):
            sub.reset()
    finally:
        sub.close()
    assert sub.closed and sub.worker_pids == []


class _Interrupt(BaseException):
    """Stands for Ctrl-C in the middle of an exchange."""


def test_interrupted_step_breaks_the_env_and_close_is_clean():
    sub = hetswarm_marl.subproc_vector_env(N, K, **SHORT)
    zeros = {a: np.zeros((N, *sub.single_action_space(a).shape)) for a in sub.possible_agents}

    def interrupt(world: int):
        raise _Interrupt

    sub.reset(seed=0)
    sub.autoreset_options = interrupt
    with pytest.raises(_Interrupt):  # the workers wait for options that never come
        for _ in range(SHORT["max_cycles"] + 1):
            sub.step(zeros)
    with pytest.raises(RuntimeError, match="interrupted"):
        sub.step(zeros)
    sub.close()
    assert sub.exitcodes == [0, 0]


def test_pickle_builds_new_workers():
    import pickle

    sub = hetswarm_marl.subproc_vector_env(2, 2, scenario="failure")
    copy = pickle.loads(pickle.dumps(sub))
    try:
        assert copy.worker_pids != sub.worker_pids and copy.config == sub.config
        _same(copy.reset(seed=4), sub.reset(seed=4), "copy")
    finally:
        sub.close()
        copy.close()


@pytest.mark.parametrize("k", [0, -1, 5, 1.5, True, "2", None])
def test_bad_num_workers(k):
    with pytest.raises(ValueError, match="num_workers"):
        hetswarm_marl.subproc_vector_env(N, k)


def test_bad_arguments_before_any_worker_starts():
    with pytest.raises(ValueError, match="num_envs"):
        hetswarm_marl.subproc_vector_env(0, 1)
    with pytest.raises(ValueError, match="start_method"):
        SubprocVectorEnv(2, 1, start_method="fork")
    with pytest.raises(TypeError, match="unknown env argument"):
        hetswarm_marl.subproc_vector_env(2, 1, n_drone=2)
    with pytest.raises(ValueError, match="render_mode"):
        hetswarm_marl.subproc_vector_env(2, 1, render_mode="rgb_array")


def test_close_is_idempotent():
    sub = hetswarm_marl.subproc_vector_env(2, 2)
    sub.reset(seed=0)
    sub.close()
    sub.close()
    assert sub.closed and sub.needs_reset and sub.worker_pids == []
    assert sub.exitcodes == [0, 0]  # the workers exited when asked, not terminated
    with pytest.raises(RuntimeError, match="closed"):
        sub.reset()
    with pytest.raises(RuntimeError, match="closed"):
        sub.step({})


def test_garbage_collection_closes_quietly():
    import gc

    sub = hetswarm_marl.subproc_vector_env(2, 2)
    pids = sub.worker_pids
    del sub
    gc.collect()
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_single_agent_vec_env_over_workers_equals_in_process():
    """The training stack (``train.vector``) over 2 workers equals it in process: partners
    predicting in batch, suite layouts from the parent's per-world generators, action
    repeat, ends within a decision."""
    from train.config import TrainConfig
    from train.vector import make_batched_vec_env

    raw = {"suite": "failure", "num_envs": N, "mode": "replace", "learner": "rover_0"}
    raw["env"] = {"time_limit_s": 2.6, "action_repeat": 4}
    local = make_batched_vec_env(TrainConfig.from_dict(raw)).venv
    remote = make_batched_vec_env(TrainConfig.from_dict({**raw, "num_workers": K})).venv
    assert isinstance(remote.venv, SubprocVectorEnv)
    try:
        assert remote.observation_space == local.observation_space
        local.seed(7)
        remote.seed(7)
        assert _bits(local.reset()) == _bits(remote.reset())
        rng = np.random.default_rng(0)
        ends = 0
        for step in range(40):
            act = rng.uniform(-1, 1, (N, *local.action_space.shape)).astype(np.float32)
            l_obs, l_rew, l_done, l_info = local.step(act)
            r_obs, r_rew, r_done, r_info = remote.step(act)
            where = f"decision {step}"
            assert _bits(l_obs) == _bits(r_obs) and _bits(l_rew) == _bits(r_rew), where
            assert l_done.tolist() == r_done.tolist(), where
            for i in range(N):
                assert list(l_info[i]) == list(r_info[i]), where
                for key, value in l_info[i].items():
                    assert _bits(value) == _bits(r_info[i][key]), (where, key)
            ends += int(l_done.sum())
        assert ends >= N
    finally:
        local.close()
        remote.close()
    assert remote.venv.closed


def test_train_config_and_cli_take_num_workers():
    from train.cli import parser, resolve_config
    from train.config import TrainConfig

    args = ["--num-envs", "16", "--num-workers", "2", "--mode", "replace"]
    cfg = resolve_config(parser().parse_args(args))
    assert (cfg.num_envs, cfg.num_workers) == (16, 2)
    assert TrainConfig().num_workers == 1
    assert resolve_config(parser().parse_args([])).num_workers == 1
    for bad in (0, 3, 1.5, "2", True):
        with pytest.raises(ValueError, match="num_workers"):
            TrainConfig.from_dict({"num_envs": 2, "mode": "replace", "num_workers": bad})
