"""The episodes of a run: one ``EpisodeTask`` per (suite, episode index)."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from eval.config import CUSTOM_SUITE, RunConfig
from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.loader import load_scenario
from hetswarm_marl.scenarios.spec import ScenarioSpec
from hetswarm_marl.scenarios.suites import get_suite
from hetswarm_marl.scenarios.team import expand_team


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run. ``seed`` is derived from (``run_seed``, ``index``) only."""

    suite: str
    index: int
    scenario: ScenarioSpec
    seed: int
    run_seed: int
    policies: tuple[tuple[str, str], ...]

    @property
    def policies_key(self) -> str:
        return ",".join(f"{a}={s}" for a, s in self.policies)

    @property
    def key(self) -> str:
        """Identifies the episode's record (for resuming)."""
        return f"{self.suite}|{self.index}|{self.scenario.name}|{self.seed}|{self.policies_key}"

    @property
    def trajectory_name(self) -> str:
        stem = re.sub(
            r"[^A-Za-z0-9._-]+", "_", f"{self.suite}__{self.index:04d}__{self.scenario.name}"
        )
        return f"{stem}.npz"


def episode_seed(run_seed: int, index: int) -> int:
    """The seed of episode ``index`` of a run seeded ``run_seed`` (independent of workers)."""
    return int(np.random.SeedSequence([run_seed, index]).generate_state(1)[0])


def load_scenario_arg(name: str) -> ScenarioSpec:
    """A scenario file (YAML/JSON) or a builtin scenario name."""
    if name in builtin_names():
        return load_builtin(name)
    try:
        return load_scenario(name)
    except FileNotFoundError as exc:
        raise ValueError(
            f"scenario {name!r}: no such file and not a builtin; builtins: {list(builtin_names())}"
        ) from exc


def suite_scenarios(cfg: RunConfig, suite: str) -> list[ScenarioSpec]:
    if suite != CUSTOM_SUITE:
        return get_suite(suite, cfg.episodes, cfg.seed)
    files = [load_scenario_arg(f) for f in cfg.scenario_files]
    n = cfg.episodes or len(files)
    return [files[i % len(files)] for i in range(n)]


def build_tasks(cfg: RunConfig) -> list[EpisodeTask]:
    """Every episode of the run, in a fixed order."""
    suites = list(cfg.suites) + ([CUSTOM_SUITE] if cfg.scenario_files else [])
    tasks = []
    for suite in suites:
        for i, spec in enumerate(suite_scenarios(cfg, suite)):
            _check_team_fits(spec, cfg, suite, i)
            tasks.append(
                EpisodeTask(suite, i, spec, episode_seed(cfg.seed, i), cfg.seed, cfg.policies)
            )
    return tasks


def _check_team_fits(spec: ScenarioSpec, cfg: RunConfig, suite: str, index: int) -> None:
    """``ValueError`` naming the episode if the run's team cannot be placed in ``spec`` (the
    env would refuse it at that episode's reset, after earlier episodes ran)."""
    if len(spec.drones) == cfg.n_drones and len(spec.rovers) == cfg.n_rovers:
        return
    try:
        expand_team(spec, cfg.n_drones, cfg.n_rovers)
    except ValueError as exc:
        raise ValueError(
            f"{suite} episode {index}: {cfg.n_drones} drones and {cfg.n_rovers} rovers do not "
            f"fit: {exc}"
        ) from None
