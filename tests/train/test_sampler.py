"""Training layouts come from the distribution of the suite a learner is evaluated on."""

from __future__ import annotations

from collections import Counter

import numpy as np

from hetswarm_marl.scenarios.suites import FAILURE_RATIOS, PAPER_DYNAMIC_LEVELS, get_suite
from train.envs import SuiteSampler


def _movers(spec) -> int:
    return sum(ob.moving for ob in spec.obstacles)


def test_paper_dynamic_training_layouts_span_the_suites_densities_and_fast_movers():
    sampler, rng = SuiteSampler("paper-dynamic"), np.random.default_rng(0)
    drawn = [sampler(rng) for _ in range(120)]
    suite = get_suite("paper-dynamic", seed=11)
    # every density level of the suite appears, and nothing outside the suite's range
    levels = Counter(int(s.name.split("-d")[-1].split("-")[0]) for s in drawn)
    assert sorted(levels) == list(range(PAPER_DYNAMIC_LEVELS))
    counts = [len(s.obstacles) for s in drawn]
    suite_counts = [len(s.obstacles) for s in suite]
    assert min(counts) <= np.percentile(suite_counts, 20)
    assert max(counts) >= np.percentile(suite_counts, 80)
    assert {_movers(s) for s in drawn} == {_movers(s) for s in suite}  # 2-4 movers
    # about one in three has a mover faster than the agents, as in the suite
    fast = [s for s in drawn if s.speed_ratio == 1.5]
    assert 0.2 < len(fast) / len(drawn) < 0.47
    assert all(s.name.endswith("-fast") for s in fast)
    # new layouts, not the suite's own
    assert not {s.obstacles for s in drawn} & {s.obstacles for s in suite}


def test_sampler_applies_the_time_limit_and_covers_the_failure_ladder():
    rng = np.random.default_rng(1)
    assert SuiteSampler("paper-dynamic", time_limit_s=12.5)(rng).time_limit_s == 12.5
    failure = SuiteSampler("failure", time_limit_s=20.0)
    drawn = [failure(rng) for _ in range(40)]
    assert {s.speed_ratio for s in drawn} == set(FAILURE_RATIOS)
    assert {s.time_limit_s for s in drawn} == {20.0}


def test_sampler_layouts_follow_the_rng():
    a = SuiteSampler("paper-dynamic")(np.random.default_rng(5))
    b = SuiteSampler("paper-dynamic")(np.random.default_rng(5))
    c = SuiteSampler("paper-dynamic")(np.random.default_rng(6))
    assert a == b and a.obstacles != c.obstacles
