"""``python -m train.stages RUN``: the learning curve of an imitation run (BC, then DAgger).

Every stage folder of a ``python -m train.imitate`` run (``bc/``, ``dagger-1/``, ... as listed
in its ``imitation.json``) is evaluated with the eval package, as ``python -m eval --suite SUITE
--episodes N --seed SEED --policy LEARNER=RUN/STAGE`` would (the expert drives the other
agents), into ``RUN/validation/SUITE-sSEED/STAGE/`` (an ordinary eval run folder: records, summary,
``software.json``; a stopped run resumes there). The stages' results go to ``RUN/eval.csv``, one
row per stage, against the expert-labelled decisions that stage was trained on (the
demonstrations, then the aggregate after each DAgger round), and ``RUN/learning_curve.png``
draws them with their 95 % Wilson bands (``train.curve``)::

    python -m train.stages runs/imitate-drone14 --episodes 30 --seed 100 --workers 2

``python -m train.imitate --val-episodes N`` runs the same after its last stage. Choose a seed
kept clear of the test seeds you report on: the curve is for watching the run (and choosing a
stage, if you choose one by it), not a held-out result.
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.sb3 import CONFIG_NAME, read_config
from eval.app import execute_run
from eval.config import RunConfig
from eval.policies import PolicyError, parse_assignments
from eval.runner import BackendError
from eval.store import RunMismatch
from eval.tasks import build_tasks
from train.config import LEARNERS
from train.curve import CURVE_NAME, EVAL_NAME, write_run_curve
from train.evaluate import summarize, with_time_limit

log = logging.getLogger("train.stages")

SUMMARY_NAME = "imitation.json"
"""The stage records ``train.imitate`` writes into its output folder."""
VALIDATION_DIR = "validation"
STAGE_COLUMNS = (
    "stage",
    "timesteps",
    "success_rate",
    "ci_low",
    "ci_high",
    "n",
    "successes",
    "rollout_successes",
    "rollout_episodes",
    "beta",
)
"""``eval.csv`` of an imitation run: ``timesteps`` are the expert-labelled decisions the stage
was trained on; ``rollout_*`` the stage's own DAgger rollouts (blank for ``bc``)."""


@dataclass(frozen=True)
class Stage:
    """One stage of an imitation run, as its ``imitation.json`` records it."""

    name: str
    folder: Path
    pairs: int
    """Expert-labelled decisions the stage was trained on."""
    rollout_successes: int | None = None
    rollout_episodes: int | None = None
    beta: float | None = None


def _int_field(record: dict, key: str, where: str) -> int:
    value = record.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{where}: {key!r} must be an integer >= 0, got {value!r:.40}")
    return value


def read_stages(run: Path) -> list[Stage]:
    """The stages of ``run`` in training order; ValueError naming the file and field when
    ``imitation.json`` is missing or malformed, or a stage folder is missing."""
    path = Path(run) / SUMMARY_NAME
    if not path.is_file():
        raise ValueError(f"{path}: no such file (is {run} a python -m train.imitate run?)")
    if path.stat().st_size > 4 << 20:
        raise ValueError(f"{path}: larger than 4 MiB; not an imitation summary")
    try:
        summary = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not JSON: {exc}") from None
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply; not an imitation summary") from None
    records = summary.get("stages") if isinstance(summary, dict) else None
    if not isinstance(records, list) or not records:
        raise ValueError(f"{path}: 'stages' must be a non-empty list")
    return [_stage(Path(run), r, f"{path} stage {i}") for i, r in enumerate(records)]


def _stage(run: Path, record: Any, where: str) -> Stage:
    if not isinstance(record, dict) or not isinstance(record.get("stage"), str):
        raise ValueError(f"{where}: each stage must be a mapping with a 'stage' name")
    name = record["stage"]
    folder = run / name
    if Path(name).name != name or name in ("", ".", "..") or not folder.is_dir():
        raise ValueError(f"{where}: stage folder {folder} not found")
    if name == "bc":
        return Stage(name, folder, _int_field(record, "samples", where))
    return Stage(
        name,
        folder,
        _int_field(record, "aggregated", where),
        _int_field(record, "successes", where),
        _int_field(record, "episodes", where),
        record.get("beta"),
    )


