"""Learning curves: validation success against learner decisions, with 95 % Wilson bands.

Every run draws ``<run>/learning_curve.png`` from its ``<run>/eval.csv`` whenever an evaluation
adds a row (``train.callbacks.HeldOutEval``, the final evaluation included). Several runs on one
figure::

    python -m train.curve runs/a runs/b --out curves.png
    python -m train.curve runs/a/eval.csv --label "SAC, seed 0" --out a.pdf

matplotlib belongs to the ``eval`` extra and is imported only to draw: without it a training run
logs a warning and trains on, and this command exits with an error saying what to install.
"""

from __future__ import annotations

import argparse
import csv
import logging
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eval.stats import wilson

log = logging.getLogger(__name__)

EVAL_NAME = "eval.csv"
CURVE_NAME = "learning_curve.png"
COLUMNS = ("timesteps", "success_rate", "n")
"""The ``eval.csv`` columns a curve reads (decisions, success rate, episodes per point)."""
INSTALL_HINT = "matplotlib is needed to draw learning curves: pip install -e '.[eval]'"
MAX_CSV_BYTES = 16 << 20
"""An ``eval.csv`` is one short row per evaluation; a larger file (a shipped model's is
untrusted) is refused before it is read."""
RL_AXIS = "learner decisions"
IMITATION_AXIS = "expert-labelled decisions trained on (BC, then DAgger)"
"""The x axis of an imitation run's ``eval.csv`` (one with a ``stage`` column, ``train.stages``)."""


@dataclass(frozen=True)
class Curve:
    """One run's validation results, one entry per evaluation."""

    label: str
    decisions: tuple[int, ...]
    successes: tuple[int, ...]
    episodes: tuple[int, ...]
    axis: str = RL_AXIS
    """What ``decisions`` count."""

    @property
    def rates(self) -> list[float]:
        return [k / n if n else 0.0 for k, n in zip(self.successes, self.episodes, strict=True)]

    def band(self) -> tuple[list[float], list[float]]:
        """Lower and upper ends of each point's 95 % Wilson interval."""
        ends = [wilson(k, n) for k, n in zip(self.successes, self.episodes, strict=True)]
        return [lo for lo, _ in ends], [hi for _, hi in ends]


def eval_csv(path: Path) -> Path:
    """``path`` itself if it is a file, else the run directory's ``eval.csv``."""
    return path if path.is_file() else path / EVAL_NAME


def _number(text: str | None, where: str, column: str) -> float:
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{where}: column {column!r} is not a number: {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"{where}: column {column!r} is not finite: {text!r}")
    return value


def _point(row: dict[str, str], where: str) -> tuple[int, int, int]:
    """(decisions, successes, episodes) of one ``eval.csv`` row."""
    decisions = int(_number(row.get("timesteps"), where, "timesteps"))
    rate = _number(row.get("success_rate"), where, "success_rate")
    n = int(_number(row.get("n"), where, "n"))
    if n < 0 or not 0.0 <= rate <= 1.0:
        raise ValueError(f"{where}: success_rate {rate} of n={n} episodes is not a rate")
    return decisions, round(rate * n), n


def read_curve(path: Path, label: str | None = None) -> Curve:
    """The curve in a run directory's ``eval.csv`` (or in that file); ``ValueError`` naming the
    file (and row, column) when it is missing or malformed."""
    path = Path(path)
    csv_path = eval_csv(path)
    if not csv_path.is_file():
        raise ValueError(
            f"{csv_path}: no such file (a run writes {EVAL_NAME} at its first evaluation)"
        )
    if csv_path.stat().st_size > MAX_CSV_BYTES:
        raise ValueError(f"{csv_path}: larger than {MAX_CSV_BYTES} bytes; not a run's eval.csv")
    with csv_path.open(newline="") as f:
        reader = csv.DictReader(f)
        try:
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or ())]
            if missing:
                raise ValueError(
                    f"{csv_path}: missing column(s) {missing}; has {reader.fieldnames}"
                )
            points = [_point(row, f"{csv_path} line {i}") for i, row in enumerate(reader, start=2)]
        except csv.Error as exc:  # e.g. a field over the csv module's size limit
            where = f"{csv_path} line {reader.line_num}"
            raise ValueError(f"{where}: not a run's {EVAL_NAME} ({exc})") from None
    if label is None:
        label = str(csv_path.parent if csv_path.name == EVAL_NAME else csv_path)
    cols = list(zip(*points, strict=True)) if points else [(), (), ()]
    axis = IMITATION_AXIS if "stage" in (reader.fieldnames or ()) else RL_AXIS
    return Curve(label, tuple(cols[0]), tuple(cols[1]), tuple(cols[2]), axis)


