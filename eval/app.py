"""One evaluation run end to end: tasks -> records (resumable) -> summary -> figures, video."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eval.config import RunConfig
from eval.runner import run
from eval.store import open_run, sort_records
from eval.summary import markdown, summary_rows
from eval.tasks import EpisodeTask, build_tasks

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunOutcome:
    """What a run produced. ``ran`` episodes were run now (the rest were already recorded)."""

    out: Path
    records: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    ran: int
    elapsed_s: float
    files: tuple[Path, ...]


def write_summary(out: Path, rows: list[dict], title: str = "Evaluation summary") -> list[Path]:
    (out / "summary.json").write_text(json.dumps(rows, indent=2, allow_nan=False) + "\n")
    (out / "summary.md").write_text(markdown(rows, title) + "\n")
    return [out / "summary.json", out / "summary.md"]


def execute_run(cfg: RunConfig, tasks: list[EpisodeTask] | None = None) -> RunOutcome:
    """Run (or resume) ``cfg`` into ``cfg.out`` and write its summary, figures and video."""
    out = Path(cfg.out)
    tasks = build_tasks(cfg) if tasks is None else tasks
    open_run(out, cfg.identity())
    t0 = time.perf_counter()
    ran, records = run(cfg, tasks, out)
    elapsed = time.perf_counter() - t0
    records = sort_records(records)
    rows = summary_rows(records)
    files = write_summary(out, rows)
    if cfg.figures:
        from eval.plots import write_figures

        files += write_figures(out, tasks, records, rows, cfg.max_trajectory_figures)
    if cfg.video and tasks:
        from eval.video import write_gif

        files.append(write_gif(tasks[0], out / "episode.gif", cfg.n_drones, cfg.n_rovers))
    return RunOutcome(out, records, rows, ran, elapsed, tuple(files))
