"""Named scenario suites: lists of concrete scenarios, reproducible from a seed.

- ``paper-static``: the builtin static fields modelled on the paper's cases a-d.
- ``paper-dynamic``: modelled on the paper's 30 dynamic runs: fields from sparse to dense
  (``PAPER_DYNAMIC_LEVELS`` density levels, three runs each), 2-4 moving obstacles; in one run of
  every three one mover is faster than the agents (1.5x their cruise speed, not timed to meet
  them), the kind of obstacle that caused the paper's three failures. Episode ``i`` repeats the
  pattern of ``i % 30``.
- ``dense-dynamic``: the earlier generated suite: every field dense (12 tall + 8 low), 4 movers,
  all slower than the agents.
- ``failure``: a ladder of speed ratios (crossing obstacle 1x-3x the agents' cruise speed),
  episodes spread evenly over the ladder.
- ``smoke``: two short, sparse scenarios for quick checks.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.generator import GeneratorConfig, family_config, generate_scenario
from hetswarm_marl.scenarios.spec import (
    ScenarioSpec,
    check_range,
    check_seed,
    check_value,
    short_repr,
)

FAILURE_RATIOS = (1.0, 1.5, 2.0, 2.5, 3.0)
SUITES = ("paper-static", "paper-dynamic", "dense-dynamic", "failure", "smoke")
PAPER_DYNAMIC_RUNS = 30
PAPER_DYNAMIC_LEVELS = 10
"""Density levels of ``paper-dynamic``: level 0 has 5 tall + 3 low obstacles, level 9 has 12 + 8."""
FAST_MOVER_RATIO = 1.5
"""Speed of ``paper-dynamic``'s fast mover as a multiple of the agents' cruise speed."""
MAX_EPISODES = 1_000_000


def suite_names() -> tuple[str, ...]:
    return SUITES


def get_suite(name: str, episodes: int | None = None, seed: int = 0) -> list[ScenarioSpec]:
    """The suite's scenarios. ``episodes`` defaults to the suite's natural size; episode ``i``
    of a generated suite is drawn from ``np.random.default_rng([seed, i])``."""
    _check_suite_args(name, episodes, seed)
    if name == "paper-static":
        base = [load_builtin(n) for n in builtin_names() if n.startswith("paper-static")]
        n = episodes or len(base)
        return [base[i % len(base)] for i in range(n)]
    if name == "paper-dynamic":
        return [_paper_dynamic(seed, i) for i in range(episodes or PAPER_DYNAMIC_RUNS)]
    if name == "dense-dynamic":
        cfg = family_config("dynamic")
        return [_gen(cfg, seed, i, f"dense-dynamic-{i}") for i in range(episodes or 30)]
    if name == "failure":
        n = episodes or 10 * len(FAILURE_RATIOS)
        out = []
        for i in range(n):
            ratio = FAILURE_RATIOS[i % len(FAILURE_RATIOS)]
            cfg = family_config("failure", speed_ratio=ratio)
            out.append(_gen(cfg, seed, i, f"failure-r{ratio:g}-{i}"))
        return out
    cfg = family_config("dynamic", n_tall=5, n_low=3, n_moving=2)
    return [_gen(cfg, seed, i, f"smoke-{i}") for i in range(episodes or 2)]


def _paper_dynamic(seed: int, i: int) -> ScenarioSpec:
    """Run ``i`` of ``paper-dynamic``: density level ``(i % 30) // 3``; a fast mover when
    ``i % 3 == 2``."""
    level, k = divmod(i % PAPER_DYNAMIC_RUNS, 3)
    rng = np.random.default_rng([seed, i])
    return paper_dynamic_scenario(level, k == 2, rng, f"paper-dynamic-{i}")


def paper_dynamic_config(level: int, **overrides) -> GeneratorConfig:
    """The generator config of ``paper-dynamic``'s density ``level`` (0 sparse ..
    ``PAPER_DYNAMIC_LEVELS - 1`` dense), with overrides (e.g. ``time_limit_s``)."""
    check_range(level, "paper_dynamic_config(): ", "level", 0, PAPER_DYNAMIC_LEVELS - 1)
    density = level / (PAPER_DYNAMIC_LEVELS - 1)
    return family_config(
        "dynamic",
        n_tall=5 + round(7 * density),
        n_low=3 + round(5 * density),
        n_moving=2 + round(2 * density),
        **overrides,
    )


def paper_dynamic_scenario(
    level: int, fast: bool, rng: np.random.Generator, prefix: str, **overrides
) -> ScenarioSpec:
    """A layout of ``paper-dynamic``'s density ``level`` drawn from ``rng``; with ``fast``, its
    first mover runs at ``FAST_MOVER_RATIO`` times the cruise speed. Named
    ``<prefix>-d<level>``, ``-fast`` appended for a fast mover."""
    cfg = paper_dynamic_config(level, **overrides)
    name = f"{prefix}-d{level}" + ("-fast" if fast else "")
    spec = generate_scenario(cfg, rng, name=name)
    return with_fast_mover(spec, FAST_MOVER_RATIO, cfg.cruise_speed) if fast else spec


def sample_paper_dynamic(rng: np.random.Generator, prefix: str, **overrides) -> ScenarioSpec:
    """A fresh layout from ``paper-dynamic``'s distribution (for training): a density level
    drawn uniformly, a fast mover with probability 1/3 (as in one run of every three), then
    the layout, all from ``rng``."""
    level = int(rng.integers(PAPER_DYNAMIC_LEVELS))
    fast = bool(rng.integers(3) == 2)
    return paper_dynamic_scenario(level, fast, rng, prefix, **overrides)


def with_fast_mover(spec: ScenarioSpec, ratio: float, cruise_speed: float) -> ScenarioSpec:
    """``spec`` with its first moving obstacle sped up to ``ratio`` times ``cruise_speed``
    (m/s), recorded as the scenario's ``speed_ratio``. The path it sweeps is unchanged, so the
    generator's clearance checks still hold; only its timing changes."""
    speed = ratio * cruise_speed
    obstacles = list(spec.obstacles)
    for k, ob in enumerate(obstacles):
        if ob.moving:
            obstacles[k] = replace(ob, motion=replace(ob.motion, speed=speed))
            return replace(spec, obstacles=tuple(obstacles), speed_ratio=ratio)
    raise ValueError(f"scenario {spec.name!r} has no moving obstacle to speed up")


def _check_suite_args(name: str, episodes: int | None, seed: int) -> None:
    if not isinstance(name, str) or name not in SUITES:
        raise ValueError(f"unknown suite {short_repr(name)}; valid: {list(SUITES)}")
    if episodes is not None:
        check_value(episodes, int, "episodes", "get_suite(): ")
        check_range(episodes, "get_suite(): ", "episodes", 1, MAX_EPISODES)
    check_seed(seed, "get_suite(): ")


def _gen(cfg, seed: int, i: int, name: str) -> ScenarioSpec:
    return generate_scenario(cfg, np.random.default_rng([seed, i]), name=name)
