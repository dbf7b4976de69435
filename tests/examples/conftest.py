"""Helpers for the MARL-library example tests: import path and the example venvs."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
if str(EXAMPLES) not in sys.path:
    sys.path.insert(0, str(EXAMPLES))


def _interpreter_with(module: str, venv: str) -> str:
    """A Python that has ``module``: ``.venvs/<venv>`` if it exists, else this one; else skip.

    RLlib and BenchMARL pin versions the project's venv cannot have, so
    ``examples/install_extras.sh`` installs them in venvs of their own."""
    py = ROOT / ".venvs" / venv / "bin" / "python"
    if py.exists():
        return str(py)
    try:
        importlib.import_module(module)
    except ImportError:
        pytest.skip(f"{module} is not installed (bash examples/install_extras.sh {venv})")
    return sys.executable


def _run_python(python: str, args: list[str], timeout: float) -> subprocess.CompletedProcess:
    """Run ``python args`` in examples/ (so ``import marl_common`` works); fail with its output."""
    env = dict(os.environ, PYTHONPATH=str(EXAMPLES), PYTHONUNBUFFERED="1")
    proc = subprocess.run(
        [python, *args],
        cwd=EXAMPLES,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )
    if proc.returncode != 0:
        pytest.fail(
            f"{args} exited {proc.returncode}\n--- stdout\n{proc.stdout[-4000:]}\n"
            f"--- stderr\n{proc.stderr[-6000:]}"
        )
    return proc


def _last_json(stdout: str) -> dict:
    """The last line of ``stdout`` that is a JSON object."""
    for line in reversed(stdout.splitlines()):
        line = line.strip()
        if line.startswith("{") and line.endswith("}"):
            return json.loads(line)
    raise AssertionError(f"no JSON line in output:\n{stdout[-2000:]}")


@pytest.fixture(scope="session")
def interpreter_with():
    """``interpreter_with(module, venv)``: see ``_interpreter_with``."""
    return _interpreter_with


@pytest.fixture(scope="session")
def run_python():
    """``run_python(python, args, timeout)``: see ``_run_python``."""
    return _run_python


@pytest.fixture(scope="session")
def last_json():
    """``last_json(stdout)``: see ``_last_json``."""
    return _last_json
