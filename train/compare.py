"""``python -m train.compare``: the expert vs trained policies on held-out suite episodes, run
and scored by the eval package.

Every named policy runs the episodes of ``python -m eval --suite SUITE --episodes N --seed
SEED`` (``eval.tasks``: scenarios ``get_suite(suite, episodes, seed)``; training layouts come
from the env's own RNG and validation uses another suite seed, so these are never seen in
training), on eval's runner (``--workers`` processes). Each named policy swaps in one trained
agent (``NAME=PATH``) or several (``NAME=PATH+PATH``: e.g. a drone and a rover residual); the
other agents run the expert. The table gives each policy's success with its Wilson interval
and per speed ratio; below it, each policy's paired difference against the expert on the same
episodes with its 95% t interval (``eval.summary.paired_rows``, as ``python -m eval compare``).
Writes ``episodes.jsonl`` (eval's records, each with its policy's name) and ``summary.md`` to
``--out`` and prints the table. ``--out`` is checked before any episode runs: a file, an
unwritable place, or a directory already holding results (these files, or an eval run's
``run.json``) is refused, so nothing written before is replaced.

    python -m train.compare --episodes 100 --seed 0 --policy residual=models/residual-drone
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import torch

from agents.ensemble import is_ensemble, read_ensemble
from agents.sb3 import CONFIG_NAME, read_config, resolve
from eval.cli import MAX_EPISODES, MAX_WORKERS
from eval.config import RunConfig
from eval.policies import PolicyError, parse_assignments, preflight
from eval.runner import execute
from eval.stats import wilson
from eval.store import EPISODES, MANIFEST, check_out_dir, sort_records
from eval.summary import paired_rows
from eval.tasks import build_tasks
from train.config import LEARNERS, SUITES

SUMMARY = "summary.md"
BASELINE = "expert"
"""The name of the all-expert team, the baseline of the paired differences."""


def learner_of(path: str) -> str:
    if is_ensemble(path):
        return read_ensemble(path).learner
    _, cfg_file = resolve(path)
    learner = read_config(cfg_file).get("learner")
    if not isinstance(learner, str):
        raise ValueError(f"{cfg_file}: 'learner' must be an agent name, got {learner!r}")
    return learner


def assignment_of(path: str | None) -> dict[str, str]:
    """agent -> SPEC: the trained policies in ``path`` (``a+b``: several), the expert
    elsewhere; None: the expert team."""
    parts = path.split("+") if path is not None else []
    return parse_assignments([f"{learner_of(p)}={p}" for p in parts], LEARNERS)


def run_policy(assignment: dict[str, str], suite: str, episodes: int, seed: int, workers: int):
    """eval's records of one team on the suite's episodes, in episode order."""
    run = RunConfig(
        suites=(suite,),
        episodes=episodes,
        seed=seed,
        policies=tuple(assignment.items()),
        workers=workers,
        progress=False,
        figures=False,
    )
    return sort_records([result.record for result in execute(build_tasks(run), run)])


def table(named: dict[str, list[dict]], sources: dict[str, str]) -> str:
    ratios = sorted(
        {r["speed_ratio"] for res in named.values() for r in res if r["speed_ratio"] is not None}
    )
    head = ["policy", "source", "n", "success", "95% CI"] + [f"r={x:g}" for x in ratios]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, res in named.items():
        n, k = len(res), sum(bool(r["success"]) for r in res)
        lo, hi = wilson(k, n)
        per = []
        for x in ratios:
            sub = [r for r in res if r["speed_ratio"] == x]
            per.append(f"{sum(bool(r['success']) for r in sub)}/{len(sub)}")
        rate = f"{k / n:.1%}" if n else "-"
        cells = [name, sources[name], str(n), rate, f"[{lo:.1%}, {hi:.1%}]", *per]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def difference_note(named: dict[str, list[dict]]) -> str:
    """Success difference of each policy against the expert on the same episodes, with the
    paired 95% interval (``eval.summary.paired_rows``, group ``all``)."""
    base = named.get(BASELINE)
    if not base:
        return ""
    out = []
    for name, res in named.items():
        if name == BASELINE:
            continue
        rows = [r for r in paired_rows(res, base) if r["group"] == "all"]
        if not rows:
            out.append(f"- {name} - {BASELINE}: no shared episodes")
            continue
        r = rows[0]
        ci = r["success_diff.ci95"]
        interval = f"[{ci[0]:+.1%}, {ci[1]:+.1%}]" if ci else "- (fewer than 2 episodes)"
        out.append(
            f"- {name} - {BASELINE}: {r['success_diff']:+.1%} (paired 95% CI {interval}; "
            f"{r['a_only']} episodes won, {r['b_only']} lost, {r['pairs']} pairs)"
        )
    return "\n".join(out)


def _is_model(path: str) -> bool:
    return (Path(path) / CONFIG_NAME).exists() or Path(path).is_file() or is_ensemble(path)


def parse_policies(p: argparse.ArgumentParser, items: list[str]) -> dict[str, dict[str, str]]:
    """name -> assignment of each ``--policy NAME=PATH[+PATH]`` (``p.error`` if bad)."""
    out = {}
    for item in items:
        name, sep, path = item.partition("=")
        parts = path.split("+") if sep else []
        if not name or not parts or not all(_is_model(x) for x in parts):
            p.error(
                f"--policy expects NAME=PATH (or NAME=PATH+PATH, one trained policy per agent) "
                f"of run or model directories, got {item!r}"
            )
        try:
            learners = [learner_of(x) for x in parts]
        except (ValueError, OSError) as exc:
            p.error(f"--policy {item!r}: {exc}")
        if len(set(learners)) != len(learners):
            p.error(f"--policy {item!r}: two policies for the same agent ({learners})")
        if name in out or name == BASELINE:
            p.error(f"--policy {item!r}: the name {name!r} is taken")
        try:
            out[name] = assignment_of(path)
        except PolicyError as exc:
            p.error(f"--policy {item!r}: {exc}")
    return out


def check_out(out: Path) -> None:
    """``ValueError`` unless ``out`` can take this comparison's files without replacing any
    results (an earlier comparison's, or an eval run's); checked before any episode runs."""
    check_out_dir(out)
    if out.is_dir():
        held = [name for name in (EPISODES, SUMMARY, MANIFEST) if (out / name).exists()]
        if held:
            raise ValueError(
                f"{out} already holds results ({', '.join(held)}); use another --out "
                "directory or move them away"
            )


def write_results(out: Path, text: str, named: dict[str, list[dict]]) -> None:
    """``summary.md`` and ``episodes.jsonl`` into ``out``, each written whole or not at all."""
    out.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps({"policy": name, **r}) + "\n" for name, res in named.items() for r in res]
    for name, body in ((EPISODES, "".join(lines)), (SUMMARY, text)):
        tmp = out / f".{name}.tmp"
        tmp.write_text(body)
        os.replace(tmp, out / name)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m train.compare",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--suite", default="failure", choices=SUITES)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="suite seed (held out from training)")
    p.add_argument("--policy", action="append", default=[], metavar="NAME=PATH")
    p.add_argument("--no-expert", action="store_true")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", help="directory for episodes.jsonl and summary.md")
    args = p.parse_args(argv)
    if not (1 <= args.episodes <= MAX_EPISODES and 1 <= args.workers <= MAX_WORKERS):
        p.error(
            f"--episodes must lie in [1, {MAX_EPISODES}] and --workers in [1, {MAX_WORKERS}], "
            f"got {args.episodes} and {args.workers}"
        )
    if args.seed < 0:
        p.error(f"--seed must be >= 0, got {args.seed}")
    if args.out:
        try:
            check_out(Path(args.out))
        except ValueError as exc:
            p.error(f"--out: {exc}")
    teams = {} if args.no_expert else {BASELINE: assignment_of(None)}
    teams |= parse_policies(p, args.policy)
    sources = {BASELINE: "agents.expert"} | dict(x.partition("=")[::2] for x in args.policy)
    torch.set_num_threads(1)
    from train.envs import make_parallel_env

    try:
        for assignment in teams.values():
            preflight(assignment, make_parallel_env)
    except PolicyError as exc:
        p.error(str(exc))
    named = {
        name: run_policy(a, args.suite, args.episodes, args.seed, args.workers)
        for name, a in teams.items()
    }
    text = (
        f"suite {args.suite}, {args.episodes} episodes, suite seed {args.seed}\n\n"
        + table(named, sources)
        + "\n\n"
        + difference_note(named)
        + "\n"
    )
    print(text)
    if args.out:
        write_results(Path(args.out), text, named)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
