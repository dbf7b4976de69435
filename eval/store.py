"""The run directory: ``run.json`` (the run's identity), ``episodes.jsonl`` (one record per
finished episode, appended and flushed), ``trajectories/`` and ``.lock``.

A rerun with the same identity resumes: finished episodes (by key) are skipped. A run with a
different identity is refused (``RunMismatch``) so records never mix, and so is a directory
that holds files but no ``run.json`` (a run's summary and figures would replace files there),
and a second run while one holds the directory's lock (``RunLocked``; ``flock``, released
when the holder's process ends, however it ends).

Records are keyed (``key``): a line repeated verbatim is dropped on read, and two different
records under one key mean the file is damaged. A last line that is not a whole record (a
killed run: torn JSON, or JSON that is not a record) is dropped and the file repaired.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
from pathlib import Path
from typing import Any

from hetswarm_marl.scenarios.loader import open_regular_file

log = logging.getLogger(__name__)

MANIFEST = "run.json"
EPISODES = "episodes.jsonl"
LOCK = ".lock"
RECORD_FIELDS: dict[str, type] = {
    "key": str,
    "suite": str,
    "index": int,
    "scenario": str,
    "seed": int,
    "policies": str,
    "success": bool,
}
"""Fields every episode record has, and their types (what identifies and scores an episode)."""
MAX_LINE_BYTES = 1 << 20
"""The longest line of ``episodes.jsonl``: a record is a few kB (a few hundred with model
paths for many agents); a longer line is damage, refused before it is read into memory."""


class RunMismatch(RuntimeError):
    """The directory holds another run's records, or cannot hold this run's."""


class RunLocked(RunMismatch):
    """Another run is writing into the directory now."""


def _dump(obj: Any) -> str:
    return json.dumps(obj, sort_keys=False, allow_nan=False)


def check_out_dir(out: Path) -> None:
    """Raise ``ValueError`` unless ``out`` is, or can be made, a writable directory. Creates
    nothing (run it before anything else is written)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out} exists and is not a directory")
    base = out
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ValueError(f"{out}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ValueError(f"{out}: {base} is not writable")


def check_fresh_or_run(out: Path) -> None:
    """``RunMismatch`` if ``out`` is a directory that holds files but no run (no
    ``run.json``): a run writes ``summary.md``, ``summary.json``, ``figures/`` and more, which
    would replace files of the same names there. What a run killed before it wrote
    ``run.json`` leaves (``.lock``, ``run.tmp``) does not count."""
    if not out.is_dir() or (out / MANIFEST).exists():
        return
    leftovers = {LOCK, Path(MANIFEST).with_suffix(".tmp").name}
    held = sorted(p.name for p in out.iterdir() if p.name not in leftovers)
    if held:
        shown = ", ".join(held[:5]) + (f" and {len(held) - 5} more" if len(held) > 5 else "")
        raise RunMismatch(
            f"{out} is not empty ({shown}) and holds no {MANIFEST}, so it is not an eval run "
            "folder; a run would write over files there: use a new or empty --out directory"
        )


def make_out_dir(out: Path) -> None:
    """Create ``out`` (and its parents); ``RunMismatch`` naming it if that fails."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunMismatch(f"cannot create output directory {out}: {exc.strerror or exc}") from None


class RunLock:
    """An exclusive ``flock`` on ``out/.lock`` for the whole run (workers included: they run
    while the holder waits for them). Refuses at once (``RunLocked``) if another run holds it.
    The lock is the open file: it goes when the holder closes it or its process ends."""

    def __init__(self, out: Path):
        self.path = Path(out) / LOCK
        self._fd: int | None = None

    def acquire(self) -> None:
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise RunMismatch(f"cannot open lock file {self.path}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(fd)
            os.close(fd)
            raise RunLocked(
                f"{self.path.parent} is in use by another run{holder}; wait for it to finish "
                "or use another --out directory"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the file releases the flock
            self._fd = None

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _lock_holder(fd: int) -> str:
    text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    return f" (pid {text})" if text.isdigit() else ""


def open_run(out: Path, identity: dict[str, Any]) -> None:
    """Create ``out`` for this run, or check that it already belongs to it."""
    make_out_dir(out)
    path = out / MANIFEST
    if path.exists():
        old = _read_manifest(path)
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


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunMismatch(f"{path} is damaged ({exc}); use another --out directory") from None
    if not isinstance(old, dict):
        raise RunMismatch(f"{path} is damaged (not a JSON object); use another --out directory")
    return old


def record_problem(rec: Any) -> str | None:
    """Why ``rec`` (parsed JSON) is not an episode record, or None if it is one."""
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not a record"
    for name, kind in RECORD_FIELDS.items():
        value = rec.get(name)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            return f"field {name!r} missing or not a {kind.__name__}"
    return None


def check_regular_file(path: Path, what: str) -> None:
    """``ValueError`` naming ``path`` unless it is a regular file (also behind a symlink;
    ``hetswarm_marl.scenarios.loader.open_regular_file``): a FIFO or device is an error,
    never a hang or an endless read."""
    os.close(open_regular_file(path, what))


def read_lines(path: Path) -> list[str]:
    """The lines of the regular file ``path`` (with their ends), each at most
    ``MAX_LINE_BYTES``; ``RunMismatch`` naming the file and line if one is longer or not
    UTF-8, or if ``path`` is no regular file."""
    try:
        fd = open_regular_file(path, "episode records")
    except ValueError as exc:
        raise RunMismatch(str(exc)) from None
    lines: list[str] = []
    with os.fdopen(fd, "rb") as f:  # the descriptor checked: nothing swapped in since
        while raw := f.readline(MAX_LINE_BYTES + 1):
            n = len(lines) + 1
            if len(raw) > MAX_LINE_BYTES:
                raise RunMismatch(
                    f"{path}: line {n} is longer than {MAX_LINE_BYTES} bytes; the file is damaged"
                )
            try:
                lines.append(raw.decode("utf-8"))
            except UnicodeDecodeError as exc:
                raise RunMismatch(
                    f"{path}: line {n} is not UTF-8 ({exc}); the file is damaged"
                ) from None
    return lines


def _parse(line: str) -> tuple[dict[str, Any] | None, str | None]:
    try:
        rec = json.loads(line)
    except (json.JSONDecodeError, RecursionError):
        return None, "not JSON"
    problem = record_problem(rec)
    return (None, problem) if problem else (rec, None)


def read_records(out: Path) -> list[dict[str, Any]]:
    """The finished records, one per key. A last line that is not a whole record (a killed run)
    is dropped, and so is a line repeated verbatim; the file is then rewritten without them so
    that appending continues cleanly. ``RunMismatch`` (naming the line) for a bad line before
    the last one, or for two different records under one key."""
    path = out / EPISODES
    if not path.exists():
        return []
    lines = read_lines(path)
    records: list[dict[str, Any]] = []
    good: list[str] = []
    seen: dict[str, tuple[int, dict[str, Any]]] = {}
    for n, line in enumerate(lines, start=1):
        rec, problem = _parse(line)
        if rec is None:
            if n != len(lines):
                raise RunMismatch(f"{path}: line {n} is {problem}; the file is damaged")
            log.warning("%s: dropping an unfinished last line (%s)", path, problem)
            continue
        first = seen.get(rec["key"])
        if first is not None:
            if first[1] != rec:
                raise RunMismatch(
                    f"{path}: lines {first[0]} and {n} are different records of episode "
                    f"{rec['key'][:200]!r}; the file is damaged"
                )
            log.warning("%s: dropping line %d, a repeat of line %d", path, n, first[0])
            continue
        seen[rec["key"]] = (n, rec)
        records.append(rec)
        good.append(line if line.endswith("\n") else line + "\n")
    if good != lines:
        path.write_text("".join(good), encoding="utf-8")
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