def _legend_label(curve: Curve) -> str:
    sizes = sorted(set(curve.episodes))
    if len(sizes) == 1:
        return f"{curve.label} (n={sizes[0]} per point)"
    return curve.label


def figure(curves: Sequence[Curve], title: str = "Learning curve") -> Any:
    """A ``matplotlib.figure.Figure``: each curve's success rate and its Wilson band."""
    from matplotlib.figure import Figure  # the eval extra; imported only to draw

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for curve in curves:
        lo, hi = curve.band()
        (line,) = ax.plot(
            curve.decisions, curve.rates, marker="o", ms=3, label=_legend_label(curve)
        )
        ax.fill_between(curve.decisions, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel(" / ".join(sorted({curve.axis for curve in curves})) or RL_AXIS)
    ax.set_ylabel("validation success (95% Wilson band)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.set_title(title)
    if curves:
        ax.legend(loc="best", fontsize="small")
    return fig


def save_curves(curves: Sequence[Curve], out: Path, title: str = "Learning curve") -> Path:
    """Draw ``curves`` into ``out`` (format from its suffix), replacing it atomically."""
    out = Path(out)
    if out.is_symlink() or (out.exists() and not out.is_file()):
        raise ValueError(f"{out}: exists and is not a regular file; a figure is not written there")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    fmt = out.suffix.lstrip(".").lower() or "png"
    try:
        figure(curves, title).savefig(tmp, format=fmt, dpi=110)
        tmp.replace(out)
    except ValueError as exc:  # an unknown format
        raise ValueError(f"{out}: cannot write this figure: {exc}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return out


def write_run_curve(run: Path) -> Path | None:
    """``<run>/learning_curve.png`` from ``<run>/eval.csv``; a problem is logged as a warning
    and returns None (a figure must never cost a training run)."""
    run = Path(run)
    try:
        curve = read_curve(run, label=run.name)
        if not curve.decisions:
            return None
        return save_curves([curve], run / CURVE_NAME, title=f"Learning curve: {run.name}")
    except ImportError:
        log.warning("%s not written: %s", run / CURVE_NAME, INSTALL_HINT)
    except (OSError, ValueError) as exc:
        log.warning("%s not written: %s", run / CURVE_NAME, exc)
    return None


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train.curve",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("runs", nargs="+", type=Path, help="run directories or eval.csv files")
    p.add_argument("--out", type=Path, required=True, help="figure file (.png, .pdf, .svg)")
    p.add_argument(
        "--label", action="append", help="legend label, once per run (default: the run's path)"
    )
    p.add_argument("--title", default="Learning curve")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.label is not None and len(args.label) != len(args.runs):
        parser().error(f"--label given {len(args.label)} times for {len(args.runs)} runs")
    labels = args.label or [None] * len(args.runs)
    try:
        curves = [read_curve(run, label) for run, label in zip(args.runs, labels, strict=True)]
        empty = [c.label for c in curves if not c.decisions]
        if empty:
            raise ValueError(f"no evaluation rows yet in {empty}")
        out = save_curves(curves, args.out, args.title)
    except ImportError:
        print(f"error: {INSTALL_HINT}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
