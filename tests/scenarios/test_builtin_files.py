"""The shipped builtin scenario files are what the seeded generator draws today: a change to the
generator that moves a single draw shows here (the builtins, the suites and every seed's layout
would silently differ from before)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_builtin_files_match_the_generator():
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "make_builtin_scenarios.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
