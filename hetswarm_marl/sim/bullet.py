"""PyBullet, imported without its ``pybullet build time: ...`` banner.

PyBullet's C extension prints the banner from C when it is first imported (to stderr in the
3.2.x wheels, to stdout in some builds). Python-level redirection does not reach it, so file
descriptors 1 and 2 point at ``/dev/null`` for the import, and the C library's stdio buffers are
flushed before they are restored (when a stream is a pipe the banner would otherwise sit in the
buffer and be written after the restore). An import error still propagates as usual.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import os
import sys
from collections.abc import Iterator
from types import ModuleType


def _flush_c_stdio() -> None:
    with contextlib.suppress(OSError, AttributeError):  # no C runtime to flush
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _silenced_fds(fds: tuple[int, ...] = (1, 2)) -> Iterator[None]:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved: dict[int, int] = {}
    for fd in fds:
        with contextlib.suppress(OSError):  # a closed fd (daemon): nothing to protect
            saved[fd] = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def import_quietly(name: str = "pybullet") -> ModuleType:
    """Import ``name`` with the process's stdout and stderr (fds 1, 2) silenced meanwhile."""
    if name in sys.modules:
        return sys.modules[name]
    with _silenced_fds():
        return importlib.import_module(name)


p = import_quietly()
