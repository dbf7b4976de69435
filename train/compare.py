"""``python -m train.compare``: the expert vs trained policies on held-out suite seeds.

Every policy is evaluated on the same scenarios (``get_suite(suite, episodes, seed)``; training
layouts come from the env's own RNG and validation uses another suite seed, so these are
never seen in training). Each named policy swaps in one trained agent (``NAME=PATH``) or several
(``NAME=PATH+PATH``: e.g. a drone and a rover residual); the other agents run the expert.
Writes ``episodes.jsonl`` and ``summary.md`` to ``--out`` and prints the table.

    python -m train.compare --episodes 100 --seed 0 --policy residual=models/residual-drone
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
from pathlib import Path

import torch

from agents.sb3 import CONFIG_NAME, read_config, resolve
from train.config import SUITES
from train.evaluate import EpisodeResult, evaluate, summarize


def learner_of(path: str) -> str:
    _, cfg_file = resolve(path)
    return str(read_config(cfg_file)["learner"])


def run_policy(job: tuple[str, str | None, str, int, int]) -> list[EpisodeResult]:
    """Evaluate one named policy (None: the expert team; ``a+b``: several trained agents) on
    the suite."""
    name, path, suite, episodes, seed = job
    torch.set_num_threads(1)
    from agents.expert import make_expert_team
    from agents.sb3 import load_policy
    from hetswarm_marl.scenarios.suites import get_suite
    from train.envs import make_parallel_env

    env = make_parallel_env()
    team = make_expert_team(env)
    for part in path.split("+") if path is not None else ():
        learner = learner_of(part)
        team[learner] = load_policy(part, env, learner)
    results = evaluate(env, team, get_suite(suite, episodes, seed), seed=seed)
    env.close()
    return results


def table(named: dict[str, list[EpisodeResult]], sources: dict[str, str]) -> str:
    ratios = sorted(
        {r.speed_ratio for res in named.values() for r in res if r.speed_ratio is not None}
    )
    head = ["policy", "source", "n", "success", "95% CI"] + [f"r={x:g}" for x in ratios]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, res in named.items():
        s = summarize(res)
        per = []
        for x in ratios:
            sub = [r for r in res if r.speed_ratio == x]
            per.append(f"{sum(r.success for r in sub)}/{len(sub)}")
        lines.append(
            "| "
            + " | ".join(
                [
                    name,
                    sources[name],
                    str(s["n"]),
                    f"{s['success_rate']:.1%}",
                    f"[{s['ci_low']:.1%}, {s['ci_high']:.1%}]",
                    *per,
                ]
            )
            + " |"
        )
    return "\n".join(lines)


def difference_note(named: dict[str, list[EpisodeResult]]) -> str:
    """Success difference of each policy against the expert (paired episodes)."""
    base = named.get("expert")
    if not base:
        return ""
    out = []
    for name, res in named.items():
        if name == "expert":
            continue
        wins = sum(r.success and not b.success for r, b in zip(res, base, strict=True))
        losses = sum(b.success and not r.success for r, b in zip(res, base, strict=True))
        n = len(base)
        diffs = [int(r.success) - int(b.success) for r, b in zip(res, base, strict=True)]
        d = sum(diffs) / n
        sd = (sum((x - d) ** 2 for x in diffs) / max(n - 1, 1)) ** 0.5
        half = 1.96 * sd / n**0.5
        out.append(
            f"- {name} - expert: {d:+.1%} (paired 95% CI [{d - half:+.1%}, "
            f"{d + half:+.1%}]; {wins} episodes won, {losses} lost)"
        )
    return "\n".join(out)


def _is_model(path: str) -> bool:
    return (Path(path) / CONFIG_NAME).exists() or Path(path).is_file()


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
    jobs = [] if args.no_expert else [("expert", None, args.suite, args.episodes, args.seed)]
    for item in args.policy:
        name, sep, path = item.partition("=")
        parts = path.split("+") if sep else []
        if not parts or not all(_is_model(x) for x in parts):
            p.error(
                f"--policy expects NAME=PATH (or NAME=PATH+PATH, one trained policy per agent) "
                f"of run or model directories, got {item!r}"
            )
        learners = [learner_of(x) for x in parts]
        if len(set(learners)) != len(learners):
            p.error(f"--policy {item!r}: two policies for the same agent ({learners})")
        jobs.append((name, path, args.suite, args.episodes, args.seed))
    if args.workers > 1:
        with mp.get_context("spawn").Pool(min(args.workers, len(jobs))) as pool:
            results = pool.map(run_policy, jobs)
    else:
        results = [run_policy(j) for j in jobs]
    named = {j[0]: r for j, r in zip(jobs, results, strict=True)}
    sources = {j[0]: j[1] or "agents.expert" for j in jobs}
    text = (
        f"suite {args.suite}, {args.episodes} episodes, suite seed {args.seed}\n\n"
        + table(named, sources)
        + "\n\n"
        + difference_note(named)
        + "\n"
    )
    print(text)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.md").write_text(text)
        with (out / "episodes.jsonl").open("w") as f:
            for name, res in named.items():
                for r in res:
                    f.write(json.dumps({"policy": name, **dataclasses.asdict(r)}) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
