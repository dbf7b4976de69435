"""``python -m eval``: evaluate policies on scenario suites (``python -m eval -h``).

python -m eval                                   # expert on the default suite
python -m eval --suite failure --policy rover_0=zero --episodes 10 --workers 2
python -m eval --scenario my_field.yaml --policy drone_0=cbs --policy rover_0=cbs
python -m eval paper                             # the paper's experiments + paper_report.md
"""

from __future__ import annotations

import argparse
import logging
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from eval.app import RunOutcome, execute_run
from eval.config import BACKENDS, DEFAULT_SUITE, RunConfig, default_workers
from eval.policies import PolicyError, parse_assignments, preflight, valid_specs_text
from eval.runner import BackendError
from eval.store import RunMismatch
from eval.summary import overview_table
from eval.tasks import build_tasks
from hetswarm_marl.scenarios.suites import suite_names


def agent_ids(n_drones: int, n_rovers: int) -> list[str]:
    return [f"drone_{i}" for i in range(n_drones)] + [f"rover_{i}" for i in range(n_rovers)]


def add_common(p: argparse.ArgumentParser) -> None:
    """Options shared by the run and ``paper`` commands."""
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=default_workers(),
        help="worker processes (default: all cores)",
    )
    p.add_argument(
        "--backend", choices=BACKENDS, default="local", help="local process pool (default) or ray"
    )
    p.add_argument("--address", help="ray cluster address (with --backend ray)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="skip figures")
    p.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v, -vv)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m eval",
        description="Evaluate policies on HetSwarm scenario suites. "
        "'python -m eval paper' runs the paper's experiments (see 'python -m eval paper -h').",
    )
    p.add_argument(
        "--suite",
        action="append",
        choices=suite_names(),
        metavar="NAME",
        help=f"suite to run, repeatable; one of {', '.join(suite_names())} "
        f"(default {DEFAULT_SUITE} unless --scenario is given)",
    )
    p.add_argument(
        "--scenario",
        nargs="+",
        action="extend",
        default=[],
        metavar="FILE",
        help="scenario files (YAML/JSON) or builtin names, run as the suite 'custom'",
    )
    p.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="AGENT=SPEC",
        help=f"policy of an agent (default expert); SPEC: {valid_specs_text()}",
    )
    p.add_argument("--drones", type=int, default=1, help="number of drones (default 1)")
    p.add_argument("--rovers", type=int, default=1, help="number of rovers (default 1)")
    p.add_argument("--episodes", type=int, help="episodes per suite (default: the suite's size)")
    p.add_argument("--out", type=Path, help="output directory (default runs/eval/<run name>)")
    p.add_argument("--video", action="store_true", help="also write a GIF of the first episode")
    p.add_argument(
        "--trajectory-figures",
        type=int,
        default=6,
        metavar="N",
        help="trajectory figures per suite (default 6)",
    )
    add_common(p)
    return p


def run_name(
    suites: Sequence[str],
    files: Sequence[str],
    assignment: dict[str, str],
    episodes: int | None,
    seed: int,
) -> str:
    specs = set(assignment.values())
    pol = specs.pop() if len(specs) == 1 else "_".join(f"{a}-{s}" for a, s in assignment.items())
    parts = [*suites, *(["custom"] if files else []), re.sub(r"[^\w.-]+", "-", pol)]
    return "_".join(parts) + f"_n{episodes or 'all'}_s{seed}"


def config_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunConfig:
    if args.drones < 1 or args.rovers < 1:
        parser.error("--drones and --rovers must be >= 1")
    if args.episodes is not None and args.episodes < 1:
        parser.error("--episodes must be >= 1")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    agents = agent_ids(args.drones, args.rovers)
    try:
        assignment = parse_assignments(args.policy, agents)
    except PolicyError as exc:
        parser.error(str(exc))
    suites = tuple(dict.fromkeys(args.suite or ([] if args.scenario else [DEFAULT_SUITE])))
    files = tuple(args.scenario)
    out = args.out or Path("runs/eval") / run_name(
        suites, files, assignment, args.episodes, args.seed
    )
    return RunConfig(
        suites=suites,
        scenario_files=files,
        policies=tuple(assignment.items()),
        episodes=args.episodes,
        seed=args.seed,
        n_drones=args.drones,
        n_rovers=args.rovers,
        out=out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
        figures=not args.no_figures,
        video=args.video,
        max_trajectory_figures=args.trajectory_figures,
    )


def setup_logging(verbose: int) -> None:
    level = logging.WARNING - 10 * min(verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")


def report(outcome: RunOutcome) -> str:
    n = len(outcome.records)
    rate = 60.0 * outcome.ran / outcome.elapsed_s if outcome.ran and outcome.elapsed_s else 0.0
    lines = [
        f"{n} episodes in {outcome.out} ({outcome.ran} run now in {outcome.elapsed_s:.1f} s"
        + (f", {rate:.1f} episodes/min" if rate else "")
        + ")",
        "",
        *overview_table([r for r in outcome.rows if r["group"] == "all"]),
        "",
        f"summary: {outcome.out / 'summary.md'} and summary.json; records: episodes.jsonl",
    ]
    figs = [f for f in outcome.files if f.suffix in (".png", ".gif")]
    if figs:
        lines.append(f"figures: {figs[0].parent} ({len(figs)} files)")
    return "\n".join(lines)


def _env_for(cfg: RunConfig, tasks: list):
    import hetswarm_marl

    return hetswarm_marl.parallel_env(
        scenario=tasks[0].scenario, n_drones=cfg.n_drones, n_rovers=cfg.n_rovers
    )


def run_command(argv: Sequence[str]) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(args.verbose)
    cfg = config_from_args(args, parser)
    try:
        tasks = build_tasks(cfg)
    except (ValueError, OSError) as exc:  # unreadable or invalid scenario files
        parser.error(str(exc))
    try:
        preflight(cfg.assignment, lambda: _env_for(cfg, tasks))
    except PolicyError as exc:
        parser.error(str(exc))
    try:
        outcome = execute_run(cfg, tasks)
    except (RunMismatch, BackendError, PolicyError) as exc:
        parser.error(str(exc))
    print(report(outcome))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["paper"]:
        from eval.paper import paper_command

        return paper_command(argv[1:])
    return run_command(argv)
