"""One training run: build the stack, create or resume the model, learn, save, evaluate."""

from __future__ import annotations

import logging
import platform
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agents.sb3 import (
    MODEL_NAME,
    OFF_POLICY,
    STATS_NAME,
    algo_class,
    expert_digest,
    policy_alias,
    read_stats,
    stats_for,
    stats_path,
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


def resumed_vec_env(cfg: TrainConfig, checkpoint: Path) -> Any:
    """The training stack of a resumed run with the checkpoint's normalisation statistics:
    SB3's pickle (``ckpt_vecnormalize_<n>_steps.pkl``) as saved, else the pickle-free
    ``.npz`` beside it restored into a fresh ``VecNormalize``. With neither, a run that
    normalises observations or rewards is refused (fresh statistics would silently change what
    the resumed policy sees); ValueError naming the file if the ``.npz`` is unusable."""
    from stable_baselines3.common.vec_env import VecNormalize

    pkl, npz = stats_for(checkpoint, ".pkl"), stats_for(checkpoint, ".npz")
    if pkl is not None:
        try:
            return make_vec_env(cfg, str(pkl))
        except Exception as exc:  # unpickling errors of every kind
            if npz is None:
                raise ValueError(
                    f"cannot resume from {checkpoint}: cannot read its normalisation "
                    f"statistics {pkl}: {exc!r:.200}"
                ) from exc
            log.warning("cannot read %s (%r); using %s instead", pkl, exc, npz.name)
    if npz is None:
        if cfg.normalize.obs or cfg.normalize.reward:
            raise ValueError(
                f"cannot resume from {checkpoint}: its normalisation statistics are missing "
                f"(neither {stats_path(checkpoint, '.pkl').name} nor "
                f"{stats_path(checkpoint, '.npz').name} in {checkpoint.parent}), and this run "
                "normalises (normalize.obs / normalize.reward); nothing was changed"
            )
        log.info("%s has no statistics file; the run normalises nothing", checkpoint.name)
        return make_vec_env(cfg)
    saved = read_resume_stats(npz, cfg)
    venv = make_vec_env(cfg)
    assert isinstance(venv, VecNormalize)
    want = venv.observation_space.shape
    if saved["obs_mean"].shape != want:
        venv.close()
        raise ValueError(
            f"{npz}: obs_mean has shape {saved['obs_mean'].shape}, the run's observations "
            f"{want}; these are not this run's statistics"
        )
    pairs = [(venv.ret_rms, "ret")] + ([(venv.obs_rms, "obs")] if venv.norm_obs else [])
    for rms, key in pairs:
        rms.mean = saved[f"{key}_mean"].copy()
        rms.var = saved[f"{key}_var"].copy()
        rms.count = float(saved[f"{key}_count"])
    log.info("normalisation statistics of %s restored from %s", checkpoint.name, npz.name)
    return venv


def read_resume_stats(path: Path, cfg: TrainConfig) -> dict[str, np.ndarray]:
    """The running statistics in a ``.npz`` written by ``agents.model_stats.save_stats``, checked
    (``read_stats``, then the count and return fields a resume needs, and the settings against
    the run's ``normalize`` section); ValueError naming the file and the field."""
    obs = read_stats(path)  # names the file and field of anything malformed
    with np.load(path, allow_pickle=False) as z:
        raw = {k: z[k] for k in ("ret_mean", "ret_var", "ret_count", "norm_reward") if k in z}
    if obs.count is None:
        raise ValueError(f"{path}: obs_count is missing, so the statistics cannot be resumed")
    for key in ("ret_mean", "ret_var", "ret_count", "norm_reward"):
        value = raw.get(key)
        if value is None or value.shape != () or value.dtype.kind not in "biuf":
            raise ValueError(f"{path}: {key} must be one number, got {value!r:.40}")
    if not (np.isfinite(raw["ret_mean"]) and np.isfinite(raw["ret_var"])):
        raise ValueError(f"{path}: ret_mean and ret_var must be finite")
    if raw["ret_var"] < 0 or not (np.isfinite(raw["ret_count"]) and raw["ret_count"] > 0):
        raise ValueError(f"{path}: ret_var must be >= 0 and ret_count finite and > 0")
    n = cfg.normalize
    for key, got, want in (
        ("norm_obs", obs.norm_obs, n.obs),
        ("norm_reward", bool(raw["norm_reward"]), n.reward),
        ("clip_obs", obs.clip_obs, float(n.clip_obs)),
    ):
        if got != want:
            raise ValueError(
                f"{path}: {key} is {got}, the run's config says {want}; these are not this "
                "run's statistics"
            )
    return {
        "obs_mean": obs.mean,
        "obs_var": obs.var,
        "obs_count": np.float64(obs.count),
        "ret_mean": np.asarray(raw["ret_mean"], np.float64),
        "ret_var": np.asarray(raw["ret_var"], np.float64),
        "ret_count": np.float64(raw["ret_count"]),
    }


def log_dir(out: Path, steps: int, resumed: bool) -> Path:
    """Where SB3 logs this session: ``logs/``, or for a resumed run ``logs/resumed-at-<steps>``
    (``-2``, ``-3``... when that exists), since SB3 rewrites its ``progress.csv`` from the
    start: an earlier session's log is never replaced."""
    base = out / "logs"
    if not resumed:
        return base
    path, k = base / f"resumed-at-{steps}", 1
    while path.exists():
        k += 1
        path = base / f"resumed-at-{steps}-{k}"
    return path


def train(cfg: TrainConfig, resume: bool = False) -> Path:
    """Run (or resume) training as configured; returns the run directory."""
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure

    torch.set_num_threads(cfg.torch_threads)
    plan = plan_run(cfg, resume)
    out = plan.out
    venv = make_vec_env(cfg) if plan.checkpoint is None else resumed_vec_env(cfg, plan.checkpoint)
    model = build_model(plan, venv)
    if plan.checkpoint is None:  # only once the model is built: a failed start leaves no run
        write_config(out, cfg, record())
    remaining = cfg.steps - model.num_timesteps
    logs = log_dir(out, model.num_timesteps, resumed=plan.checkpoint is not None)
    model.set_logger(configure(str(logs), ["csv", "tensorboard"]))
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
