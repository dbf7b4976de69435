"""Episode rollouts of a team of policies on fixed scenarios, and success-rate intervals."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from agents.base import Policy
from hetswarm_marl.scenarios.spec import ScenarioSpec


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode."""

    scenario: str
    success: bool
    reason: str
    team_return: float
    steps: int
    speed_ratio: float | None


def run_episode(
    env: Any, policies: Mapping[str, Policy], spec: ScenarioSpec, seed: int
) -> EpisodeResult:
    """Roll out one episode of ``spec`` with one policy per agent (all on raw observations)."""
    obs, _ = env.reset(seed=seed, options={"scenario": spec})
    for p in policies.values():
        p.reset()
    total, steps, infos = 0.0, 0, {}
    while env.agents:
        actions = {a: policies[a].predict(obs[a], deterministic=True)[0] for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        total += float(sum(rewards.values()))
        steps += 1
    reason = next(iter(infos.values()))["termination_reason"]
    return EpisodeResult(spec.name, reason == "goal", str(reason), total, steps, spec.speed_ratio)


def evaluate(
    env: Any, policies: Mapping[str, Policy], specs: Sequence[ScenarioSpec], seed: int = 0
) -> list[EpisodeResult]:
    """Episode ``i`` runs ``specs[i]`` with env seed ``seed + i``."""
    return [run_episode(env, policies, s, seed + i) for i, s in enumerate(specs)]


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize(results: Sequence[EpisodeResult]) -> dict[str, float]:
    """Success rate with its 95% CI, mean team return and episode length."""
    n = len(results)
    k = sum(r.success for r in results)
    lo, hi = wilson_interval(k, n)
    return {
        "n": n,
        "successes": k,
        "success_rate": k / n if n else 0.0,
        "ci_low": lo,
        "ci_high": hi,
        "mean_return": sum(r.team_return for r in results) / max(n, 1),
        "mean_steps": sum(r.steps for r in results) / max(n, 1),
    }
