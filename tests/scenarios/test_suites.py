"""The paper-dynamic suite is modelled on the paper's 30 dynamic runs."""

from __future__ import annotations

import numpy as np

from hetswarm_marl.scenarios.generator import family_config
from hetswarm_marl.scenarios.suites import get_suite

CRUISE = family_config("dynamic").cruise_speed


def _fastest(spec) -> float:
    return max((ob.motion.speed for ob in spec.obstacles if ob.moving), default=0.0)


def test_paper_dynamic_goes_from_sparse_to_dense_with_some_fast_movers():
    runs = get_suite("paper-dynamic", seed=7)
    assert len(runs) == 30
    counts = np.array([len(s.obstacles) for s in runs])
    movers = np.array([sum(ob.moving for ob in s.obstacles) for s in runs])
    assert counts[:3].max() < counts[-3:].min()  # sparse first, dense last
    assert np.all(np.diff(counts.reshape(10, 3).mean(axis=1)) >= 0)
    assert movers.min() >= 2 and movers.max() == 4
    fast = [s for s in runs if _fastest(s) > CRUISE]
    assert len(fast) == 10  # one run in three has an obstacle faster than the agents
    assert all(s.speed_ratio == 1.5 and s.name.endswith("-fast") for s in fast)
    slow = [s for s in runs if s not in fast]
    assert all(_fastest(s) < CRUISE for s in slow)


def test_paper_dynamic_is_reproducible_and_the_seed_matters():
    a, b = get_suite("paper-dynamic", 6, seed=3), get_suite("paper-dynamic", 6, seed=3)
    assert a == b
    c = get_suite("paper-dynamic", 6, seed=4)
    assert [s.obstacles for s in a] != [s.obstacles for s in c]


def test_dense_dynamic_keeps_the_earlier_suite():
    runs = get_suite("dense-dynamic", 5, seed=0)
    assert min(len(s.obstacles) for s in runs) >= 18  # 12 tall + 8 low, where they fit
    assert all(_fastest(s) < CRUISE for s in runs)
