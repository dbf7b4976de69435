"""``python -m eval``: evaluate policies on scenario suites (``python -m eval -h``).

python -m eval                                   # expert on the default suite
python -m eval --suite failure --policy rover_0=zero --episodes 10 --workers 2
python -m eval --scenario my_field.yaml --policy drone_0=cbs --policy rover_0=cbs
python -m eval --suite paper-static --policy drone_0=cbs:paper --policy rover_0=expert:paper
python -m eval --list-policies                   # SPEC grammar, profiles, parameter names
python -m eval paper                             # the paper's experiments + paper_report.md
python -m eval compare RUN_A RUN_B               # paired difference of two runs' episodes
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import logging
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from eval.app import RunOutcome, execute_run
from eval.config import BACKENDS, DEFAULT_SUITE, RunConfig, default_workers
from eval.fingerprint import DigestError
from eval.policies import (
    PolicyError,
    parse_assignments,
    policy_parameters_text,
    preflight,
    valid_specs_text,
)
from eval.provenance import read_software, software_mismatch
from eval.runner import BackendError
from eval.store import (
    EPISODES,
    RunMismatch,
    check_fresh_or_run,
    check_out_dir,
    read_lines,
    record_problem,
    sort_records,
)
from eval.summary import (
    EPISODE_METRICS,
    overview_table,
    pair_records,
    paired_markdown,
    paired_rows,
)
from eval.tasks import build_tasks
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.scenarios.suites import suite_names

MAX_EPISODES = 100_000
"""Episodes per suite (a bound, so that a typo cannot build millions of tasks)."""
MAX_WORKERS = 256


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
        "'python -m eval paper' runs the paper's experiments (see 'python -m eval paper -h'); "
        "'python -m eval compare DIR_A DIR_B' pairs two runs' episodes.",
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
    p.add_argument(
        "--list-policies",
        action="store_true",
        help="list the policy SPEC grammar, the expert and cbs profiles and their parameter "
        "names, then exit",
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


def check_common(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Reject bad values of the options shared with ``paper`` (before anything is created)."""
    if args.seed < 0:
        parser.error(f"argument --seed: must be >= 0, got {args.seed}")
    if not 1 <= args.workers <= MAX_WORKERS:
        parser.error(f"argument --workers: must lie in [1, {MAX_WORKERS}], got {args.workers}")
    if args.address is not None and args.backend != "ray":
        parser.error("argument --address: only with --backend ray")
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        parser.error(
            "argument --backend: ray is not installed; pip install 'ray[default]' "
            "(the project's [ray] extra)"
        )


def check_out(out: Path, parser: argparse.ArgumentParser) -> None:
    try:
        check_out_dir(out)
    except ValueError as exc:
        parser.error(f"argument --out: {exc}")


