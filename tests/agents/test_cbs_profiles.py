"""CBS profiles and overrides: names, typed values, the paper profile's clearance, fallback."""

from __future__ import annotations

import dataclasses
import logging
import math
import re

import numpy as np
import pytest

import hetswarm_marl
from agents.cbs import PlanningError, make_cbs_team
from agents.cbs.bench import clearance
from agents.cbs.profiles import PROFILES, parameter_names, parse_override, resolve_profile
from agents.cbs.team import TeamParams
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.scenarios import AgentSpec, ObstacleSpec
from hetswarm_marl.scenarios.builtin import load_builtin

STATIC_A = load_builtin("paper-static-a")
STATIC_C = load_builtin("paper-static-c")


def _route_clearance(team, agent: str, spec) -> float:
    layer = "air" if agent.startswith("drone") else "ground"
    return clearance(spec, team[agent].route.line.points, layer)


def test_parameter_names_cover_grid_search_tracker_and_team_fields():
    names = parameter_names()
    for name in (
        "grid.resolution",
        "grid.margin",
        "grid.air_margin",
        "cbs.connectivity_2d",
        "cbs.max_nodes",
        "tracker.cruise_speed",
        "rover_separation_m",
        "fallback_step_m",
    ):
        assert name in names, name
    assert "cbs.separation_m" not in names, "set per layer, not a parameter"
    assert names == sorted(names)
    assert PROFILES == ("default", "paper")


@pytest.mark.parametrize(
    ("name", "text", "value"),
    [
        ("grid.resolution", "0.25", 0.25),
        ("grid.resolution", "1", 1.0),
        ("cbs.connectivity_2d", "4", 4),
        ("cbs.corner_cutting", "True", True),
        ("grid.inflate_boundary", "off", False),
        ("grid.z_max", "none", None),
        ("grid.z_max", "2.5", 2.5),
    ],
)
def test_parse_override_converts_by_the_fields_type(name, text, value):
    got = parse_override(name, text)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("grid.res", "0.1", ["grid.res", "did you mean 'grid.resolution'", "tracker.lookahead_m"]),
        ("grid.resolution", "fine", ["grid.resolution", "a number"]),
        ("grid.margin", "nan", ["grid.margin", "finite"]),
        ("cbs.max_nodes", "1.5", ["cbs.max_nodes", "an integer"]),
        ("cbs.corner_cutting", "maybe", ["cbs.corner_cutting", "true or false"]),
    ],
)
def test_bad_overrides_name_the_parameter(name, text, words):
    with pytest.raises(ValueError) as exc:
        parse_override(name, text)
    for word in words:
        assert word in str(exc.value), (word, str(exc.value))


def test_resolve_profile_applies_overrides_and_checks_values():
    p = resolve_profile("paper", {"grid.resolution": "0.2", "cbs.connectivity_2d": 4})
    assert p.grid.resolution == 0.2 and p.cbs.connectivity_2d == 4
    assert p.grid.margin == resolve_profile("paper").grid.margin, "other fields keep the profile"
    assert resolve_profile() == resolve_profile("default") == TeamParams()
    with pytest.raises(ValueError, match="unknown CBS profile 'fast'; valid: default, paper"):
        resolve_profile("fast")
    with pytest.raises(
        ValueError, match="GridParams.resolution must be a finite cell size >= 0.02 m"
    ):
        resolve_profile("default", {"grid.resolution": -0.1})
    with pytest.raises(ValueError, match="connectivity_2d must be one of"):
        resolve_profile("default", {"cbs.connectivity_2d": 6})
    with pytest.raises(ValueError, match="cbs.max_nodes: expected int"):
        resolve_profile("default", {"cbs.max_nodes": 2.5})
    with pytest.raises(ValueError, match="resume_radius_m must be >= stop_radius_m"):
        resolve_profile("default", {"tracker.stop_radius_m": 0.5})


def test_make_cbs_team_takes_params_or_a_profile_not_both():
    with pytest.raises(ValueError, match="not both"):
        make_cbs_team(EnvConfig(scenario=STATIC_A), STATIC_A, "paper", params=TeamParams())


def test_paper_profile_keeps_the_papers_clearance_where_the_field_allows():
    cfg = EnvConfig(scenario=STATIC_A)
    default = make_cbs_team(cfg, STATIC_A)
    paper = make_cbs_team(cfg, STATIC_A, "paper")
    for agent, paper_min in (("drone_0", 0.74), ("rover_0", 0.68)):
        d, p = (_route_clearance(t, agent, STATIC_A) for t in (default, paper))
        assert d < 0.4, (agent, d)
        assert p > paper_min, (agent, p)


def test_an_override_changes_the_plan():
    cfg = EnvConfig(scenario=STATIC_A)
    base = make_cbs_team(cfg, STATIC_A)["rover_0"].route.line.points
    wide = make_cbs_team(cfg, STATIC_A, overrides={"grid.margin": 0.3})["rover_0"].route
    assert wide.line.points.shape != base.shape or not np.allclose(wide.line.points, base)
    assert clearance(STATIC_A, wide.line.points, "ground") > 0.5
    assert clearance(STATIC_A, base, "ground") < 0.4


def test_paper_margin_falls_back_where_no_route_keeps_it(caplog):
    cfg = EnvConfig(scenario=STATIC_C)
    with pytest.raises(PlanningError, match="agent .drone_0.: goal .* is unreachable"):
        make_cbs_team(cfg, STATIC_C, "paper", {"fallback_step_m": 0.0})
    with caplog.at_level(logging.WARNING, logger="agents.cbs.layer"):
        team = make_cbs_team(cfg, STATIC_C, "paper")
    layer = team["rover_0"].layer
    assert layer.margin < resolve_profile("paper").grid.margin
    assert layer.margin >= 0.08
    assert any("ground layer of paper-static-c" in r.getMessage() for r in caplog.records)
    got = _route_clearance(team, "rover_0", STATIC_C)
    assert got > layer.margin + 0.222 - 0.01, "the route keeps the margin that planned"
    assert math.isclose(team["drone_0"].layer.margin, 0.64, abs_tol=1e-9)


