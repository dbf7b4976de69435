"""Benchmark: episodes per minute of the expert on a suite with 1 and 2 workers.

    python -m eval.bench [--suite paper-dynamic] [--episodes 12] [--workers 1 2]

Times the episode phase of a run (process start-up included, figures excluded) in a fresh
temporary directory per worker count and prints a table with the scaling efficiency
(rate_w / (w * rate_1)).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from eval.config import RunConfig
from eval.runner import run
from eval.tasks import build_tasks
from hetswarm_marl.scenarios.suites import suite_names


def measure(suite: str, episodes: int, workers: int, seed: int = 0) -> tuple[float, int]:
    """(wall seconds, env steps) for one run of ``episodes`` expert episodes."""
    with tempfile.TemporaryDirectory(prefix="hetswarm-bench-") as tmp:
        cfg = RunConfig(
            suites=(suite,),
            episodes=episodes,
            seed=seed,
            workers=workers,
            out=Path(tmp),
            progress=False,
            figures=False,
        )
        tasks = build_tasks(cfg)
        t0 = time.perf_counter()
        _, records = run(cfg, tasks, Path(tmp))
        wall = time.perf_counter() - t0
    return wall, sum(int(r.get("steps", 0)) for r in records)


def table(results: list[tuple[int, float, int]], episodes: int) -> str:
    base = episodes / results[0][1] * 60.0 / results[0][0]  # per-worker rate of the first entry
    lines = [
        "| workers | wall (s) | episodes/min | env steps/s | scaling efficiency |",
        "|---|---|---|---|---|",
    ]
    for w, wall, steps in results:
        rate = 60.0 * episodes / wall
        lines.append(
            f"| {w} | {wall:.1f} | {rate:.1f} | {steps / wall:.0f} | {rate / (w * base):.2f} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench", description=__doc__.split("\n")[0])
    p.add_argument("--suite", choices=suite_names(), default="paper-dynamic")
    p.add_argument("--episodes", type=int, default=12)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    results = []
    for w in args.workers:
        wall, steps = measure(args.suite, args.episodes, w, args.seed)
        results.append((w, wall, steps))
    print(f"expert on {args.suite}, {args.episodes} episodes, seed {args.seed}")
    print(table(results, args.episodes))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
