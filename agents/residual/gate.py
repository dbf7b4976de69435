"""The threat gate: a residual learner decides only while a fast obstacle is close.

Most of a failure episode is plain expert driving; what decides it is a few seconds around the
crossing of a fast obstacle. ``ThreatGate`` reads an agent's raw observation and is open while
some listed obstacle moves at ``min_speed`` m/s or faster within ``max_distance`` m (surface
distance). The same rule serves training (``agents.residual.wrappers.GatedRepeat``) and
deployment (``agents.residual.compose.ResidualPolicy``), so a gated residual acts exactly as it
was trained.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hetswarm_marl.envs.layout import OBSTACLE_FEATURES

_DIST = OBSTACLE_FEATURES.index("dist")
_VX = OBSTACLE_FEATURES.index("vx")
_VY = OBSTACLE_FEATURES.index("vy")
_VALID = OBSTACLE_FEATURES.index("valid")
MAX_SPEED = 1e6
"""The largest ``min_speed`` (m/s): far above any obstacle's speed (such a gate never opens),
and its square stays a finite float (a larger one overflowed in the gate's comparison)."""


def check_speed(value: float, name: str) -> None:
    """ValueError naming ``name`` unless ``value`` is a number in [0, ``MAX_SPEED``]."""
    if not (_is_number(value) and 0 <= value <= MAX_SPEED):
        raise ValueError(f"{name} must be a number in [0, {MAX_SPEED:g}], got {value!r:.40}")


def check_distance(value: float, name: str) -> None:
    """ValueError naming ``name`` unless ``value`` is a finite number > 0."""
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r:.40}")


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


@dataclass(frozen=True)
class GateParams:
    """When a gated residual may act (see the module docstring)."""

    min_speed: float = 0.35
    """Obstacles at least this fast (m/s) count as threats (the failure family's crossing
    obstacle moves at >= 0.4 m/s, its background movers at 0.24 m/s)."""
    max_distance: float = 2.0
    """... while their surface is at most this far (m)."""

    def __post_init__(self) -> None:
        check_speed(self.min_speed, "gate.min_speed")
        check_distance(self.max_distance, "gate.max_distance")


class ThreatGate:
    """``gate(obs) -> bool`` for one agent's observation layout."""

    def __init__(self, layout: Any, params: GateParams | None = None):
        self.params = params or GateParams()
        sl = layout.slices["obstacles"]
        self._start = sl.start
        self._k, self._f = layout.shapes["obstacles"]
        self._size = layout.size

    def __call__(self, obs: np.ndarray) -> bool:
        rows = np.asarray(obs[self._start : self._start + self._k * self._f]).reshape(
            self._k, self._f
        )
        speed2 = rows[:, _VX] ** 2 + rows[:, _VY] ** 2
        p = self.params
        near = rows[:, _DIST] <= p.max_distance
        hit = (rows[:, _VALID] > 0.5) & (speed2 >= p.min_speed**2) & near
        return bool(hit.any())
