"""One training run: build the stack, create or resume the model, learn, save, evaluate."""

from __future__ import annotations

import logging
import platform
from pathlib import Path
from typing import Any

import torch

from agents.sb3 import (
    MODEL_NAME,
    OFF_POLICY,
    STATS_NAME,
    algo_class,
    expert_digest,
    policy_alias,
    stats_for,
)
from train.callbacks import Checkpoints, CriticWarmup, HeldOutEval, WallClockLimit, save_model
from train.config import TrainConfig
from train.envs import make_vec_env
from train.rundir import RunPlan, plan_run, write_config

log = logging.getLogger(__name__)


def record() -> dict[str, Any]:
    """Facts of the run written beside the config (not choices)."""
    import stable_baselines3

    return {
        "expert_digest": expert_digest(),
        "versions": {
            "python": platform.python_version(),
            "torch": str(torch.__version__),
            "stable_baselines3": stable_baselines3.__version__,
        },
    }


def zero_last_layer(model: Any) -> None:
    """Zero the actor's output layer: the untrained residual's mean correction is exactly 0,
    so learning starts from the expert (SAC/TD3: ``actor.mu``, PPO: ``action_net``)."""
    import torch

    policy = model.policy
    layer = policy.action_net if hasattr(policy, "action_net") else policy.actor.mu
    linear = [m for m in layer.modules() if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        linear.weight.zero_()
        linear.bias.zero_()
    target = getattr(policy, "actor_target", None)
    if target is not None:
        target.load_state_dict(policy.actor.state_dict())


def build_model(plan: RunPlan, venv: Any) -> Any:
    """A fresh SB3 model (started from ``cfg.init_from``'s policy if set), or the checkpoint
    of a resumed run bound to ``venv``."""
    cfg = plan.config
    cls = algo_class(cfg.algo)
    if plan.checkpoint is None:
        model = cls(
            policy_alias(cfg.algo),
            venv,
            seed=cfg.seed,
            device="cpu",
            verbose=0,
            **cfg.hyperparameters(),
        )
        if cfg.mode == "residual" and cfg.residual.zero_init:
            zero_last_layer(model)
        if cfg.init_from is not None:
            from agents.imitation.warm_start import init_from_model

            init_from_model(
                model,
                venv,
                cfg.init_from,
                algo=cfg.algo,
                learner=cfg.learner,
                action_repeat=cfg.env.action_repeat,
                history=cfg.env.history,
                history_stride=cfg.env.history_stride,
                leader_trail=cfg.env.leader_trail,
            )
        return model
    model = cls.load(str(plan.checkpoint), env=venv, device="cpu")
    buffer = plan.checkpoint.with_name(
        plan.checkpoint.name.replace("ckpt_", "ckpt_replay_buffer_").replace(".zip", ".pkl")
    )
    if cfg.algo in OFF_POLICY and buffer.is_file():
        model.load_replay_buffer(str(buffer))
    log.info("resuming %s from %s at %d steps", plan.out, plan.checkpoint, model.num_timesteps)
    return model


def train(cfg: TrainConfig, resume: bool = False) -> Path:
    """Run (or resume) training as configured; returns the run directory."""
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure

    torch.set_num_threads(cfg.torch_threads)
    plan = plan_run(cfg, resume)
    out = plan.out
    stats = stats_for(plan.checkpoint, ".pkl") if plan.checkpoint is not None else None
    venv = make_vec_env(cfg, str(stats) if stats else None)
    model = build_model(plan, venv)
    if plan.checkpoint is None:  # only once the model is built: a failed start leaves no run
        write_config(out, cfg, record())
    remaining = cfg.steps - model.num_timesteps
    model.set_logger(configure(str(out / "logs"), ["csv", "tensorboard"]))
    evaluator = HeldOutEval(cfg, out)
    if remaining <= 0:
        log.info("%s already has %d >= %d steps", out, model.num_timesteps, cfg.steps)
        if not (out / MODEL_NAME).is_file():  # stopped before its end: finish it now
            evaluator.init_callback(model)
            finish(model, venv, out, cfg, evaluator)
        venv.close()
        return out
    callbacks = [
        Checkpoints(
            cfg.checkpoint_every,
            str(out / "checkpoints"),
            name_prefix="ckpt",
            save_replay_buffer=cfg.algo in OFF_POLICY,
            save_vecnormalize=True,
        ),
        evaluator,
    ]
    if cfg.critic_warmup:
        callbacks.append(CriticWarmup(cfg.critic_warmup))
    if cfg.max_minutes is not None:
        callbacks.append(WallClockLimit(cfg.max_minutes))
    model.learn(
        remaining,
        callback=CallbackList(callbacks),
        reset_num_timesteps=plan.checkpoint is None,
        progress_bar=cfg.progress_bar,
    )
    finish(model, venv, out, cfg, evaluator)
    return out


def finish(model: Any, venv: Any, out: Path, cfg: TrainConfig, evaluator: HeldOutEval) -> None:
    """Final model, statistics and checkpoint (so a longer resume continues from here)."""
    save_model(model, out / MODEL_NAME, venv, out / STATS_NAME)
    n = model.num_timesteps
    ckpt = out / "checkpoints"
    save_model(model, ckpt / f"ckpt_{n}_steps.zip", venv, ckpt / f"ckpt_vecnormalize_{n}_steps.npz")
    if cfg.algo in OFF_POLICY:
        model.save_replay_buffer(str(out / "checkpoints" / f"ckpt_replay_buffer_{n}_steps.pkl"))
    if cfg.eval.every:
        evaluator.num_timesteps = n
        evaluator.run_eval()
    venv.close()
    log.info("finished %s at %d steps", out, n)
