"""``make_cbs_team``: one CBS plan per layer (all rovers on the ground grid, all drones on the
air grid) and a ``CBSPolicy`` per agent."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from agents.cbs.layer import LayerPlanner
from agents.cbs.params import TeamParams
from agents.cbs.planner import AgentTask
from agents.cbs.profiles import resolve_profile
from agents.cbs.tracker import CBSPolicy
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.layout import ObsLayout, drone_layout, rover_layout
from hetswarm_marl.envs.parallel_env import validate_for_config
from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.loader import load_scenario
from hetswarm_marl.scenarios.spec import ScenarioSpec, short_repr
from hetswarm_marl.scenarios.team import expand_team


def make_cbs_team(
    env_or_config: Any,
    scenario: ScenarioSpec | str | Path | None = None,
    profile: str = "default",
    overrides: Mapping[str, Any] | None = None,
    *,
    params: TeamParams | None = None,
) -> dict[str, CBSPolicy]:
    """Per-agent CBS policies for the env (or ``EnvConfig``) and ``scenario`` (a spec, builtin
    name or file; default: the env's current scenario). The settings are the named ``profile``
    (``agents.cbs.profiles.PROFILES``) with ``overrides`` by dotted parameter name (e.g.
    ``{"grid.resolution": 0.25}``), or ``params`` as given. Plans once here; moving obstacles
    make the layers replan every ``tracker.replan_period_s``. Raises ``PlanningError`` if a
    layer has no plan, ``ValueError`` for an unknown profile or parameter."""
    if params is None:
        params = resolve_profile(profile, overrides)
    elif profile != "default" or overrides:
        raise ValueError("make_cbs_team: give params, or profile and overrides, not both")
    cfg: EnvConfig = getattr(env_or_config, "config", env_or_config)
    spec = expand_team(_resolve(env_or_config, cfg, scenario), cfg.n_drones, cfg.n_rovers)
    h = spec.flight_height_m
    drones = [
        AgentTask(f"drone_{i}", (*a.start, h), (*a.goal, h)) for i, a in enumerate(spec.drones)
    ]
    rovers = [AgentTask(f"rover_{i}", a.start, a.goal) for i, a in enumerate(spec.rovers)]
    layers = {
        "air": LayerPlanner(spec, "air", drones, params.layer(params.drone_separation_m)),
        "ground": LayerPlanner(spec, "ground", rovers, params.layer(params.rover_separation_m)),
    }
    out: dict[str, CBSPolicy] = {}
    hz = float(cfg.sim.ctrl_hz)
    for task in drones:
        out[task.name] = CBSPolicy(
            task.name, _layout(env_or_config, cfg, spec, task.name), layers["air"], cfg.drone, hz
        )
    for task in rovers:
        out[task.name] = CBSPolicy(
            task.name, _layout(env_or_config, cfg, spec, task.name), layers["ground"], cfg.rover, hz
        )
    return out


def _resolve(env: Any, cfg: EnvConfig, scenario) -> ScenarioSpec:
    if scenario is None:
        scenario = getattr(env, "scenario", None) or cfg.scenario
    if isinstance(scenario, ScenarioSpec):
        # the same checks as the env's: the grids would take NaN or inf silently
        label = f"make_cbs_team argument 'scenario' (scenario {short_repr(scenario.name)})"
        validate_for_config(scenario, cfg, label)
        return scenario
    if isinstance(scenario, str | Path):
        name = str(scenario)
        if name in builtin_names():
            return load_builtin(name)
        if Path(name).is_file():
            return load_scenario(name)
    raise ValueError(
        f"CBS needs a concrete scenario (ScenarioSpec, builtin name or file), got {scenario!r}; "
        "pass scenario=env.scenario after env.reset()"
    )


def _layout(env: Any, cfg: EnvConfig, spec: ScenarioSpec, agent: str) -> ObsLayout:
    if hasattr(env, "obs_layout"):
        return env.obs_layout(agent)
    diag, v_obs, k = spec.arena.diagonal + 1.0, cfg.obs.max_obstacle_speed, cfg.obs.k_obstacles
    if agent.startswith("drone"):
        return drone_layout(k, cfg.n_drones - 1, diag, spec.arena.z_max, v_obs)
    return rover_layout(k, cfg.n_rovers - 1, diag, v_obs)
