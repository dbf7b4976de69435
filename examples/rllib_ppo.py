"""RLlib (new API stack): multi-agent PPO on hetswarm_v0, one RLModule per agent.

The drone and the rover have different observation and action spaces, so each agent gets its
own module (``MultiRLModuleSpec`` with the module ids ``drone_0`` and ``rover_0``, the agent id
mapped 1:1 to the module id; ``--modules per-type`` shares one module per agent type instead:
``drone``, ``rover``); the env is PettingZoo's ParallelEnv behind RLlib's
``ParallelPettingZooEnv``.

RLlib pins ``gymnasium==1.2.2`` while the project's venv has a newer one, so it lives in its own
venv (``bash examples/install_extras.sh rllib`` makes ``.venvs/rllib``):

    .venvs/rllib/bin/python examples/rllib_ppo.py --iterations 1 --train-batch 256
    # on an existing Ray cluster (hetswarm_marl installed on every node), more env runners:
    .venvs/rllib/bin/python examples/rllib_ppo.py --address auto --num-env-runners 8 \\
        --iterations 100 --train-batch 8000 --time-limit 60
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

AGENT_TYPES = ("drone", "rover")


def env_creator(env_config: dict):
    """RLlib's env factory (runs in every env runner): the ParallelEnv in RLlib's wrapper."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    import hetswarm_marl
    from hetswarm_marl.scenarios import family_config

    cfg = dict(env_config)
    scenario = cfg.pop("scenario", "dynamic")
    time_limit = cfg.pop("time_limit_s", None)
    if time_limit is not None:
        scenario = family_config(scenario, time_limit_s=time_limit)
    return ParallelPettingZooEnv(hetswarm_marl.parallel_env(scenario=scenario, **cfg))


def policy_mapping_fn(agent_id, episode=None, **kwargs):
    """Agent id == module id: every agent has its own module."""
    return agent_id


def type_mapping_fn(agent_id, episode=None, **kwargs):
    """One module per agent type: ``drone_3`` -> ``drone`` (parameter sharing within a type)."""
    return agent_id.split("_")[0]


def build_config(args):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    env_config = {
        "scenario": args.scenario,
        "time_limit_s": args.time_limit,
        "n_drones": args.n_drones,
        "n_rovers": args.n_rovers,
    }
    agents = [f"drone_{i}" for i in range(args.n_drones)]
    agents += [f"rover_{i}" for i in range(args.n_rovers)]
    if args.modules == "per-type":
        modules, mapping = sorted({type_mapping_fn(a) for a in agents}), type_mapping_fn
    else:
        modules, mapping = agents, policy_mapping_fn
    hidden = [args.hidden, args.hidden]
    rollout = "auto" if args.num_env_runners else max(8, args.train_batch // 2)
    return (
        PPOConfig()
        .environment("hetswarm_v0", env_config=env_config)
        .framework("torch")
        .env_runners(
            num_env_runners=args.num_env_runners,
            num_envs_per_env_runner=1,
            rollout_fragment_length=rollout,
            num_cpus_per_env_runner=1,
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=args.train_batch,
            minibatch_size=args.minibatch,
            num_epochs=args.epochs,
            lr=args.lr,
            gamma=0.99,
            lambda_=0.95,
        )
        .multi_agent(policies=set(modules), policy_mapping_fn=mapping)
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={
                    m: RLModuleSpec(model_config=DefaultModelConfig(fcnet_hiddens=hidden))
                    for m in modules
                }
            )
        )
        .debugging(seed=args.seed, log_level="WARN")
    )


def run(args) -> dict:
    import ray
    from ray.tune.registry import register_env

    t0 = time.perf_counter()
    if args.address:
        ray.init(address=args.address)
    else:  # a new local instance (not a stale ray_current_cluster), kept small: shared machine
        ray.init(
            address="local",
            num_cpus=args.num_cpus,
            include_dashboard=False,
            log_to_driver=False,
            object_store_memory=200 * 1024**2,
        )
    try:
        register_env("hetswarm_v0", env_creator)
        algo = build_config(args).build_algo()
        modules = sorted(algo.config.policies)
        print("modules: " + ", ".join(f"{m}: {type(algo.get_module(m)).__name__}" for m in modules))
        stats: dict = {}
        for it in range(args.iterations):
            result = algo.train()
            env_steps = result.get("num_env_steps_sampled_lifetime")
            if env_steps is None:
                env_steps = result.get("env_runners", {}).get("num_env_steps_sampled_lifetime")
            learners = result.get("learners", {})
            stats = {
                "iteration": it + 1,
                "env_steps": int(env_steps or 0),
                "modules_trained": sorted(k for k in learners if k != "__all_modules__"),
                "episode_return_mean": result.get("env_runners", {}).get("episode_return_mean"),
            }
            for m in stats["modules_trained"]:
                loss = learners[m].get("total_loss")
                stats[f"{m}_total_loss"] = None if loss is None else float(loss)
            print(json.dumps(stats, default=str))
        if args.checkpoint:
            print(f"checkpoint: {algo.save_to_path(args.checkpoint)}")
        algo.stop()
    finally:
        ray.shutdown()
    stats["seconds"] = time.perf_counter() - t0
    print(f"done in {stats['seconds']:.1f} s")
    return stats


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--address",
        default=None,
        help="Ray cluster to join ('auto' or host:port); default: start a local one",
    )
    p.add_argument("--num-cpus", type=int, default=2, help="CPUs of the local Ray instance")
    p.add_argument("--num-env-runners", type=int, default=0, help="0: sample in the driver process")
    p.add_argument("--iterations", "--budget", type=int, default=1, dest="iterations")
    p.add_argument("--train-batch", type=int, default=256, help="env steps per iteration")
    p.add_argument("--minibatch", type=int, default=64)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--scenario", default="dynamic", help="scenario family")
    p.add_argument("--time-limit", type=float, default=2.0, help="episode time limit (s)")
    p.add_argument(
        "--modules",
        choices=["per-agent", "per-type"],
        default="per-agent",
        help="one RLModule per agent, or one per agent type (drone, rover)",
    )
    p.add_argument("--n-drones", type=int, default=1)
    p.add_argument("--n-rovers", type=int, default=1)
    p.add_argument("--checkpoint", default=None, help="save the algorithm here at the end")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.checkpoint:
        ckpt = Path(args.checkpoint).expanduser()
        if ckpt.exists() and not ckpt.is_dir():
            p.error(f"--checkpoint {args.checkpoint}: a file exists (nothing was overwritten)")
        if ckpt.is_dir() and any(ckpt.iterdir()):
            p.error(
                f"--checkpoint {args.checkpoint}: a non-empty directory exists "
                "(nothing was overwritten)"
            )
    return args


def main(argv=None) -> dict:
    return run(parse_args(argv))


if __name__ == "__main__":
    main()
