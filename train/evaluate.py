"""Training-time validation on the eval package's path: the episodes ``python -m eval`` builds
for the same suite, episode count and seed, its episode runner and its statistics.

Validation episode ``i`` of a run is episode ``i`` of ``python -m eval --suite SUITE --episodes
N --seed SEED --policy LEARNER=RUN`` (``cfg.suite``, ``cfg.eval.episodes``, ``cfg.eval.seed``;
partners as ``--policy AGENT=PATH``): the same scenario, env seed and team, built by
``eval.policies``. Two things differ by design: the learner is the model being trained (a
policy object, ``agents.sb3.policy_from_config`` on the run's config, which is what
``load_policy`` builds from the saved run), and the return is the training reward's (the env
is ``train.envs.make_parallel_env(cfg)``). ``eval.time_limit_s``, a test setting, shortens
the validation episodes only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from agents.base import Policy
from eval.config import CUSTOM_SUITE, RunConfig
from eval.policies import parse_assignments
from eval.runner import run_in_process
from eval.stats import mean_ci
from eval.summary import summarize as summarize_records
from eval.tasks import EpisodeTask, build_tasks, episode_seed
from hetswarm_marl.scenarios.spec import ScenarioSpec
from train.config import TrainConfig


def validation_assignment(cfg: TrainConfig, agents: Sequence[str]) -> dict[str, str]:
    """agent -> SPEC of the validation team: ``cfg.partners``' paths, the expert elsewhere;
    the learner's entry names its run directory (its policy is given as an object)."""
    partners = [f"{agent}={path}" for agent, path in cfg.partners.items()]
    assignment = parse_assignments(partners, agents)
    assignment[cfg.learner] = cfg.out
    return assignment


def validation_tasks(cfg: TrainConfig, agents: Sequence[str]) -> list[EpisodeTask]:
    """The held-out validation episodes: ``eval.tasks.build_tasks`` of the run's suite with
    ``cfg.eval.episodes`` episodes and run seed ``cfg.eval.seed``."""
    run = RunConfig(
        suites=(cfg.suite,),
        episodes=cfg.eval.episodes,
        seed=cfg.eval.seed,
        policies=tuple(validation_assignment(cfg, agents).items()),
        workers=1,
        progress=False,
        figures=False,
    )
    return with_time_limit(build_tasks(run), cfg.eval.time_limit_s)


def with_time_limit(tasks: list[EpisodeTask], limit: float | None) -> list[EpisodeTask]:
    """``tasks`` with every scenario's time limit set to ``limit`` (None: as they are)."""
    if limit is None:
        return tasks
    return [
        dataclasses.replace(t, scenario=dataclasses.replace(t.scenario, time_limit_s=limit))
        for t in tasks
    ]


def validate(env: Any, tasks: Sequence[EpisodeTask], given: Mapping[str, Policy]) -> list[dict]:
    """The episode records of ``tasks`` on ``env`` in this process, ``given`` standing in for
    their agents (``eval.runner.run_in_process``)."""
    return run_in_process(env, tasks, given)


def summarize(records: Sequence[dict]) -> dict[str, float]:
    """The learning-curve fields of a validation: episodes, successes, success rate with its
    Wilson 95% interval (``eval.summary.summarize``), mean team return and episode length."""
    row = summarize_records(list(records))
    lo, hi = row["success_rate.ci95"]
    return {
        "n": row["episodes"],
        "successes": row["successes"],
        "success_rate": row["success_rate"] or 0.0,
        "ci_low": lo,
        "ci_high": hi,
        "mean_return": _mean([r.get("team_return") for r in records]),
        "mean_steps": _mean([r.get("steps") for r in records]),
    }


def _mean(values: list[Any]) -> float:
    mean = mean_ci(values)[0]
    return 0.0 if mean is None else mean


@dataclass(frozen=True)
class EpisodeResult:
    """One episode of ``evaluate`` (read from its eval record)."""

    scenario: str
    success: bool
    reason: str
    team_return: float
    steps: int
    speed_ratio: float | None

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> EpisodeResult:
        return cls(
            str(record["scenario"]),
            bool(record["success"]),
            str(record["termination_reason"]),
            float(record["team_return"]),
            int(record["steps"]),
            record.get("speed_ratio"),
        )


def evaluate(
    env: Any, policies: Mapping[str, Policy], specs: Sequence[ScenarioSpec], seed: int = 0
) -> list[EpisodeResult]:
    """Episode ``i`` runs ``specs[i]`` with one policy object per agent, through the eval
    runner, with the env seed of episode ``i`` of an eval run seeded ``seed``."""
    names = tuple((agent, type(p).__name__) for agent, p in policies.items())
    tasks = [
        EpisodeTask(CUSTOM_SUITE, i, spec, episode_seed(seed, i), seed, names)
        for i, spec in enumerate(specs)
    ]
    return [EpisodeResult.from_record(r) for r in validate(env, tasks, policies)]
