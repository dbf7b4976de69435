"""The threat gate: a residual learner decides only while a fast obstacle is close.

Most of a failure episode is plain expert driving; what decides it is a few seconds around the
crossing of a fast obstacle. ``ThreatGate`` reads an agent's raw observation and is open while
some listed obstacle moves at ``min_speed`` m/s or faster within ``max_distance`` m (surface
distance). The same rule serves training (``agents.residual.wrappers.GatedRepeat``) and
deployment (``agents.residual.compose.ResidualPolicy``), so a gated residual acts exactly as it
was trained.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hetswarm_marl.envs.layout import OBSTACLE_FEATURES

_DIST = OBSTACLE_FEATURES.index("dist")
_VX = OBSTACLE_FEATURES.index("vx")
_VY = OBSTACLE_FEATURES.index("vy")
_VALID = OBSTACLE_FEATURES.index("valid")


@dataclass(frozen=True)
class GateParams:
    """When a gated residual may act (see the module docstring)."""

    min_speed: float = 0.35
    """Obstacles at least this fast (m/s) count as threats (the failure family's crossing
    obstacle moves at >= 0.4 m/s, its background movers at 0.24 m/s)."""
    max_distance: float = 2.0
    """... while their surface is at most this far (m)."""

    def __post_init__(self) -> None:
        if not self.min_speed >= 0:
            raise ValueError(f"gate.min_speed must be >= 0, got {self.min_speed}")
        if not self.max_distance > 0:
            raise ValueError(f"gate.max_distance must be > 0, got {self.max_distance}")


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
