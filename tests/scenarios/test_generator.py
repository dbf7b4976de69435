"""The seeded generator: reproducible, valid, and with the families' defining properties."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hetswarm_marl.scenarios import family_config, generate_scenario, get_suite, validate_scenario
from hetswarm_marl.scenarios.spec import surface_distance
from hetswarm_marl.scenarios.suites import FAILURE_RATIOS


def test_same_rng_seed_same_scenario_and_other_seed_differs():
    cfg = family_config("dynamic")
    a = generate_scenario(cfg, np.random.default_rng(4))
    b = generate_scenario(cfg, np.random.default_rng(4))
    c = generate_scenario(cfg, np.random.default_rng(5))
    assert a == b and a != c


@pytest.mark.parametrize("family", ["static", "dynamic", "failure"])
def test_generated_scenarios_are_valid_and_dense(family):
    for seed in range(10):
        spec = generate_scenario(family_config(family), np.random.default_rng(seed))
        validate_scenario(spec, f"{family}/{seed}")
        assert len(spec.obstacles) >= 18
        moving = sum(o.moving for o in spec.obstacles)
        assert moving == (0 if family == "static" else 4)


def test_dynamic_obstacles_are_slower_than_agents():
    cfg = family_config("dynamic")
    spec = generate_scenario(cfg, np.random.default_rng(0))
    speeds = [o.motion.speed for o in spec.obstacles if o.moving]
    assert max(speeds) < cfg.cruise_speed


@pytest.mark.parametrize("ratio", [1.5, 3.0])
def test_failure_obstacle_is_faster_and_crosses_the_route_on_time(ratio):
    cfg = family_config("failure", speed_ratio=ratio)
    spec = generate_scenario(cfg, np.random.default_rng(1))
    fast = [o for o in spec.obstacles if o.moving and o.motion.speed > cfg.cruise_speed]
    assert len(fast) == 1 and fast[0].kind == "tall"
    ob = fast[0]
    assert ob.motion.speed == pytest.approx(ratio * cfg.cruise_speed)
    # when the agents (at cruise speed along the route) reach the crossing point, the obstacle
    # is close to it
    s, g = spec.drones[0].start, spec.drones[0].goal
    f = (ob.position[0] - s[0]) / (g[0] - s[0])
    crossing = (s[0] + f * (g[0] - s[0]), s[1] + f * (g[1] - s[1]))
    arrival = f * math.dist(s, g) / cfg.cruise_speed
    assert surface_distance(ob, crossing, arrival) < 0.6


def test_suites_are_reproducible_and_named():
    a = get_suite("failure", episodes=10, seed=3)
    assert a == get_suite("failure", episodes=10, seed=3)
    assert sorted({s.speed_ratio for s in a}) == list(FAILURE_RATIOS)
    assert len(get_suite("paper-dynamic")) == 30
    with pytest.raises(ValueError, match="paper-static"):
        get_suite("paper")


def test_team_expansion_keeps_obstacles_clear():
    spec = generate_scenario(
        family_config("dynamic"), np.random.default_rng(2), n_drones=2, n_rovers=2
    )
    assert len(spec.drones) == 2 and len(spec.rovers) == 2
    validate_scenario(spec, "team")


@pytest.mark.parametrize("family", [{"a": 1}, ["dynamic"], None, 3])
def test_a_family_that_is_no_name_is_refused_naming_the_families(family):
    """An unhashable one raised a bare TypeError (unhashable type)."""
    with pytest.raises(ValueError, match="unknown scenario family .*valid: \\['dynamic'"):
        family_config(family)
