"""Choose which episodes to draw and save the figures of a run under ``DIR/figures``."""

from __future__ import annotations

import logging
from pathlib import Path

from eval.episode import load_trajectory
from eval.figures import speed_figure, success_vs_speed_figure, trajectory_figure
from eval.tasks import EpisodeTask

log = logging.getLogger(__name__)


def pick_episodes(records: list[dict], per_suite: int) -> list[dict]:
    """Per (suite, policies): the first episode of each distinct scenario, up to ``per_suite``."""
    picked, seen = [], set()
    count: dict[tuple, int] = {}
    for r in records:
        group = (r["suite"], r["policies"])
        if not r.get("trajectory") or (group, r["scenario"]) in seen:
            continue
        if count.get(group, 0) >= per_suite:
            continue
        seen.add((group, r["scenario"]))
        count[group] = count.get(group, 0) + 1
        picked.append(r)
    return picked


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def write_figures(
    out: Path, tasks: list[EpisodeTask], records: list[dict], rows: list[dict], per_suite: int = 6
) -> list[Path]:
    """Trajectory and speed figures of a few episodes, and success vs speed ratio."""
    files = []
    for r in pick_episodes(records, per_suite):
        path = out / r["trajectory"]
        if not path.exists():
            log.warning("missing trajectory %s; no figure", path)
            continue
        traj, spec = load_trajectory(path)
        stem = path.stem
        outcome = r.get("termination_reason")
        title = f"{r['suite']} #{r['index']}: {spec.name} ({r['policies']}; {outcome})"
        files.append(
            _save(
                trajectory_figure(spec, traj, title=title),
                out / "figures" / f"{stem}_trajectory.png",
            )
        )
        files.append(_save(speed_figure(traj, title=title), out / "figures" / f"{stem}_speed.png"))
    ratio_rows = [r for r in rows if "speed_ratio" in r]
    if ratio_rows:
        files.append(
            _save(
                success_vs_speed_figure(ratio_rows), out / "figures" / "success_vs_speed_ratio.png"
            )
        )
    return files