def check_team(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Team sizes, checked by the env's own config (one source of truth for the limits)."""
    for flag, field, value in (
        ("--drones", "n_drones", args.drones),
        ("--rovers", "n_rovers", args.rovers),
    ):
        try:
            EnvConfig(**{field: value})
        except (ValueError, TypeError) as exc:
            parser.error(f"argument {flag}: {exc}")


def config_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunConfig:
    """The run's config; every argument is checked here, before anything is created."""
    check_common(args, parser)
    check_team(args, parser)
    if args.episodes is not None and not 1 <= args.episodes <= MAX_EPISODES:
        parser.error(f"argument --episodes: must lie in [1, {MAX_EPISODES}], got {args.episodes}")
    if args.trajectory_figures < 0:
        parser.error(f"argument --trajectory-figures: must be >= 0, got {args.trajectory_figures}")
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
    check_out(out, parser)
    try:
        check_fresh_or_run(out)
    except RunMismatch as exc:
        parser.error(f"argument --out: {exc}")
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
    if args.list_policies:
        print(policy_parameters_text())
        return 0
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
    except (RunMismatch, BackendError, PolicyError, DigestError) as exc:
        parser.error(str(exc))
    print(report(outcome))
    return 0


def _metric_problem(rec: dict) -> str | None:
    """What is wrong with a record's compared numbers (its speed ratio and episode metrics:
    each a finite number or null), or None."""
    for name in ("speed_ratio", *EPISODE_METRICS):
        value = rec.get(name)
        if value is None:
            continue
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            return f"a record whose {name!r} is not a finite number ({str(value)[:40]!r})"
    return None


def read_run(run: Path, parser: argparse.ArgumentParser) -> list[dict]:
    """The finished records of one run directory, read only (an unfinished last line, as in a
    run still writing, is left out, never repaired); ``parser.error`` naming the directory if
    it holds no records, damaged ones, or those of several policy assignments."""
    path = run / EPISODES
    if not path.is_file():
        parser.error(f"{run}: no {EPISODES}; give the output directory of a python -m eval run")
    try:
        lines = read_lines(path)
    except RunMismatch as exc:
        parser.error(str(exc))
    except OSError as exc:
        parser.error(f"{path}: cannot be read ({exc.strerror or exc})")
    records: dict[str, dict] = {}
    for n, line in enumerate(lines, start=1):
        try:
            rec = json.loads(line)
        except (json.JSONDecodeError, RecursionError):
            rec = None
        problem = "not JSON" if rec is None else record_problem(rec) or _metric_problem(rec)
        if problem:
            if n == len(lines):
                continue  # an episode still being written
            parser.error(f"{path}: line {n} is {problem}; the file is damaged")
        if records.setdefault(rec["key"], rec) != rec:
            parser.error(f"{path}: line {n} is another record of episode {rec['key'][:200]!r}")
    assignments = sorted({r["policies"] for r in records.values()})
    if not assignments:
        parser.error(f"{path}: no finished episodes")
    if len(assignments) > 1:
        parser.error(f"{path}: records of {len(assignments)} policy assignments; one expected")
    return sort_records(list(records.values()))


def compare_command(argv: Sequence[str]) -> int:
    """``python -m eval compare DIR_A DIR_B [--pair DIR_A2 DIR_B2 ...]``: the paired difference
    A - B of two runs, or pooled over several pairs of runs (e.g. one pair per run seed)."""
    parser = argparse.ArgumentParser(
        prog="python -m eval compare",
        description="Pair the episodes two python -m eval runs share (same suite, index, "
        "scenario and seed: run both with the same --suite/--scenario, --episodes and --seed) "
        "and print the success difference A - B with its paired 95% interval, per suite and "
        "group, and the same for the episode metrics. --pair adds more pairs of runs (other "
        "run seeds, say) of the same two policy assignments, pooled into one comparison.",
    )
    parser.add_argument("run_a", type=Path, metavar="DIR_A", help="run directory of policy A")
    parser.add_argument("run_b", type=Path, metavar="DIR_B", help="run directory of policy B")
    parser.add_argument(
        "--pair",
        nargs=2,
        type=Path,
        action="append",
        default=[],
        metavar=("DIR_A", "DIR_B"),
        help="another run of A and of B, pooled with the first pair (repeatable)",
    )
    args = parser.parse_args(argv)
    pairs = [(args.run_a, args.run_b), *(tuple(pair) for pair in args.pair)]
    read = {run: read_run(run, parser) for pair in pairs for run in pair}
    for run_a, run_b in pairs:
        if not pair_records(read[run_a], read[run_b]):
            parser.error(
                f"{run_a} and {run_b} share no episodes (same suite, index, scenario and "
                "seed); run both with the same --suite/--scenario, --episodes and --seed"
            )
    a = pooled_runs([run for run, _ in pairs], read, parser)
    b = pooled_runs([run for _, run in pairs], read, parser)
    rows = paired_rows(a, b)
    label_a = f"{_run_names(pairs, 0)} ({a[0]['policies']})"
    label_b = f"{_run_names(pairs, 1)} ({b[0]['policies']})"
    print(paired_markdown(rows, label_a, label_b))
    for run_a, run_b in pairs:
        mismatch = software_mismatch(read_software(run_a), read_software(run_b))
        if mismatch:
            print(
                f"\nNote: {run_a} and {run_b} were made on different software or machines "
                f"({mismatch}); float-level differences alone can flip a learned policy's "
                "episodes."
            )
    return 0


def pooled_runs(
    runs: list[Path], read: dict[Path, list[dict]], parser: argparse.ArgumentParser
) -> list[dict]:
    """The records (``read[run]``) of one side's runs together; ``parser.error`` if they are of
    different policy assignments or two of them hold the same episode."""
    records: dict[str, dict] = {}
    first_policies = None
    for run in runs:
        recs = read[run]
        policies = recs[0]["policies"]
        if first_policies is None:
            first_policies = policies
        elif policies != first_policies:
            parser.error(
                f"{run}: policies {policies!r}, but {runs[0]} has {first_policies!r}; "
                "each side of a pooled comparison is one policy assignment"
            )
        for rec in recs:
            if rec["key"] in records:
                parser.error(
                    f"{run}: episode {rec['key'][:200]!r} is also in another run of this side; "
                    "pool runs of different --seed values"
                )
            records[rec["key"]] = rec
    return sort_records(list(records.values()))


def _run_names(pairs: list[tuple[Path, Path]], side: int) -> str:
    return " + ".join(str(pair[side]) for pair in pairs)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["paper"]:
        from eval.paper import paper_command

        return paper_command(argv[1:])
    if argv[:1] == ["compare"]:
        return compare_command(argv[1:])
    return run_command(argv)
