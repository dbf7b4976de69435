"""Bad input gives clear errors; copies, processes and closing behave; the library is quiet."""

from __future__ import annotations

import copy
import multiprocessing as mp
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import hetswarm_marl

ZERO = {"drone_0": np.zeros(3), "rover_0": np.zeros(2)}


def test_missing_and_unknown_agent_keys_raise_keyerror_naming_them(env):
    with pytest.raises(KeyError, match="rover_0"):
        env.step({"drone_0": np.zeros(3)})
    with pytest.raises(KeyError, match="dron_0"):
        env.step({**ZERO, "dron_0": np.zeros(3)})


def test_wrong_shape_raises_valueerror(env):
    with pytest.raises(ValueError, match="drone_0.*shape"):
        env.step({"drone_0": np.zeros(2), "rover_0": np.zeros(2)})


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_is_rejected_and_env_keeps_working(env, bad):
    before = env.drones[0].read_state()[0]
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step({"drone_0": np.array([bad, 0, 0]), "rover_0": np.zeros(2)})
    assert env.drones[0].read_state()[0] == before  # nothing reached PyBullet
    obs, *_ = env.step(ZERO)
    assert all(np.isfinite(o).all() for o in obs.values())


def test_out_of_range_actions_are_clipped(open_field):
    runs = []
    for scale in (1.0, 50.0):
        e = hetswarm_marl.parallel_env(scenario=open_field)
        e.reset(seed=0)
        for _ in range(20):
            obs, *_ = e.step({"drone_0": np.array([scale, 0, 0]), "rover_0": np.array([scale, 0])})
        runs.append(np.concatenate([obs["drone_0"], obs["rover_0"]]))
        e.close()
    assert np.array_equal(runs[0], runs[1])


def test_step_before_reset_and_after_end_raise_runtimeerror(open_field):
    e = hetswarm_marl.parallel_env(scenario=open_field, max_cycles=2)
    with pytest.raises(RuntimeError, match="reset"):
        e.step(ZERO)
    e.reset(seed=0)
    e.step(ZERO)
    e.step(ZERO)
    assert e.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        e.step(ZERO)
    e.close()


def test_bad_config_values_name_the_field():
    with pytest.raises(ValueError, match="ctrl_hz"):
        hetswarm_marl.parallel_env(sim={"sim_hz": 240, "ctrl_hz": 50})
    with pytest.raises(ValueError, match="n_rovers"):
        hetswarm_marl.parallel_env(n_rovers=0)
    with pytest.raises(TypeError, match="n_drone"):
        hetswarm_marl.parallel_env(n_drone=2)
    with pytest.raises(ValueError, match="scenario"):
        hetswarm_marl.parallel_env(scenario="no-such-scenario")
    with pytest.raises(ValueError, match="rover.*max_sped"):
        hetswarm_marl.parallel_env(rover={"max_sped": 1.0})


def test_unknown_agent_in_space_query_raises_keyerror(env):
    with pytest.raises(KeyError, match="possible|agents"):
        env.action_space("tank_0")


def test_two_envs_in_one_process_stay_independent(open_field):
    a = hetswarm_marl.parallel_env(scenario=open_field)
    b = hetswarm_marl.parallel_env(scenario=open_field)
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(30):
        a.step({"drone_0": np.array([1.0, 0, 0]), "rover_0": np.zeros(2)})
        b.step(ZERO)
    assert a.world.client != b.world.client
    xa = a.drones[0].read_state()[0][0]
    xb = b.drones[0].read_state()[0][0]
    assert xa > 1.2 and xb == pytest.approx(1.0, abs=0.01)
    a.close()
    b.step(ZERO)  # closing one leaves the other working
    b.close()


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copies_are_independent_envs(env, how):
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    twin.reset(seed=0)
    assert twin.world.client != env.world.client
    for _ in range(20):
        twin.step({"drone_0": np.array([0, 1.0, 0]), "rover_0": np.zeros(2)})
    assert env.drones[0].read_state()[0][1] == pytest.approx(0.0, abs=1e-6)
    assert twin.drones[0].read_state()[0][1] > 0.1
    twin.close()


def test_close_twice_is_fine(open_field):
    e = hetswarm_marl.parallel_env(scenario=open_field)
    e.reset(seed=0)
    e.close()
    e.close()
    with pytest.raises(RuntimeError, match="reset"):
        e.step(ZERO)
    e.reset(seed=0)  # a closed env can be reset again: it reconnects
    e.step(ZERO)
    e.close()


SPAWNED_EPISODE = """
import numpy as np
import hetswarm_marl
e = hetswarm_marl.parallel_env(scenario="paper-static-a")
obs, _ = e.reset(seed=0)
for _ in range(10):
    obs, *_ = e.step({"drone_0": np.zeros(3), "rover_0": np.zeros(2)})
q.put(float(obs["drone_0"][2]))
e.close()
"""


def test_env_builds_in_a_spawned_subprocess():
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    # exec is picklable by reference, so the child needs nothing from this test module
    proc = ctx.Process(target=exec, args=(SPAWNED_EPISODE, {"q": q}))
    proc.start()
    proc.join(timeout=120)
    assert proc.exitcode == 0
    assert q.get(timeout=5) == pytest.approx(1.0, abs=0.02)


def test_rgb_array_render_returns_an_image(open_field):
    e = hetswarm_marl.parallel_env(scenario=open_field, render_mode="rgb_array")
    e.reset(seed=0)
    img = e.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 1.0  # not a blank frame
    e.close()


def test_human_render_without_display_is_a_python_error(open_field, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    e = hetswarm_marl.parallel_env(scenario=open_field, render_mode="human")
    with pytest.raises(RuntimeError, match="display"):
        e.reset(seed=0)


def test_library_writes_nothing_to_stdout():
    code = (
        "import hetswarm_marl, numpy as np\n"
        "e = hetswarm_marl.parallel_env(render_mode='rgb_array')\n"
        "e.reset(seed=0)\n"
        "for _ in range(10): e.step({a: e.action_space(a).sample() for a in e.agents})\n"
        "e.render(); e.close()\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout == ""


@pytest.mark.parametrize(
    "bad",
    [
        np.array(["0.1", "0.2", "0.3"]),  # numpy would read these as numbers
        np.array([0.1, 0.0, 0.0], dtype=complex),  # and drop the imaginary part
        [0.1, None, 0.0],
    ],
    ids=["strings", "complex", "none-inside"],
)
def test_non_number_actions_are_refused_not_converted(env, bad):
    before = env.drones[0].read_state()[0]
    with pytest.raises(ValueError, match=r"action of 'drone_0' is not numeric"):
        env.step({"drone_0": bad, "rover_0": np.zeros(2)})
    assert env.drones[0].read_state()[0] == before


def test_numbers_of_any_real_kind_are_actions(env):
    """bool, int, float32, lists of Python numbers (ints past int64 too) are numbers."""
    for drone in ([True, False, 0], np.zeros(3, np.int64), np.zeros(3, np.float32), [10**30, 0, 0]):
        env.step({"drone_0": drone, "rover_0": [0.0, 0]})


def test_config_argument_must_be_an_envconfig():
    with pytest.raises(TypeError, match="config must be an EnvConfig.*got dict"):
        hetswarm_marl.parallel_env(config={"n_drones": 2})


def test_leader_of_a_drone_names_it():
    env = hetswarm_marl.parallel_env()
    with pytest.raises(KeyError, match="'drone_0' is no rover"):
        env.leader_of("drone_0")
    assert env.leader_of("rover_0") == "drone_0"
