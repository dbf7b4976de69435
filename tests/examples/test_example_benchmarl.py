"""BenchMARL example: the hetswarm task class, tiny on- and off-policy experiments.

BenchMARL 1.5.2 pins torchrl<0.12, so the example runs in ``.venvs/benchmarl`` (made by
``examples/install_extras.sh benchmarl``); skipped when neither that venv nor BenchMARL is there.
"""

from __future__ import annotations

import pytest

import hetswarm_marl

TASK_CHECK = """
import json
from torchrl.envs.utils import check_env_specs
from benchmarl_task import HetSwarmTask

task = HetSwarmTask.STATIC.get_task(config={"time_limit_s": 0.5, "n_rovers": 2})
env = task.get_env_fun(num_envs=1, continuous_actions=True, seed=0, device="cpu")()
check_env_specs(env)
print(json.dumps({
    "groups": task.group_map(env),
    "max_steps": task.max_steps(env),
    "state": list(task.state_spec(env)["state"].shape),
    "obs": {g: list(task.observation_spec(env)[g, "observation"].shape) for g in env.group_map},
    "act": {g: list(task.action_spec(env)[g, "action"].shape) for g in env.group_map},
    "info": sorted(task.info_spec(env)["rover", "info"].keys()),
}))
"""


@pytest.fixture(scope="module")
def python(interpreter_with):
    return interpreter_with("benchmarl", "benchmarl")


def test_task_class_specs(python, run_python, last_json):
    out = last_json(run_python(python, ["-c", TASK_CHECK], timeout=120).stdout)
    assert out["groups"] == {"drone": ["drone_0"], "rover": ["rover_0", "rover_1"]}
    assert out["max_steps"] == 24
    assert out["obs"] == {"drone": [1, 81], "rover": [2, 86]}
    assert out["act"] == {"drone": [1, 3], "rover": [2, 2]}
    assert out["state"] == [81 + 2 * 86]
    assert out["info"] == sorted(hetswarm_marl.INFO_KEYS)  # the raw env's infos, no adapter


@pytest.mark.parametrize("algorithm", ["mappo", "masac"])
def test_tiny_experiment(python, algorithm, run_python, last_json):
    proc = run_python(
        python, ["benchmarl_task.py", "--algorithm", algorithm, "--frames", "256"], timeout=150
    )
    stats = last_json(proc.stdout)
    assert stats["frames"] == 256
    assert stats["iterations"] == 2
