"""Shared fixtures: small, fast scenarios for env tests."""

from __future__ import annotations

import numpy as np
import pytest

from hetswarm_marl.scenarios import AgentSpec, ObstacleSpec, ScenarioSpec, family_config
from hetswarm_marl.sim.motion import Motion


@pytest.fixture
def open_field() -> ScenarioSpec:
    """No obstacles: for physics checks."""
    return ScenarioSpec(
        name="open-field",
        drones=(AgentSpec(start=(1.0, 0.0), goal=(9.0, 0.0)),),
        rovers=(AgentSpec(start=(1.0, -0.5), goal=(9.0, -0.5)),),
        time_limit_s=20.0,
    )


@pytest.fixture
def wall_ahead() -> ScenarioSpec:
    """A tall obstacle 1 m ahead of the drone and a low one 1 m ahead of the rover."""
    return ScenarioSpec(
        name="wall-ahead",
        drones=(AgentSpec(start=(1.0, 0.0), goal=(9.0, 0.0)),),
        rovers=(AgentSpec(start=(1.0, -1.5), goal=(9.0, -1.5)),),
        obstacles=(
            ObstacleSpec(kind="tall", position=(2.0, 0.0), radius=0.25),
            ObstacleSpec(kind="low", position=(2.0, -1.5), shape="box", half_extents=(0.2, 0.4)),
            ObstacleSpec(
                kind="tall",
                position=(6.0, 2.0),
                radius=0.2,
                motion=Motion(kind="linear", speed=0.5, points=((6.0, 1.5), (6.0, 2.5))),
            ),
        ),
        time_limit_s=20.0,
    )


@pytest.fixture
def quick_dynamic():
    """The default dynamic family with a short time limit."""
    return family_config("dynamic", time_limit_s=3.0)


def random_actions(env, rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32) for a in env.agents}