def run_settings(stage: Stage) -> tuple[str, str]:
    """(learner, suite) of a run from its stage's ``config.yaml`` (the run's own is written
    only when the run ends)."""
    path = stage.folder / CONFIG_NAME
    cfg = read_config(path)  # within size, nesting and alias limits
    learner, suite = cfg.get("learner"), cfg.get("suite")
    if learner not in LEARNERS or not isinstance(suite, str):
        raise ValueError(f"{path}: needs 'learner' (one of {LEARNERS}) and 'suite'")
    return learner, suite


@dataclass(frozen=True)
class Validation:
    """The episodes each stage is evaluated on."""

    episodes: int = 30
    seed: int = 100
    workers: int = 1
    suite: str | None = None
    """Default: the run's own suite."""
    time_limit_s: float | None = None
    """Shortens every episode (the DAgger rollouts' limit; None: the suite's own)."""

    def __post_init__(self) -> None:
        for name, low in (("episodes", 1), ("seed", 0), ("workers", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"validation {name} must be an integer >= {low}, got {value!r}")


def validation_dir(run: Path, suite: str, seed: int) -> Path:
    """Where the stages' eval run folders of one suite and seed go."""
    return Path(run) / VALIDATION_DIR / f"{suite}-s{seed}"


def stage_config(stage: Stage, learner: str, suite: str, val: Validation, run: Path) -> RunConfig:
    """The eval run of one stage: ``learner`` = its folder, the expert elsewhere."""
    try:
        team = parse_assignments([f"{learner}={stage.folder}"], LEARNERS)
    except PolicyError as exc:
        raise ValueError(str(exc)) from None
    return RunConfig(
        suites=(suite,),
        episodes=val.episodes,
        seed=val.seed,
        policies=tuple(team.items()),
        out=validation_dir(run, suite, val.seed) / stage.name,
        workers=val.workers,
        progress=False,
        figures=False,
    )


def stage_row(stage: Stage, records: Sequence[dict]) -> dict[str, Any]:
    """One ``eval.csv`` row: the stage's validation success with its Wilson 95 % interval
    (``train.evaluate.summarize``, as the RL runs' validation rows)."""
    row = summarize(records)
    return {
        "stage": stage.name,
        "timesteps": stage.pairs,
        **{k: row[k] for k in ("success_rate", "ci_low", "ci_high", "n", "successes")},
        "rollout_successes": stage.rollout_successes,
        "rollout_episodes": stage.rollout_episodes,
        "beta": stage.beta,
    }


def write_rows(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """``rows`` into ``path`` (``STAGE_COLUMNS``), replacing it atomically."""
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=STAGE_COLUMNS)
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    tmp.replace(path)
    return path


def validate_stages(run: Path, val: Validation = Validation()) -> list[dict[str, Any]]:
    """Evaluate every stage of ``run``; write ``eval.csv`` after each stage (a stopped run
    keeps the rows it has) and ``learning_curve.png``; return the rows."""
    run = Path(run)
    stages = read_stages(run)
    learner, suite = run_settings(stages[0])
    suite = val.suite or suite
    rows: list[dict[str, Any]] = []
    for stage in stages:
        cfg = stage_config(stage, learner, suite, val, run)
        outcome = execute_run(cfg, with_time_limit(build_tasks(cfg), val.time_limit_s))
        rows.append(stage_row(stage, outcome.records))
        write_rows(run / EVAL_NAME, rows)
        log.info(
            "%s: %d/%d on %s seed %d",
            stage.name,
            rows[-1]["successes"],
            rows[-1]["n"],
            suite,
            val.seed,
        )
    write_run_curve(run)
    return rows


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train.stages",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run", type=Path, help="a python -m train.imitate output folder")
    p.add_argument("--episodes", type=int, default=Validation.episodes)
    p.add_argument("--seed", type=int, default=Validation.seed, help="eval run seed")
    p.add_argument("--workers", type=int, default=Validation.workers)
    p.add_argument("--suite", help="default: the run's suite")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    import torch

    torch.set_num_threads(1)
    try:
        val = Validation(args.episodes, args.seed, args.workers, args.suite)
        rows = validate_stages(args.run, val)
    except (ValueError, OSError, RunMismatch, BackendError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for row in rows:
        print(f"{row['stage']:>10}  {row['timesteps']:>8} pairs  {row['successes']}/{row['n']}")
    print(f"{args.run / EVAL_NAME}, {args.run / CURVE_NAME}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
