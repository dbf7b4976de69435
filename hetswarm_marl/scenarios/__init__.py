"""The task: scenario data, files, generator and named suites."""

from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.generator import GeneratorConfig, family_config, generate_scenario
from hetswarm_marl.scenarios.loader import load_scenario, save_scenario, scenario_from_dict
from hetswarm_marl.scenarios.spec import (
    AgentSpec,
    Arena,
    ObstacleSpec,
    ScenarioSpec,
    validate_scenario,
)
from hetswarm_marl.scenarios.suites import get_suite, suite_names

__all__ = [
    "AgentSpec",
    "Arena",
    "GeneratorConfig",
    "ObstacleSpec",
    "ScenarioSpec",
    "builtin_names",
    "family_config",
    "generate_scenario",
    "get_suite",
    "load_builtin",
    "load_scenario",
    "save_scenario",
    "scenario_from_dict",
    "suite_names",
    "validate_scenario",
]
