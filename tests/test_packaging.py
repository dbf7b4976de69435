"""Packaging metadata that installs without setuptools' deprecation warnings."""

from __future__ import annotations

import tomllib
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def test_license_is_an_spdx_expression_with_a_setuptools_that_reads_it():
    meta = tomllib.loads(PYPROJECT.read_text())
    # the `license = {text = ...}` table is deprecated (a warning at every install)
    assert meta["project"]["license"] == "MIT"
    assert "setuptools>=77" in meta["build-system"]["requires"][0]


def test_torch_stays_pinned_to_the_cpu_wheel_on_disk():
    meta = tomllib.loads(PYPROJECT.read_text())
    assert "torch==2.13.0" in meta["project"]["optional-dependencies"]["train"]
    assert not any("torch" in d for d in meta["project"]["dependencies"])
