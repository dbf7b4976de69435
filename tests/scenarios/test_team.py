"""Team expansion: extra drones and rovers start beside the scenario's own, never on top of
another agent, and a team that does not fit is a ValueError naming the agent and scenario."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl import collision_kind_name
from hetswarm_marl.scenarios import (
    AgentSpec,
    Arena,
    ScenarioSpec,
    builtin_names,
    load_builtin,
    validate_scenario,
)
from hetswarm_marl.scenarios.team import expand_team

SPACING_M = 0.7
"""``expand_team``'s default spacing."""

# (seed, drone_0 (start, goal), rover_0 (start, goal), first obstacle's position) of the default
# 1 drone + 1 rover team on the "dynamic" family, recorded before the expansion fix
DEFAULT_TEAM_LAYOUTS = [
    (
        0,
        ((0.7, 0.49306207435723537), (9.3, -0.8287678304500669)),
        ((0.7, -0.006937925642764631), (9.3, -1.328767830450067)),
        (1.8400246258144664, -0.2178303967827495),
    ),
    (
        1,
        ((0.7, 0.04255784892092418), (9.3, 1.6216693067733672)),
        ((0.7, -0.4574421510790758), (9.3, 1.1216693067733672)),
        (4.406525555308838, 1.0877136140850319),
    ),
    (
        2,
        ((0.7, -0.858196316702461), (9.3, -0.725431883709156)),
        ((0.7, -1.358196316702461), (9.3, -1.225431883709156)),
        (2.3327625977949937, 0.9667172056125024),
    ),
]


def _zero_actions(env) -> dict[str, np.ndarray]:
    return {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.agents}


def _assert_apart(agents: tuple[AgentSpec, ...], arena: Arena, label: str) -> None:
    for (i, a), (j, b) in itertools.combinations(enumerate(agents), 2):
        for key in ("start", "goal"):
            d = math.dist(getattr(a, key), getattr(b, key))
            assert d >= SPACING_M - 1e-9, f"{label}: agents {i} and {j} {key}s {d:.3f} m apart"
    for a in agents:
        assert arena.contains(*a.start) and arena.contains(*a.goal), (label, a)


@pytest.mark.parametrize("seed,drone,rover,obstacle", DEFAULT_TEAM_LAYOUTS)
def test_default_team_layouts_are_unchanged(seed, drone, rover, obstacle):
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    try:
        env.reset(seed=seed)
        spec = env.scenario
    finally:
        env.close()
    assert len(spec.drones) == 1 and len(spec.rovers) == 1
    assert (spec.drones[0].start, spec.drones[0].goal) == drone
    assert (spec.rovers[0].start, spec.rovers[0].goal) == rover
    assert spec.obstacles[0].position == obstacle


def test_five_rovers_do_not_collide_at_the_first_step():
    """Once rover_3 and rover_4 started on the same spot and every episode ended at step 1."""
    env = hetswarm_marl.parallel_env(scenario="dynamic", n_rovers=5)
    try:
        for seed in (0, 2, 3):
            env.reset(seed=seed)
            _assert_apart(env.scenario.rovers, env.scenario.arena, f"seed {seed}")
            _, _, terminated, truncated, infos = env.step(_zero_actions(env))
            assert not any(terminated.values()) and not any(truncated.values()), seed
            hit = {a: collision_kind_name(i["collided_with"]) for a, i in infos.items()}
            assert set(hit.values()) == {None}, (seed, hit)
    finally:
        env.close()


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_teams_that_expand_are_spaced_and_valid(name):
    spec = load_builtin(name)
    for n in range(2, 6):  # paper-static-d's diagonal routes hold 5 per kind
        team = expand_team(spec, n, n)
        validate_scenario(team, f"{name} with {n}+{n}")
        _assert_apart(team.drones, spec.arena, f"{name} drones {n}")
        _assert_apart(team.rovers, spec.arena, f"{name} rovers {n}")


def test_a_copy_skips_the_spot_of_another_listed_rover():
    """Two listed rovers 0.7 m apart: the copy of rover_0 must not land on rover_1."""
    spec = ScenarioSpec(
        name="two-rovers",
        drones=(AgentSpec((0.5, 0.0), (9.5, 0.0)),),
        rovers=(AgentSpec((0.5, -0.6), (9.5, -0.6)), AgentSpec((0.5, 0.1), (9.5, 0.1))),
    )
    team = expand_team(spec, 1, 4)
    assert team.rovers[:2] == spec.rovers
    _assert_apart(team.rovers, spec.arena, "two-rovers")
    validate_scenario(team, "two-rovers")


def test_a_team_that_does_not_fit_names_the_agent_and_the_scenario():
    spec = ScenarioSpec(
        name="narrow",
        drones=(AgentSpec((0.5, 0.0), (9.5, 0.0)),),
        rovers=(AgentSpec((0.5, 0.0), (9.5, 0.0)),),
        arena=Arena(y_min=-1.0, y_max=1.0),
    )
    assert len(expand_team(spec, 1, 3).rovers) == 3  # y = 0, +0.7, -0.7 fit
    with pytest.raises(ValueError, match=r"scenario 'narrow': cannot place rover_3 "):
        expand_team(spec, 1, 4)


def test_eight_drones_keep_their_earlier_lanes_on_a_builtin():
    """The eighth drone of paper-static-a sits 0.2 m from the edge (inside the arena), as it
    did before expansion skipped taken spots."""
    team = expand_team(load_builtin("paper-static-a"), 8, 1)
    ys = sorted(round(d.start[1], 6) for d in team.drones)
    assert ys == [-2.8, -2.1, -1.4, -0.7, 0.0, 0.7, 1.4, 2.1]


@pytest.mark.parametrize(
    "args,field",
    [
        ((2, 2, 0.0), "spacing_m"),
        ((2, 2, -0.7), "spacing_m"),
        ((2, 2, math.nan), "spacing_m"),
        ((2.5, 2, 0.7), "n_drones"),
        ((2, 0, 0.7), "n_rovers"),
    ],
)
def test_bad_arguments_are_named(args, field):
    with pytest.raises(ValueError, match=f"scenario 'paper-static-a'.*'{field}'"):
        expand_team(load_builtin("paper-static-a"), *args)
