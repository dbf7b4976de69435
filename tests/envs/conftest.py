"""Fixtures of the env tests."""

from __future__ import annotations

import pytest

import hetswarm_marl


@pytest.fixture
def env(open_field):
    """A reset env on the obstacle-free field, closed after the test."""
    e = hetswarm_marl.parallel_env(scenario=open_field)
    e.reset(seed=0)
    yield e
    e.close()
