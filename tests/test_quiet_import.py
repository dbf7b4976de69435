"""The library and the programs keep stdout (and stderr) for their own output.

PyBullet prints ``pybullet build time: ...`` from C when first imported; ``hetswarm_marl``
imports it with the file descriptors silenced, so a user's program and ``--help`` stay clean.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=120
    )


def test_importing_the_library_prints_nothing():
    done = _run("-c", "import hetswarm_marl, agents; hetswarm_marl.parallel_env().reset(seed=0)")
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and done.stderr == ""


@pytest.mark.parametrize("program", ["train", "eval"])
def test_help_prints_only_the_help(program):
    done = _run("-m", program, "--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: python -m {program}")
    assert "pybullet" not in done.stdout + done.stderr


def test_an_import_error_inside_the_silenced_import_still_surfaces():
    from hetswarm_marl.sim.bullet import import_quietly

    with pytest.raises(ModuleNotFoundError, match="no_such_module_here"):
        import_quietly("no_such_module_here")
