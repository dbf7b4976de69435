"""Builtin scenario files (YAML) shipped with the package."""

from __future__ import annotations

from importlib import resources

from hetswarm_marl.scenarios.loader import load_scenario
from hetswarm_marl.scenarios.spec import ScenarioSpec


def builtin_names() -> tuple[str, ...]:
    """Names of the builtin scenarios (file stems), sorted."""
    root = resources.files(__name__)
    return tuple(
        sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))
    )


def load_builtin(name: str) -> ScenarioSpec:
    """Load a builtin scenario by name; unknown names list the valid ones."""
    names = builtin_names()
    if name not in names:
        raise ValueError(f"unknown builtin scenario {name!r}; valid: {list(names)}")
    with resources.as_file(resources.files(__name__) / f"{name}.yaml") as path:
        return load_scenario(path)
