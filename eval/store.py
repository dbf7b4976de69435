"""The run directory: ``run.json`` (the run's identity), ``episodes.jsonl`` (one record per
finished episode, appended and flushed) and ``trajectories/``.

A rerun with the same identity resumes: finished episodes (by key) are skipped. A run with a
different identity is refused (``RunMismatch``) so records never mix.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

MANIFEST = "run.json"
EPISODES = "episodes.jsonl"


class RunMismatch(RuntimeError):
    """The directory holds another run's records."""


def _dump(obj: Any) -> str:
    return json.dumps(obj, sort_keys=False, allow_nan=False)


def open_run(out: Path, identity: dict[str, Any]) -> None:
    """Create ``out`` for this run, or check that it already belongs to it."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / MANIFEST
    if path.exists():
        old = json.loads(path.read_text())
        if old != identity:
            diff = sorted(k for k in set(old) | set(identity) if old.get(k) != identity.get(k))
            details = "; ".join(f"{k}: {old.get(k)!r} here, {identity.get(k)!r} now" for k in diff)
            raise RunMismatch(
                f"{out} holds a run with different arguments ({details}); "
                "use another --out directory or delete this one"
            )
        return
    if (out / EPISODES).exists():
        raise RunMismatch(f"{out} has {EPISODES} but no {MANIFEST}; use another --out directory")
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(identity, indent=2) + "\n")
    os.replace(tmp, path)


def read_records(out: Path) -> list[dict[str, Any]]:
    """The finished records. A torn last line (a killed run) is dropped and the file repaired,
    so that appending continues cleanly."""
    path = out / EPISODES
    if not path.exists():
        return []
    lines = path.read_text().splitlines(keepends=True)
    records, good = [], []
    for n, line in enumerate(lines):
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            if n != len(lines) - 1:
                raise RunMismatch(
                    f"{path}: line {n + 1} is not JSON; the file is damaged"
                ) from None
            log.warning("%s: dropping a torn last line", path)
            continue
        if not line.endswith("\n"):
            line += "\n"
        records.append(rec)
        good.append(line)
    if good != lines:
        path.write_text("".join(good))
    return records


class RecordWriter:
    """Appends records to ``episodes.jsonl``, flushing and fsyncing each one."""

    def __init__(self, out: Path):
        self._fh = open(out / EPISODES, "a", encoding="utf-8")  # noqa: SIM115 (closed in close())

    def write(self, record: dict[str, Any]) -> None:
        self._fh.write(_dump(record) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> RecordWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def sort_records(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Records in run order (suite order as given, then episode index)."""
    return sorted(records, key=lambda r: (r["suite"], r["index"], r["key"]))
