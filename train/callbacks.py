"""Callbacks: evaluation on held-out validation seeds (learning curve ``eval.csv`` and its
figure ``learning_curve.png``, best model), and checkpoints that carry their statistics in the
pickle-free ``.npz`` too."""

from __future__ import annotations

import csv
import logging
import shutil
import time
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from agents.model_stats import save_stats
from agents.sb3 import CONFIG_NAME, MODEL_NAME, STATS_NAME, policy_from_config
from train.config import TrainConfig
from train.curve import write_run_curve
from train.envs import make_parallel_env
from train.evaluate import summarize, validate, validation_tasks

log = logging.getLogger(__name__)

CURVE_FIELDS = (
    "timesteps",
    "env_steps",
    "success_rate",
    "ci_low",
    "ci_high",
    "mean_return",
    "mean_steps",
    "n",
    "wall_s",
)


def learned_policy(cfg: TrainConfig, model: Any, stats: Any, env: Any) -> Any:
    """The deployed policy of a model being trained, for ``cfg.learner`` in ``env``: what
    ``load_policy`` builds from the saved run, from the same config
    (``agents.sb3.policy_from_config`` on ``cfg.to_dict()``, which ``config.yaml`` records)."""
    return policy_from_config(model, stats, env, cfg.learner, cfg.to_dict())


def save_model(model: Any, model_path: Path, stats: Any, stats_path: Path) -> None:
    """``model_path`` (SB3 zip) and, with a ``VecNormalize``, its statistics twice:
    ``stats_path`` (.npz, what ``load_policy`` reads; only if it normalises observations, as
    without that there are no observation statistics) and the same name in ``.pkl`` (SB3's
    pickle, read by ``--resume`` and SB3's own tools)."""
    model.save(model_path)
    if stats is not None:
        stats.save(str(stats_path.with_suffix(".pkl")))
        if stats.norm_obs:
            save_stats(stats, stats_path)


class Checkpoints(CheckpointCallback):
    """SB3's checkpoints (model, replay buffer, pickled ``VecNormalize`` for ``--resume``) plus
    ``ckpt_vecnormalize_<n>_steps.npz`` beside each (when observations are normalised)."""

    def _on_step(self) -> bool:
        go_on = super()._on_step()
        stats = self.model.get_vec_normalize_env()
        if self.n_calls % self.save_freq == 0 and stats is not None and stats.norm_obs:
            save_stats(stats, Path(self._checkpoint_path("vecnormalize_", extension="npz")))
        return go_on


class WallClockLimit(BaseCallback):
    """Stop learning after ``minutes`` of wall time (the run then finishes normally)."""

    def __init__(self, minutes: float):
        super().__init__()
        self.deadline = time.monotonic() + 60.0 * minutes

    def _on_step(self) -> bool:
        if time.monotonic() < self.deadline:
            return True
        log.info("wall-clock budget reached at %d steps; finishing the run", self.num_timesteps)
        return False


class CriticWarmup(BaseCallback):
    """PPO with its actor frozen (weights, action std, a recurrent actor's LSTM) until
    ``steps`` learner decisions: the updates of that phase fit only the value function.
    Decided at each rollout's end, from the model's own step count, so a resumed run stays
    in or past the phase alike."""

    def __init__(self, steps: int):
        super().__init__()
        self.steps = steps
        self.frozen: bool | None = None

    def actor_parameters(self) -> list[Any]:
        policy = self.model.policy
        params = list(policy.mlp_extractor.policy_net.parameters())
        params += list(policy.action_net.parameters())
        if getattr(policy, "lstm_actor", None) is not None:  # recurrent_ppo
            params += list(policy.lstm_actor.parameters())
        if isinstance(getattr(policy, "log_std", None), torch.nn.Parameter):
            params.append(policy.log_std)
        return params

    def _set_frozen(self, frozen: bool) -> None:
        if frozen == self.frozen:
            return
        for param in self.actor_parameters():
            param.requires_grad_(not frozen)
        self.frozen = frozen
        log.info(
            "critic warm-up: actor %s at %d steps",
            "frozen" if frozen else "released",
            self.model.num_timesteps,
        )

    def _on_training_start(self) -> None:
        self._set_frozen(self.model.num_timesteps < self.steps)

    def _on_rollout_end(self) -> None:
        self._set_frozen(self.model.num_timesteps < self.steps)

    def _on_training_end(self) -> None:
        self._set_frozen(False)

    def _on_step(self) -> bool:
        return True


