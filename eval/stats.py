"""Confidence intervals: Wilson for rates, Student t for means (95 %)."""

from __future__ import annotations

import math
from collections.abc import Sequence

Z95 = 1.959963984540054
_T975 = (  # two-sided 95 % Student t quantiles, df = 1..30
    12.706,
    4.303,
    3.182,
    2.776,
    2.571,
    2.447,
    2.365,
    2.306,
    2.262,
    2.228,
    2.201,
    2.179,
    2.160,
    2.145,
    2.131,
    2.120,
    2.110,
    2.101,
    2.093,
    2.086,
    2.080,
    2.074,
    2.069,
    2.064,
    2.060,
    2.056,
    2.052,
    2.048,
    2.045,
    2.042,
)


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate, clamped so that ``lo <= k/n <= hi`` holds
    exactly (floating-point rounding would otherwise leave 10/10 a hair outside its interval)."""
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"wilson: successes must lie in [0, n], got {successes} of {n}")
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else min(max(0.0, centre - half), p)
    hi = 1.0 if successes == n else max(min(1.0, centre + half), p)
    return (lo, hi)


def t975(df: int) -> float:
    """Two-sided 95 % quantile of Student's t (table to df 30, then a Cornish-Fisher series)."""
    if df < 1:
        raise ValueError("df must be >= 1")
    if df <= len(_T975):
        return _T975[df - 1]
    z = Z95
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def mean_ci(values: Sequence[float]) -> tuple[float | None, float | None, float | None, int]:
    """(mean, low, high, n) with a t interval; the interval is None for fewer than 2 values."""
    v = [float(x) for x in values if x is not None and math.isfinite(x)]
    n = len(v)
    if n == 0:
        return (None, None, None, 0)
    mean = sum(v) / n
    if n < 2:
        return (mean, None, None, 1)
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1))
    half = t975(n - 1) * sd / math.sqrt(n)
    return (mean, mean - half, mean + half, n)


def paired_diff_ci(
    a: Sequence[float | None], b: Sequence[float | None]
) -> tuple[float | None, float | None, float | None, int]:
    """(mean, low, high, n) of the differences ``a[i] - b[i]`` over the pairs where both are
    finite numbers, with a t interval (None for fewer than 2 pairs). Pairing (the same episodes
    under two policies) removes the episode-to-episode spread from the comparison."""
    if len(a) != len(b):
        raise ValueError(f"paired_diff_ci: {len(a)} values against {len(b)}; pairs needed")
    diffs = [
        float(x) - float(y)
        for x, y in zip(a, b, strict=True)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
    ]
    return mean_ci(diffs)
