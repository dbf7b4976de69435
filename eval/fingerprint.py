"""Content digests that tie a run's identity to the bytes it evaluates: scenario files and the
model folders behind path policy SPECs (a swapped model under the same path is another run).

Digests stream files in 1 MiB chunks (bounded memory), visit a folder's files in sorted
relative-path order, never descend into the same directory twice (symlink loops) and never
open anything but regular files (a FIFO in a model folder would otherwise hang the run).
"""

from __future__ import annotations

import hashlib
import os
import stat
from collections.abc import Iterable
from pathlib import Path

CHUNK = 1 << 20
DIGEST_CHARS = 16
CONFIG_NAME = "config.yaml"
"""The run config a model loader reads beside a model file or in its parent (``agents.sb3``)."""


class DigestError(ValueError):
    """A file or folder that should be hashed cannot be read."""


def _stream(h: hashlib._Hash, path: Path) -> None:
    try:
        with open(path, "rb") as f:
            while chunk := f.read(CHUNK):
                h.update(chunk)
    except OSError as exc:
        raise DigestError(f"cannot read {path}: {exc.strerror or exc}") from None


def _feed_entry(h: hashlib._Hash, path: Path) -> None:
    """Size and bytes of a regular file, or a marker for anything else."""
    try:
        info = os.stat(path)
    except OSError:
        h.update(b"missing\0")
        return
    if not stat.S_ISREG(info.st_mode):
        h.update(b"special\0")
        return
    h.update(b"file\0" + info.st_size.to_bytes(8, "little"))
    _stream(h, path)


def _walk(root: Path, exclude: frozenset[Path], recursive: bool) -> list[tuple[str, Path]]:
    """(relative POSIX path, path) of every entry under ``root`` that is not a directory,
    sorted (only ``root``'s own entries unless ``recursive``)."""
    seen: set[tuple[int, int]] = set()
    found: list[tuple[str, Path]] = []
    for dirpath, dirnames, filenames in os.walk(root, followlinks=True):
        here = os.stat(dirpath)
        if (here.st_dev, here.st_ino) in seen or Path(dirpath).resolve() in exclude:
            dirnames.clear()
            continue
        seen.add((here.st_dev, here.st_ino))
        if not recursive:
            dirnames.clear()
        for name in filenames:
            path = Path(dirpath) / name
            found.append((path.relative_to(root).as_posix(), path))
    return sorted(found)


def tree_digest(root: Path, exclude: Iterable[Path] = (), recursive: bool = True) -> str:
    """sha256 over the sorted relative paths and contents of the files under ``root``
    (folders in ``exclude`` skipped, e.g. a run's own output folder inside it)."""
    skip = frozenset(Path(p).resolve() for p in exclude)
    h = hashlib.sha256()
    for rel, path in _walk(Path(root), skip, recursive):
        h.update(rel.encode("utf-8", "surrogateescape") + b"\0")
        _feed_entry(h, path)
    return h.hexdigest()[:DIGEST_CHARS]


def file_digest(path: Path) -> str:
    """sha256 of one regular file's bytes."""
    h = hashlib.sha256()
    _stream(h, Path(path))
    return h.hexdigest()[:DIGEST_CHARS]


def model_digest(spec: str, exclude: Iterable[Path] = ()) -> str:
    """Digest of the folder behind a path SPEC. A folder (training run or model directory):
    every file under it. A model file: the files beside it (not below: a zip in a big folder
    must not hash the whole tree), plus the ``config.yaml`` one level up when the config lives
    there, as for a training run's checkpoint."""
    path = Path(spec)
    if path.is_dir():
        return tree_digest(path, exclude)
    if not path.exists():
        raise DigestError(f"policy path {spec} does not exist")
    folder = path.parent
    digest = tree_digest(folder, exclude, recursive=False)
    if not (folder / CONFIG_NAME).is_file() and (folder.parent / CONFIG_NAME).is_file():
        digest += "+" + file_digest(folder.parent / CONFIG_NAME)
    return digest
