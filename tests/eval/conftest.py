"""Fixtures for the evaluation harness tests. ``eval`` is a program in the repository root,
not an installed package: pytest's ``pythonpath = ["."]`` puts the root on ``sys.path``
(spawned workers inherit it)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from hetswarm_marl.scenarios.loader import save_scenario
from hetswarm_marl.scenarios.suites import get_suite


@pytest.fixture(scope="session")
def short_scenarios(tmp_path_factory) -> list[str]:
    """Two smoke scenarios cut to a 3 s time limit (144 steps), as YAML files."""
    root = tmp_path_factory.mktemp("scenarios")
    paths = []
    for spec in get_suite("smoke", 2, 0):
        path = root / f"{spec.name}-short.yaml"
        save_scenario(replace(spec, name=f"{spec.name}-short", time_limit_s=3.0), path)
        paths.append(str(path))
    return paths
