"""Which software and machine wrote a run's records: ``software.json`` in the run folder.

Closed-loop episodes of a learned policy are sensitive to float-level differences (a BLAS
kernel, a physics build): the same model and seeds can flip an episode or two between
machines. The run folder therefore records the versions behind its records, so that two runs
that disagree can be told apart by what they ran on. A resumed run under other software adds
its entry (and logs a warning: the folder then mixes records of both).
"""

from __future__ import annotations

import json
import logging
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

SOFTWARE = "software.json"
PACKAGES = (
    "numpy",
    "scipy",
    "pybullet",
    "gymnasium",
    "pettingzoo",
    "torch",
    "stable_baselines3",
    "sb3_contrib",
)
"""Distributions whose versions can change an episode's numbers."""


def software_record() -> dict[str, Any]:
    """This process's Python, machine and package versions (a package not installed: None)."""
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "packages": {name: _version(name) for name in PACKAGES},
    }


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or sys.platform


def record_software(out: Path) -> list[dict[str, Any]]:
    """Add this process's ``software_record`` to ``out/software.json`` unless it is there
    already; return the file's entries. A damaged file is replaced (it holds no results)."""
    path = out / SOFTWARE
    entries = _read_entries(path)
    here = software_record()
    if here in entries:
        return entries
    if entries:
        log.warning(
            "%s: its records were written under other software (%s); this run adds %s",
            out,
            _packages_text(entries[-1]),
            _packages_text(here),
        )
    entries.append(here)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(entries, indent=2) + "\n")
    tmp.replace(path)
    return entries


def read_software(out: Path) -> list[dict[str, Any]]:
    """The entries of ``out/software.json`` ([] when absent or damaged: runs made before the
    file existed have none)."""
    return _read_entries(out / SOFTWARE)


def software_mismatch(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> str | None:
    """Why two runs' records may differ for reasons other than their policies: the packages or
    CPUs they ran under, when both are known and differ (None otherwise)."""
    if not a or not b or a == b:
        return None
    return f"A ran under {_entries_text(a)}; B under {_entries_text(b)}"


def _entries_text(entries: list[dict[str, Any]]) -> str:
    return " + ".join(f"{e.get('cpu', '?')}: {_packages_text(e)}" for e in entries)


def _read_entries(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    try:
        entries = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        entries = None
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        log.warning("%s is damaged; writing it anew", path)
        return []
    return entries


def _packages_text(entry: dict[str, Any]) -> str:
    packages = entry.get("packages")
    if not isinstance(packages, dict):
        return "unknown"
    return ", ".join(f"{k} {v}" for k, v in packages.items() if v is not None)
