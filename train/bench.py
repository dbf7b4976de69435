"""``python -m train.bench``: SB3 PPO training speed against raw env speed, in one process.

For each action repeat, the same wrapper stack (single agent, expert partner, Monitor,
VecNormalize) is first stepped with random actions (raw), then trained with PPO for the same
number of env steps. Prints a Markdown table; the ratio is PPO env steps/s / raw env steps/s.
Also reports the bare ParallelEnv (both agents given zero actions, no policies).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from agents.sb3 import algo_class
from train.config import TrainConfig, load_yaml, merge
from train.envs import make_parallel_env, make_vec_env


def bare_env_rate(steps: int, seed: int = 0) -> float:
    """Env steps/s of the ParallelEnv alone (zero actions, resets included)."""
    env = make_parallel_env()
    zero = {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.possible_agents}
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            env.reset()
        env.step(zero)
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def raw_rate(cfg: TrainConfig, decisions: int) -> float:
    """Env steps/s of the full training stack stepped with random actions."""
    venv = make_vec_env(cfg)
    venv.seed(cfg.seed)
    venv.reset()
    rng = np.random.default_rng(cfg.seed)
    shape = (1, *venv.action_space.shape)
    t0 = time.perf_counter()
    for _ in range(decisions):
        venv.step(rng.uniform(-1, 1, shape).astype(np.float32))
    rate = decisions * cfg.env.action_repeat / (time.perf_counter() - t0)
    venv.close()
    return rate


def ppo_rate(cfg: TrainConfig, decisions: int) -> float:
    """Env steps/s of PPO.learn on the same stack (collection and updates)."""
    venv = make_vec_env(cfg)
    model = algo_class("ppo")(
        "MlpPolicy", venv, seed=cfg.seed, device="cpu", **cfg.hyperparameters()
    )
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-* temp directory
    t0 = time.perf_counter()
    model.learn(decisions)
    rate = model.num_timesteps * cfg.env.action_repeat / (time.perf_counter() - t0)
    venv.close()
    return rate


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.bench", description=__doc__)
    p.add_argument("--env-steps", type=int, default=16384, help="env steps per measurement")
    p.add_argument("--repeats", type=int, nargs="+", default=[1, 4])
    p.add_argument("--learner", default="drone_0", choices=("drone_0", "rover_0"))
    p.add_argument("--mode", default="residual", choices=("replace", "residual"))
    p.add_argument("--config", help="training YAML whose PPO settings to use (default: defaults)")
    args = p.parse_args(argv)
    base = load_yaml(args.config) if args.config else {}
    torch.set_num_threads(1)
    rows = [("bare ParallelEnv (zero actions)", "-", bare_env_rate(args.env_steps), None)]
    for k in args.repeats:
        decisions = max(64, args.env_steps // k)
        hyper = base.get("hyper", {})
        n_steps = min(int(hyper.get("n_steps", 2048)), decisions)
        cfg = TrainConfig.from_dict(
            merge(
                base,
                {
                    "algo": "ppo",
                    "mode": args.mode,
                    "learner": args.learner,
                    "progress_bar": False,
                    "env": {"action_repeat": k},
                    "hyper": {
                        **hyper,
                        "n_steps": n_steps,
                        "batch_size": min(int(hyper.get("batch_size", 256)), n_steps),
                    },
                },
            )
        )
        raw = raw_rate(cfg, decisions)
        ppo = ppo_rate(cfg, decisions)
        rows.append((f"{args.mode} {args.learner} stack, random actions", k, raw, None))
        rows.append((f"PPO.learn on that stack ({decisions} decisions)", k, ppo, ppo / raw))
    print("| measurement | action repeat | env steps/s | PPO / raw |")
    print("|---|---|---|---|")
    for name, k, rate, ratio in rows:
        print(f"| {name} | {k} | {rate:,.0f} | {'' if ratio is None else f'{ratio:.2f}'} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
