"""``python -m eval paper``: the paper's experiments and ``paper_report.md`` (measured beside
the paper's figures).

Runs (each a resumable run in its own sub-directory of DIR): the expert on ``paper-static``
(cases a-d), ``paper-dynamic`` (30 episodes), ``failure`` (speed-ratio ladder) and the builtin
dynamic cases (``paper-dynamic-sparse``/``-dense``); CBS on the static and dynamic cases when
``agents.cbs`` is available.

The paper does not publish its layouts; ``CASE_MAPPING`` says which scenario stands for which case.
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from eval.app import RunOutcome, execute_run
from eval.config import CUSTOM_SUITE, RunConfig
from eval.policies import PolicyError, check_spec
from eval.runner import BackendError
from eval.store import RunMismatch

log = logging.getLogger(__name__)

DYNAMIC_CASES = ("paper-dynamic-sparse", "paper-dynamic-dense")
PAPER = {
    "success": (27, 30),
    "deviation": {"a": 0.45, "b": 0.45, "c": 0.45, "d": 0.43},
    "leader": {  # case -> (static length m, static time s, dynamic length m, dynamic time s)
        "a": (8.18, 25.05, 8.02, 25.03),
        "b": (9.11, 25.42, 9.25, 25.87),
    },
    "cbs": {  # case -> rover, CBS 2D, drone, CBS 3D path (m); min distance rover, CBS, drone, CBS
        "1": (9.02, 10.39, 7.86, 7.5, 0.25, 0.73, 0.38, 0.75),
        "2": (12.36, 10.39, 8.18, 7.5, 0.25, 0.72, 0.37, 0.75),
    },
}
CASE_MAPPING = (
    "Table I cases a-d -> `paper-static-a`..`-d`; Table II static a/b -> `paper-static-c`/`-d` "
    '(its text: "environments shown in Fig. c and d"), dynamic a/b -> `paper-dynamic-sparse`/'
    "`-dense`; Table III case 1 (fewer obstacles) / case 2 (dense) -> `paper-static-a`/"
    "`paper-static-c` (same start and goal, as its equal CBS lengths suggest)."
)
TABLE2 = {
    "a": ("paper-static-c", "paper-dynamic-sparse"),
    "b": ("paper-static-d", "paper-dynamic-dense"),
}
TABLE3 = {"1": "paper-static-a", "2": "paper-static-c"}


@dataclass(frozen=True)
class Experiment:
    """One run of the paper report: ``name`` is its sub-directory."""

    name: str
    policy: str
    suites: tuple[str, ...] = ()
    files: tuple[str, ...] = ()
    episodes: int | None = None


def experiments(dynamic_episodes: int, failure_episodes: int | None, cbs: bool) -> list[Experiment]:
    out = [
        Experiment("expert-static", "expert", ("paper-static",)),
        Experiment("expert-dynamic", "expert", ("paper-dynamic",), episodes=dynamic_episodes),
        Experiment("expert-failure", "expert", ("failure",), episodes=failure_episodes),
        Experiment("expert-cases", "expert", files=DYNAMIC_CASES),
    ]
    if cbs:
        out += [
            Experiment("cbs-static", "cbs", ("paper-static",)),
            Experiment("cbs-cases", "cbs", files=DYNAMIC_CASES),
        ]
    return out


def experiment_config(exp: Experiment, base: RunConfig) -> RunConfig:
    agents = [f"drone_{i}" for i in range(base.n_drones)] + [
        f"rover_{i}" for i in range(base.n_rovers)
    ]
    return replace(
        base,
        suites=exp.suites,
        scenario_files=exp.files,
        episodes=exp.episodes,
        policies=tuple((a, exp.policy) for a in agents),
        out=base.out / exp.name,
    )


# ---------------------------------------------------------------------- lookups
def _row(outcome: RunOutcome | None, group: str = "all") -> dict | None:
    if outcome is None:
        return None
    return next((r for r in outcome.rows if r["group"] == group), None)


def _episode(outcome: RunOutcome | None, scenario: str) -> dict | None:
    if outcome is None:
        return None
    return next((r for r in outcome.records if r["scenario"] == scenario), None)


def _val(rec: dict | None, key: str, digits: int = 2) -> str:
    if rec is None:
        return "n/a"
    v = rec.get(key)
    text = "-" if v is None else f"{v:.{digits}f}"
    reason = rec.get("termination_reason")
    return text if reason == "goal" or "termination_reason" not in rec else f"{text} ({reason})"


def _rate(row: dict | None) -> str:
    if row is None:
        return "n/a"
    lo, hi = row["success_rate.ci95"]
    rate = f"{100 * row['success_rate']:.0f}% ({row['successes']}/{row['episodes']})"
    return f"{rate}, 95% CI [{100 * lo:.0f}, {100 * hi:.0f}]%"


# ---------------------------------------------------------------------- sections
def success_section(runs: dict[str, RunOutcome]) -> list[str]:
    k, n = PAPER["success"]
    dynamic = _rate(_row(runs.get("expert-dynamic")))
    lines = [
        "## Success rate",
        "",
        "| experiment | paper | measured |",
        "|---|---|---|",
        f"| dynamic runs (`paper-dynamic`) | {100 * k / n:.0f}% ({k}/{n}) | {dynamic} |",
        f"| static cases (`paper-static`) | - | {_rate(_row(runs.get('expert-static')))} |",
        "",
    ]
    fail = runs.get("expert-failure")
    if fail is not None:
        lines += [
            "Failure ladder (obstacle faster than the agents; the paper's failure cause):",
            "",
            "| speed ratio | success | collisions |",
            "|---|---|---|",
        ]
        for r in fail.rows:
            if "speed_ratio" in r:
                hits = ", ".join(f"{k} x{v}" for k, v in r["collisions"].items()) or "-"
                lines.append(f"| {r['speed_ratio']:g} | {_rate(r)} | {hits} |")
        lines.append("")
    return lines


def deviation_section(runs: dict[str, RunOutcome]) -> list[str]:
    static = runs.get("expert-static")
    lines = [
        "## Table I: rover deviation (m)",
        "",
        "Measured: mean distance of the rover from the drone's route while within 1 m of a "
        "ground obstacle (`rover_0.deviation_near_low_m`); the whole-route mean beside it; "
        "the deviation from the rover's planned (impedance) path when the policy exposes one.",
        "",
        "| case | paper | near ground obstacles | whole route | from planned path |",
        "|---|---|---|---|---|",
    ]
    for case, paper in PAPER["deviation"].items():
        rec = _episode(static, f"paper-static-{case}")
        lines.append(
            f"| {case} | {paper:.2f} | {_val(rec, 'rover_0.deviation_near_low_m')} | "
            f"{_val(rec, 'rover_0.deviation_m')} | {_val(rec, 'rover_0.planned_deviation_m')} |"
        )
    return lines + [""]


def leader_section(runs: dict[str, RunOutcome]) -> list[str]:
    static, cases = runs.get("expert-static"), runs.get("expert-cases")
    lines = [
        "## Table II: leader drone route length (m) and completion time (s)",
        "",
        "| case | scenarios | static length: paper / measured | static time | "
        "dynamic length | dynamic time |",
        "|---|---|---|---|---|---|",
    ]
    for case, (sl, st, dl, dt) in PAPER["leader"].items():
        s_name, d_name = TABLE2[case]
        s, d = _episode(static, s_name), _episode(cases, d_name)
        lines.append(
            f"| {case} | {s_name}, {d_name} | {sl} / {_val(s, 'drone_0.path_length_m')} | "
            f"{st} / {_val(s, 'completion_time_s')} | {dl} / {_val(d, 'drone_0.path_length_m')} | "
            f"{dt} / {_val(d, 'completion_time_s')} |"
        )
    return lines + [""]


def cbs_section(runs: dict[str, RunOutcome], cbs_note: str | None) -> list[str]:
    expert, cbs = runs.get("expert-static"), runs.get("cbs-static")
    lines = ["## Table III: expert vs CBS (path length and minimum obstacle distance, m)", ""]
    if cbs_note:
        lines += [f"CBS not run: {cbs_note}", ""]
    lines += [
        "Each cell: paper / measured.",
        "",
        "| case | scenario | rover | CBS 2D | drone | CBS 3D | min dist rover | CBS 2D | "
        "min dist drone | CBS 3D |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case, p in PAPER["cbs"].items():
        name = TABLE3[case]
        e, c = _episode(expert, name), _episode(cbs, name)
        cells = [
            (p[0], e, "rover_0.path_length_m"),
            (p[1], c, "rover_0.path_length_m"),
            (p[2], e, "drone_0.path_length_m"),
            (p[3], c, "drone_0.path_length_m"),
            (p[4], e, "rover_0.min_clearance_m"),
            (p[5], c, "rover_0.min_clearance_m"),
            (p[6], e, "drone_0.min_clearance_m"),
            (p[7], c, "drone_0.min_clearance_m"),
        ]
        text = " | ".join(f"{v} / {_val(rec, key)}" for v, rec, key in cells)
        lines.append(f"| {case} | {name} | {text} |")
    lines += [
        "",
        "Minimum clearance over all runs (mean of per-episode minima, m):",
        "",
        "| experiment | rover (paper 0.25) | drone (paper 0.38) |",
        "|---|---|---|",
    ]
    for name, out in runs.items():
        row = _row(out)
        lines.append(
            f"| {name} | {_val(row, 'rover_0.min_clearance_m')} | "
            f"{_val(row, 'drone_0.min_clearance_m')} |"
        )
    return lines + [""]


def report_markdown(runs: dict[str, RunOutcome], cbs_note: str | None, seed: int) -> str:
    head = [
        "# Paper report: HetSwarm, measured beside the paper",
        "",
        f"Seed {seed}. Each experiment's records, summary and figures are in its sub-directory "
        f"({', '.join(f'`{n}/`' for n in runs)}). A value followed by a reason in brackets comes "
        "from an episode that did not reach the goal.",
        "",
        "Case mapping (the paper does not publish its layouts): " + CASE_MAPPING,
        "",
    ]
    body = success_section(runs) + deviation_section(runs) + leader_section(runs)
    return "\n".join(head + body + cbs_section(runs, cbs_note))


# ---------------------------------------------------------------------- command
def build_parser() -> argparse.ArgumentParser:
    from eval.cli import add_common

    p = argparse.ArgumentParser(
        prog="python -m eval paper",
        description="Run the paper's experiments and write paper_report.md.",
    )
    p.add_argument("--out", type=Path, help="output directory (default runs/eval/paper_s<seed>)")
    p.add_argument("--dynamic-episodes", type=int, default=30, help="paper-dynamic episodes (30)")
    p.add_argument("--failure-episodes", type=int, help="failure-suite episodes (default: 50)")
    p.add_argument("--no-cbs", action="store_true", help="skip the CBS baseline")
    add_common(p)
    return p


def paper_command(argv: Sequence[str]) -> int:
    from eval.cli import setup_logging

    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(args.verbose)
    out = args.out or Path(f"runs/eval/paper_s{args.seed}")
    cbs_note = "disabled by --no-cbs" if args.no_cbs else None
    if cbs_note is None:
        try:
            check_spec("cbs")
        except PolicyError as exc:
            cbs_note = str(exc)
    base = RunConfig(
        seed=args.seed,
        out=out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
        figures=not args.no_figures,
    )
    runs: dict[str, RunOutcome] = {}
    try:
        for exp in experiments(args.dynamic_episodes, args.failure_episodes, cbs_note is None):
            print(f"== {exp.name}", flush=True)
            runs[exp.name] = execute_run(experiment_config(exp, base))
    except (RunMismatch, BackendError, PolicyError) as exc:
        parser.error(str(exc))
    path = out / "paper_report.md"
    path.write_text(report_markdown(runs, cbs_note, args.seed) + "\n")
    print(path.read_text())
    print(f"report: {path}")
    return 0


__all__ = ["CUSTOM_SUITE", "paper_command", "report_markdown"]
