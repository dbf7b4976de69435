"""Named scenario suites: lists of concrete scenarios, reproducible from a seed.

- ``paper-static``: the builtin static fields modelled on the paper's cases a-d.
- ``paper-dynamic``: generated dynamic fields (moving obstacles slower than the agents), one per
  episode, as in the paper's 30 dynamic runs.
- ``failure``: a ladder of speed ratios (crossing obstacle 1x-3x the agents' cruise speed),
  episodes spread evenly over the ladder.
- ``smoke``: two short, sparse scenarios for quick checks.
"""

from __future__ import annotations

import numpy as np

from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.generator import family_config, generate_scenario
from hetswarm_marl.scenarios.spec import ScenarioSpec

FAILURE_RATIOS = (1.0, 1.5, 2.0, 2.5, 3.0)
SUITES = ("paper-static", "paper-dynamic", "failure", "smoke")


def suite_names() -> tuple[str, ...]:
    return SUITES


def get_suite(name: str, episodes: int | None = None, seed: int = 0) -> list[ScenarioSpec]:
    """The suite's scenarios. ``episodes`` defaults to the suite's natural size; episode ``i``
    of a generated suite is drawn from ``np.random.default_rng([seed, i])``."""
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; valid: {list(SUITES)}")
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if name == "paper-static":
        base = [load_builtin(n) for n in builtin_names() if n.startswith("paper-static")]
        n = episodes or len(base)
        return [base[i % len(base)] for i in range(n)]
    if name == "paper-dynamic":
        cfg = family_config("dynamic")
        return [_gen(cfg, seed, i, f"paper-dynamic-{i}") for i in range(episodes or 30)]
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


def _gen(cfg, seed: int, i: int, name: str) -> ScenarioSpec:
    return generate_scenario(cfg, np.random.default_rng([seed, i]), name=name)
