"""Elementwise helpers that reproduce the scalar env's float operations bit for bit.

The scalar env computes in plain Python floats (and numpy scalars). Batched numpy code gives
the same bits for ``+ - * /``, ``sqrt`` and comparisons, but not for every library call on this
project's machines: ``np.hypot`` and ``np.arctan2`` (SIMD implementations) and ``x * x`` versus
Python's ``x ** 2`` (libm ``pow``) differ from ``math.hypot``, ``math.atan2`` and ``**`` in the
last bit now and then. Those pieces are computed here one element at a time with the very
function the scalar code calls (``math.hypot``, ``math.atan2``, ``math.cos``, ``math.sin``,
``float.__pow__``), which keeps the batched env bit-identical; they are a small share of the
work (a few elements per world and step).

``py_min`` / ``py_max`` follow Python's ``min(a, b)`` / ``max(a, b)`` (the first argument on
ties, so signed zeros come out as in the scalar code).
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def _map1(fn, x: np.ndarray) -> np.ndarray:
    return np.fromiter(map(fn, x.ravel().tolist()), np.float64, x.size).reshape(x.shape)


def _map2(fn, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``fn`` over same-shape arrays ``x`` and ``y``, element by element."""
    out = map(fn, x.ravel().tolist(), y.ravel().tolist())
    return np.fromiter(out, np.float64, x.size).reshape(x.shape)


def hypot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``math.hypot`` elementwise (same-shape float64 arrays)."""
    return _map2(math.hypot, x, y)


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``math.atan2`` elementwise (same-shape float64 arrays)."""
    return _map2(math.atan2, y, x)


def cos(x: np.ndarray) -> np.ndarray:
    """``math.cos`` elementwise."""
    return _map1(math.cos, x)


def sin(x: np.ndarray) -> np.ndarray:
    """``math.sin`` elementwise."""
    return _map1(math.sin, x)


def square(x: np.ndarray) -> np.ndarray:
    """Python's ``x ** 2`` (libm ``pow``, which is not always ``x * x``) elementwise."""
    out = map(pow, x.ravel().tolist(), itertools.repeat(2.0))
    return np.fromiter(out, np.float64, x.size).reshape(x.shape)


def cos_sin(x: np.ndarray) -> np.ndarray:
    """``(math.cos(x), math.sin(x))`` elementwise: (..., 2)."""
    vals = x.ravel().tolist()
    out = np.empty((*x.shape, 2))
    out[..., 0] = np.fromiter(map(math.cos, vals), np.float64, x.size).reshape(x.shape)
    out[..., 1] = np.fromiter(map(math.sin, vals), np.float64, x.size).reshape(x.shape)
    return out


def py_min(a, b) -> np.ndarray:
    """Python's ``min(a, b)``: ``b`` if ``b < a`` else ``a``. numpy's ``minimum`` returns its
    second operand on ties (``+0.0`` / ``-0.0``), so the operands are swapped (no NaN ever
    reaches here; ``tests/vector/test_exact.py`` checks the tie rule)."""
    return np.minimum(b, a)


def py_max(a, b) -> np.ndarray:
    """Python's ``max(a, b)``: ``b`` if ``b > a`` else ``a`` (operands swapped, see
    ``py_min``)."""
    return np.maximum(b, a)


def py_clip(x, low, high) -> np.ndarray:
    """``max(low, min(high, x))`` as the scalar controllers write it."""
    return py_max(low, py_min(high, x))


def yaw_of(quat: np.ndarray) -> np.ndarray:
    """``hetswarm_marl.sim.rover.yaw_of`` over (..., 4) xyzw quaternions."""
    x, y, z, w = (quat[..., k] for k in range(4))
    return atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


_P = {name: k for k, name in enumerate(("xx", "xy", "xz", "yy", "yz", "zz", "wx", "wy", "wz"))}
_MA = np.array([_P[n] for n in ("yy", "xy", "xz", "xy", "xx", "yz", "xz", "yz", "xx")])
_MB = np.array([_P[n] for n in ("zz", "wz", "wy", "wz", "zz", "wx", "wy", "wx", "yy")])
_MS = np.array([1.0, -1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0])
_DIAG = np.array([True, False, False, False, True, False, False, False, True])


def matrix_of(quat: np.ndarray) -> np.ndarray:
    """Row-major rotation matrices (..., 9) of xyzw quaternions (..., 4), as PyBullet's
    ``getMatrixFromQuaternion`` computes them (Bullet's ``btMatrix3x3::setRotation``: the
    same products and sums in the same order, so the bits agree; ``tests/vector`` checks
    it). Entry ``a - b`` is written ``a + (-1.0 * b)``, which is the same IEEE result."""
    qq = quat * quat
    s = 2.0 / (((qq[..., 0] + qq[..., 1]) + qq[..., 2]) + qq[..., 3])
    qs = quat[..., :3] * s[..., None]
    x, y, z, w = (quat[..., k : k + 1] for k in range(4))
    prods = np.concatenate([x * qs, y * qs[..., 1:], z * qs[..., 2:], w * qs], axis=-1)
    total = prods.take(_MA, axis=-1) + _MS * prods.take(_MB, axis=-1)
    return np.where(_DIAG, 1.0 - total, total)