def previous_best(path: Path) -> tuple[float, float] | None:
    """Best (success rate, mean return) already in a run's learning curve (resumed runs)."""
    if not path.is_file():
        return None
    with path.open() as f:
        keys = [(float(r["success_rate"]), float(r["mean_return"])) for r in csv.DictReader(f)]
    return max(keys) if keys else None


def previous_env_steps(path: Path) -> int:
    """Env steps reached at the last evaluation of a resumed run (0 for a new run)."""
    if not path.is_file():
        return 0
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return int(float(rows[-1]["env_steps"])) if rows else 0


class HeldOutEval(BaseCallback):
    """Every ``cfg.eval.every`` decisions: success on the validation episodes (``python -m
    eval``'s, run in this process by its runner: ``train.evaluate``), best model saved.
    ``records``: the episode records of the last validation."""

    def __init__(self, cfg: TrainConfig, out: Path):
        super().__init__()
        self.cfg = cfg
        self.out = out
        self.env = make_parallel_env(cfg)
        self.tasks = validation_tasks(cfg, self.env.possible_agents)
        self.records: list[dict] = []
        self.best = previous_best(out / "eval.csv")
        self.env_steps = previous_env_steps(out / "eval.csv")
        """Env steps taken so far (with a gate or repeat, several per decision)."""
        self.t0 = time.time()
        self._last = 0

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        for info in self.locals.get("infos") or ():
            self.env_steps += int(info.get("env_steps", 1))
        every, n = self.cfg.eval.every, self.num_timesteps
        if every and n - self._last >= every and n < self.cfg.steps:  # the end is evaluated
            # by ``runner.finish``, after the last update
            self._last = n
            self.run_eval()
        return True

    def run_eval(self) -> dict[str, float]:
        stats = self.model.get_vec_normalize_env()
        policy = learned_policy(self.cfg, self.model, stats, self.env)
        self.records = validate(self.env, self.tasks, {self.cfg.learner: policy})
        summary = summarize(self.records)
        row = {
            "timesteps": self.num_timesteps,
            "env_steps": self.env_steps,
            "wall_s": round(time.time() - self.t0, 1),
        } | summary
        self._write_row(row)
        for k in ("success_rate", "mean_return", "mean_steps"):
            self.logger.record(f"heldout/{k}", summary[k])
        log.info(
            "eval @%d: success %.2f return %.2f",
            row["timesteps"],
            summary["success_rate"],
            summary["mean_return"],
        )
        key = (summary["success_rate"], summary["mean_return"])
        if self.best is None or key > self.best:
            self.best = key
            self._save(self.out / "best")
        return row

    def _save(self, where: Path) -> None:
        """The model, its statistics and the run's config: a folder that loads on its own
        (``python -m eval --policy AGENT=<run>/best``)."""
        where.mkdir(parents=True, exist_ok=True)
        save_model(
            self.model, where / MODEL_NAME, self.model.get_vec_normalize_env(), where / STATS_NAME
        )
        if (self.out / CONFIG_NAME).is_file():
            shutil.copyfile(self.out / CONFIG_NAME, where / CONFIG_NAME)

    def _write_row(self, row: dict) -> None:
        path = self.out / "eval.csv"
        new = not path.exists()
        with path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CURVE_FIELDS, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)
        write_run_curve(self.out)  # learning_curve.png follows every new row

    def _on_training_end(self) -> None:
        self.env.close()
