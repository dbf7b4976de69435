"""One evaluation run end to end: tasks -> records (resumable) -> summary -> figures, video."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eval.config import RunConfig
from eval.provenance import record_software
from eval.runner import run
from eval.store import RunLock, check_fresh_or_run, make_out_dir, open_run, sort_records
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
    """Run (or resume) ``cfg`` into ``cfg.out`` and write its summary, then figures and video;
    ``software.json`` records the versions behind the records (``eval.provenance``).

    The run holds ``cfg.out``'s lock throughout (``RunLocked`` if another run holds it). The
    summary is written before any picture, and a picture that fails is logged, never raised.
    """
    out = Path(cfg.out)
    tasks = build_tasks(cfg) if tasks is None else tasks
    identity = cfg.identity()
    check_fresh_or_run(out)  # before the lock file goes into a folder that is not a run's
    make_out_dir(out)
    with RunLock(out):
        open_run(out, identity)
        record_software(out)
        t0 = time.perf_counter()
        ran, records = run(cfg, tasks, out)
        elapsed = time.perf_counter() - t0
        records = sort_records(records)
        rows = summary_rows(records)
        files = write_summary(out, rows)
        files += write_pictures(cfg, out, tasks, records, rows)
    return RunOutcome(out, records, rows, ran, elapsed, tuple(files))


def write_pictures(
    cfg: RunConfig, out: Path, tasks: list[EpisodeTask], records: list[dict], rows: list[dict]
) -> list[Path]:
    """Figures and video as configured; each failure is logged with its name and skipped."""
    files: list[Path] = []
    if cfg.figures:
        try:
            from eval.plots import write_figures

            files += write_figures(out, tasks, records, rows, cfg.max_trajectory_figures)
        except Exception as exc:  # figures are optional: never lose the run over them
            log.warning("figures not written: %s: %s", type(exc).__name__, exc)
            log.debug("figures traceback", exc_info=True)
    if cfg.video and tasks:
        try:
            from eval.video import write_gif

            files.append(write_gif(tasks[0], out / "episode.gif", cfg.n_drones, cfg.n_rovers))
        except Exception as exc:  # as for figures
            log.warning("video episode.gif not written: %s: %s", type(exc).__name__, exc)
            log.debug("video traceback", exc_info=True)
    return files