@pytest.mark.parametrize("spec", [STATIC_A], ids=["paper-static-a"])
def test_paper_profile_in_the_env_stays_farther_from_obstacles(spec):
    env = hetswarm_marl.parallel_env(scenario=spec)
    out = {}
    try:
        for profile in ("default", "paper"):
            team = make_cbs_team(env, spec, profile)
            obs, _ = env.reset(seed=0)
            for p in team.values():
                p.reset()
            low = dict.fromkeys(env.possible_agents, math.inf)
            for _ in range(int(spec.time_limit_s * env.config.sim.ctrl_hz) + 5):
                obs, _, _, _, infos = env.step({a: team[a].predict(obs[a])[0] for a in env.agents})
                for a, info in infos.items():
                    low[a] = min(low[a], float(info["min_clearance"]))
                if not env.agents:
                    break
            reason = hetswarm_marl.termination_reason_name(infos["rover_0"]["termination_reason"])
            out[profile] = (reason, low)
    finally:
        env.close()
    assert out["default"][0] == out["paper"][0] == "goal"
    for agent in ("drone_0", "rover_0"):
        assert out["paper"][1][agent] > out["default"][1][agent] + 0.3, (agent, out)
    assert out["paper"][1]["rover_0"] > 0.65 and out["paper"][1]["drone_0"] > 0.7


def test_paper_profile_plans_two_rovers_and_explains_a_failed_fallback():
    cfg = EnvConfig(scenario=STATIC_A, n_drones=2, n_rovers=2)
    team = make_cbs_team(cfg, STATIC_A, "paper")
    assert set(team) == {"drone_0", "drone_1", "rover_0", "rover_1"}
    with pytest.raises(PlanningError) as exc:
        make_cbs_team(cfg, STATIC_A, "paper", {"rover_separation_m": 0.55})
    text = str(exc.value)
    assert "unreachable" in text and "obstacle margin 0.53 m" in text, text
    assert "smallest margin, 0.08 m" in text and "starts are 0.50 m apart" in text, text


@pytest.mark.parametrize(
    ("name", "value", "field"),
    [
        ("grid.resolution", "1e308", "resolution"),
        ("grid.margin", "1e308", "margin"),
        ("grid.rover_radius", "1e308", "rover_radius"),
        ("grid.z_min", "-1e308", "z_min"),
        ("grid.z_max", "1e308", "z_max"),
        ("grid.z_step", "1e308", "z_step"),
        ("cbs.max_nodes", str(10**24), "max_nodes"),
        ("cbs.max_expansions", str(10**24), "max_expansions"),
        ("cbs.time_budget_s", "1e308", "time_budget_s"),
        ("tracker.cruise_speed", "1e-300", "cruise_speed"),  # steps of 1e298 s
    ],
)
def test_huge_overrides_are_refused_naming_the_parameter(name, value, field):
    """Before: accepted, then an OverflowError while rasterising (grid sizes) or a search
    with no bound (a search budget of 1e308 s and 10**24 nodes)."""
    with pytest.raises(ValueError, match=f"CBS profile 'default' with {name}=.*{field}"):
        resolve_profile("default", {name: value})
    with pytest.raises(ValueError, match=field):
        make_cbs_team(EnvConfig(scenario=STATIC_A), STATIC_A, overrides={name: value})


def test_inf_time_budget_is_refused():
    from agents.cbs import CBSParams

    for value in (math.inf, math.nan, -1.0):
        with pytest.raises(ValueError, match="CBSParams.time_budget_s"):
            CBSParams(time_budget_s=value)


def _with_obstacle(spec, obstacle):
    return dataclasses.replace(spec, obstacles=(obstacle,))


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda s: _with_obstacle(s, ObstacleSpec("tall", (math.nan, 2.0))), "obstacles[0]"),
        (
            lambda s: dataclasses.replace(s, drones=(AgentSpec((math.inf, 0.0), (9.0, 0.0)),)),
            "drones[0].start[0]",
        ),
        (lambda s: _with_obstacle(s, ObstacleSpec("tall", s.drones[0].start)), "obstacles[0]"),
        (lambda s: dataclasses.replace(s, obstacles=list(s.obstacles)), "obstacles"),
    ],
    ids=["nan-obstacle", "inf-start", "obstacle-on-start", "list-of-obstacles"],
)
def test_make_cbs_team_validates_a_scenario_built_in_python(change, field):
    """Before: a NaN obstacle was silently left out of the grids, an inf start raised an
    OverflowError while rasterising, a list of obstacles was planned around."""
    spec = change(STATIC_A)
    with pytest.raises(
        ValueError, match=rf"make_cbs_team argument 'scenario'.*'{re.escape(field)}"
    ):
        make_cbs_team(EnvConfig(scenario=STATIC_A), spec)


def test_tracker_params_built_in_python_are_finite_and_the_speed_bounded():
    from agents.cbs.control import TrackerParams

    for field, value in (("cruise_speed", math.inf), ("lookahead_m", math.inf), ("goal_gain", "1")):
        with pytest.raises(ValueError, match=f"TrackerParams.{field} must be a finite number"):
            TrackerParams(**{field: value})
    with pytest.raises(ValueError, match=r"cruise_speed must lie in \[0.01, 100.0\]"):
        TrackerParams(cruise_speed=1e-300)
