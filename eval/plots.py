"""Choose which episodes to draw and save the figures of a run under ``DIR/figures``."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

from matplotlib.figure import Figure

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


def save_figure(name: str, draw: Callable[[], Figure], path: Path) -> Path | None:
    """Draw and save one figure; a failure is logged with the figure's name, never raised (a
    figure must not cost a run its records or summary)."""
    try:
        return _save(draw(), path)
    except Exception as exc:  # any plotting or file error: the figure is optional
        log.warning("figure %s not written: %s: %s", name, type(exc).__name__, exc)
        log.debug("figure %s traceback", name, exc_info=True)
        return None


def _episode_figures(out: Path, r: dict) -> list[Path | None]:
    path = out / r["trajectory"]
    if not path.exists():
        log.warning("missing trajectory %s; no figure", path)
        return []
    try:
        traj, spec = load_trajectory(path)
    except Exception as exc:  # a damaged trajectory file costs only its figures
        log.warning("figures of %s not written: %s: %s", path.name, type(exc).__name__, exc)
        return []
    title = f"{r['suite']} #{r['index']}: {spec.name} ({r['policies']}; "
    title += f"{r.get('termination_reason')})"
    figures = out / "figures"
    names = (f"{path.stem}_trajectory.png", f"{path.stem}_speed.png")
    return [
        save_figure(
            names[0], lambda: trajectory_figure(spec, traj, title=title), figures / names[0]
        ),
        save_figure(names[1], lambda: speed_figure(traj, title=title), figures / names[1]),
    ]


def write_figures(
    out: Path, tasks: list[EpisodeTask], records: list[dict], rows: list[dict], per_suite: int = 6
) -> list[Path]:
    """Trajectory and speed figures of a few episodes, and success vs speed ratio. Returns the
    files written; a figure that fails is logged by name and skipped."""
    files: list[Path | None] = []
    for r in pick_episodes(records, per_suite):
        files += _episode_figures(out, r)
    ratio_rows = [r for r in rows if "speed_ratio" in r]
    if ratio_rows:
        name = "success_vs_speed_ratio.png"
        files.append(
            save_figure(name, lambda: success_vs_speed_figure(ratio_rows), out / "figures" / name)
        )
    return [f for f in files if f is not None]
