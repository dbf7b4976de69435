"""BenchMARL: hetswarm_v0 as a BenchMARL task, and a tiny MAPPO/IPPO/MASAC experiment on it.

BenchMARL tasks wrap TorchRL envs: ``HetSwarmClass.get_env_fun`` returns the raw ParallelEnv
behind TorchRL's ``PettingZooWrapper`` (groups ``drone`` and ``rover``, the global ``state`` for
centralised critics, the env's numeric infos as ``info``). ``HetSwarmTask`` enumerates the
scenario families:

    from benchmarl_task import HetSwarmTask
    task = HetSwarmTask.DYNAMIC.get_task(config={"time_limit_s": 60.0})

BenchMARL 1.5.2 pins ``torchrl<0.12``, so it lives in its own venv
(``bash examples/install_extras.sh benchmarl`` makes ``.venvs/benchmarl``):

    .venvs/benchmarl/bin/python examples/benchmarl_task.py --frames 256 --algorithm mappo
"""

from __future__ import annotations

import argparse
import copy
import functools
import json
import math
import tempfile
import time
from collections.abc import Callable
from typing import Any

from benchmarl.environments.common import Task, TaskClass
from marl_common import make_parallel_env
from torchrl.data import Composite
from torchrl.envs import EnvBase
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

CTRL_HZ = 48  # EnvConfig.sim.ctrl_hz default: the env steps at 48 Hz

DEFAULT_CONFIG: dict[str, Any] = {"time_limit_s": 60.0, "n_drones": 1, "n_rovers": 1}


class HetSwarmClass(TaskClass):
    """BenchMARL task class of hetswarm_v0; the task name is the scenario family."""

    def _config(self) -> dict[str, Any]:
        return {**DEFAULT_CONFIG, **copy.deepcopy(self.config)}

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device
    ) -> Callable[[], EnvBase]:
        # a partial of a module-level function: picklable, for BenchMARL's parallel collection
        return functools.partial(make_with, self.name.lower(), self._config(), seed, device)

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return int(math.ceil(self._config()["time_limit_s"] * CTRL_HZ))

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite({"state": env.observation_spec["state"].clone()})

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    def observation_spec(self, env: EnvBase) -> Composite:
        return _group_entries(env, "observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return _group_entries(env, "info")

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    @staticmethod
    def env_name() -> str:
        return "hetswarm"


def make_with(family: str, cfg: dict[str, Any], seed: int | None, device) -> EnvBase:
    """The TorchRL env of one task (what ``get_env_fun`` returns a factory of)."""
    cfg = dict(cfg)
    base = make_parallel_env(family, cfg.pop("time_limit_s"), **cfg)
    return PettingZooWrapper(env=base, return_state=True, seed=seed, device=device)


def _group_entries(env: EnvBase, key: str) -> Composite:
    spec = env.observation_spec.clone()
    for group in env.group_map:
        for k in list(spec[group].keys()):
            if k != key:
                del spec[group][k]
    del spec["state"]
    return spec


class HetSwarmTask(Task):
    """The hetswarm_v0 tasks: one per scenario family."""

    DYNAMIC = None
    STATIC = None
    FAILURE = None

    @staticmethod
    def associated_class():
        return HetSwarmClass


def build_experiment(args, save_folder: str):
    from benchmarl.algorithms import IppoConfig, MappoConfig, MasacConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    algorithms = {"mappo": MappoConfig, "ippo": IppoConfig, "masac": MasacConfig}
    exp = ExperimentConfig.get_from_yaml()
    exp.sampling_device = exp.train_device = exp.buffer_device = "cpu"
    exp.max_n_frames = args.frames
    exp.max_n_iters = None
    exp.on_policy_collected_frames_per_batch = args.frames_per_batch
    exp.on_policy_n_envs_per_worker = 1
    exp.on_policy_n_minibatch_iters = args.epochs
    exp.on_policy_minibatch_size = args.minibatch
    exp.off_policy_collected_frames_per_batch = args.frames_per_batch
    exp.off_policy_n_envs_per_worker = 1
    exp.off_policy_n_optimizer_steps = args.epochs
    exp.off_policy_train_batch_size = args.minibatch
    exp.off_policy_memory_size = max(1000, args.frames)
    exp.lr = args.lr
    exp.evaluation = False
    exp.render = False
    exp.loggers = []
    exp.create_json = False
    exp.save_folder = save_folder
    exp.checkpoint_interval = 0
    exp.checkpoint_at_end = False

    task = HetSwarmTask[args.scenario.upper()].get_task(
        config={
            "time_limit_s": args.time_limit,
            "n_drones": args.n_drones,
            "n_rovers": args.n_rovers,
        }
    )
    model = MlpConfig.get_from_yaml()
    model.num_cells = [args.hidden, args.hidden]
    return Experiment(
        task=task,
        algorithm_config=algorithms[args.algorithm].get_from_yaml(),
        model_config=model,
        critic_model_config=copy.deepcopy(model),
        seed=args.seed,
        config=exp,
    )


def run(args) -> dict[str, float]:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="benchmarl_hetswarm_") as folder:
        experiment = build_experiment(args, folder)
        print(f"groups: {experiment.group_map}")
        experiment.run()
        stats = {
            "frames": float(experiment.total_frames),
            "iterations": float(experiment.n_iters_performed),
        }
    stats["seconds"] = time.perf_counter() - t0
    print(json.dumps(stats))
    return stats


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", "--budget", type=int, default=256, dest="frames")
    p.add_argument("--frames-per-batch", type=int, default=128)
    p.add_argument("--minibatch", type=int, default=64)
    p.add_argument("--epochs", type=int, default=2, help="minibatch iterations per batch")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--algorithm", choices=["mappo", "ippo", "masac"], default="mappo")
    p.add_argument("--scenario", choices=["dynamic", "static", "failure"], default="dynamic")
    p.add_argument("--time-limit", type=float, default=2.0, help="episode time limit (s)")
    p.add_argument("--n-drones", type=int, default=1)
    p.add_argument("--n-rovers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    return p.parse_args(argv)


def main(argv=None) -> dict[str, float]:
    return run(parse_args(argv))


if __name__ == "__main__":
    main()
