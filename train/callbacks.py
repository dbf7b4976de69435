"""Callbacks: evaluation on held-out validation seeds (learning curve, best model)."""

from __future__ import annotations

import csv
import dataclasses
import logging
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from agents.sb3 import MODEL_NAME, STATS_NAME, SB3Policy, compose_residual
from train.config import TrainConfig
from train.envs import make_parallel_env, make_team, validation_suite
from train.evaluate import evaluate, summarize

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


def learned_policy(cfg: TrainConfig, model: Any, stats: Any, expert: Any, layout: Any) -> Any:
    """The deployed policy of a model being trained (the composition ``load_policy`` uses);
    ``layout``: the learner's observation layout (read by a gate or threat view)."""
    repeat = cfg.env.action_repeat
    if cfg.mode == "replace":
        return SB3Policy(model, stats, repeat)
    res = dataclasses.asdict(cfg.residual)
    return compose_residual(expert, SB3Policy(model, stats), layout, res, repeat)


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
    """Every ``cfg.eval.every`` decisions: success on the validation suite, best model saved."""

    def __init__(self, cfg: TrainConfig, out: Path):
        super().__init__()
        self.cfg = cfg
        self.out = out
        self.specs = validation_suite(cfg)
        self.env = make_parallel_env(cfg)
        self.team = make_team(cfg, self.env)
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
        team = dict(self.team)
        learner = self.cfg.learner
        team[learner] = learned_policy(
            self.cfg, self.model, stats, self.team[learner], self.env.obs_layout(learner)
        )
        summary = summarize(evaluate(self.env, team, self.specs, seed=self.cfg.eval.seed))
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
        where.mkdir(parents=True, exist_ok=True)
        self.model.save(where / MODEL_NAME)
        stats = self.model.get_vec_normalize_env()
        if stats is not None:
            stats.save(str(where / STATS_NAME))

    def _write_row(self, row: dict) -> None:
        path = self.out / "eval.csv"
        new = not path.exists()
        with path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CURVE_FIELDS, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)

    def _on_training_end(self) -> None:
        self.env.close()
