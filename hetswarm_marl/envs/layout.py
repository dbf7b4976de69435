"""Named observation layouts: every observation vector is built from, and read by, field names.

``ObsLayout`` maps field names to slices of a flat float32 vector with per-field bounds. The
env builds observations with ``layout.pack`` and policies read them with ``layout.unpack``;
nobody uses magic slice numbers.

Obstacle entries (``obstacles`` field, shape (K, 8)), nearest first, padded with
``valid = 0`` rows (``dist`` = arena diagonal):

==========  =====================================================================
``near_dx``  x of the vector from the agent to the obstacle's nearest surface point (m)
``near_dy``  y of that vector (m)
``dist``     centre-to-surface planar distance from the agent (m; < 0 inside)
``vx, vy``   obstacle velocity (m/s, world frame)
``radius``   obstacle footprint's bounding radius (m)
``is_low``   1 for a low (ground) obstacle, 0 for a tall one
``valid``    1 for a real entry, 0 for padding
==========  =====================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

OBSTACLE_FEATURES = ("near_dx", "near_dy", "dist", "vx", "vy", "radius", "is_low", "valid")
DRONE_MATE_FEATURES = ("dx", "dy", "dz", "vx", "vy", "vz", "valid")
ROVER_MATE_FEATURES = ("dx", "dy", "vx", "vy", "valid")


@dataclass(frozen=True)
class ObsField:
    """One named block of the observation: ``shape`` and elementwise ``low``/``high``."""

    name: str
    shape: tuple[int, ...]
    low: float
    high: float
    columns: tuple[str, ...] = ()
    """Names of the last axis's entries (a table field such as ``obstacles``), or empty."""

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))


class ObsLayout:
    """Ordered named fields of a flat observation vector."""

    def __init__(self, fields: tuple[ObsField, ...]):
        self.fields = fields
        self.slices: dict[str, slice] = {}
        self.shapes: dict[str, tuple[int, ...]] = {}
        start = 0
        for f in fields:
            if f.columns and len(f.columns) != f.shape[-1]:
                raise ValueError(
                    f"observation field {f.name!r} has {f.shape[-1]} entries per row "
                    f"but {len(f.columns)} names"
                )
            self.slices[f.name] = slice(start, start + f.size)
            self.shapes[f.name] = f.shape
            start += f.size
        self.size = start
        low = np.concatenate([np.full(f.size, f.low, np.float32) for f in fields])
        high = np.concatenate([np.full(f.size, f.high, np.float32) for f in fields])
        self.space = spaces.Box(low=low, high=high, dtype=np.float32)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def columns(self, name: str) -> tuple[str, ...]:
        """Entry names of table field ``name`` (e.g. ``OBSTACLE_FEATURES`` for ``obstacles``);
        KeyError naming the field if the layout has no such table."""
        for f in self.fields:
            if f.name == name and f.columns:
                return f.columns
        raise KeyError(f"observation layout has no table field {name!r}")

    def unpack(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """Views of ``obs`` (shape (size,) or (batch, size)) by field name, in field shape."""
        obs = np.asarray(obs)
        lead = obs.shape[:-1]
        if obs.shape[-1] != self.size:
            raise ValueError(f"observation has {obs.shape[-1]} values; this layout has {self.size}")
        return {n: obs[..., s].reshape(*lead, *self.shapes[n]) for n, s in self.slices.items()}

    def pack(self, values: dict[str, np.ndarray], out: np.ndarray | None = None) -> np.ndarray:
        """Flat float32 vector from field values, clipped into the declared bounds."""
        missing = set(self.slices) - set(values)
        if missing:
            raise KeyError(f"missing observation fields: {sorted(missing)}")
        if out is None:
            out = np.empty(self.size, np.float32)
        for n, s in self.slices.items():
            out[s] = np.ravel(values[n])
        np.clip(out, self.space.low, self.space.high, out=out)
        return out


def drone_layout(
    k_obstacles: int, n_mates: int, diag: float, z_max: float, v_obs: float
) -> ObsLayout:
    """Layout of a drone's observation (SI units, world frame)."""
    return ObsLayout(
        (
            ObsField("position", (3,), -diag, diag),
            ObsField("velocity", (3,), -5.0, 5.0),
            ObsField("goal_rel", (3,), -diag, diag),
            ObsField(
                "obstacles",
                (k_obstacles, len(OBSTACLE_FEATURES)),
                -max(diag, v_obs),
                max(diag, v_obs),
                OBSTACLE_FEATURES,
            ),
            ObsField(
                "teammates",
                (max(1, n_mates), len(DRONE_MATE_FEATURES)),
                -diag,
                diag,
                DRONE_MATE_FEATURES,
            ),
            ObsField("time_left_frac", (1,), 0.0, 1.0),
        )
    )


def rover_layout(k_obstacles: int, n_mates: int, diag: float, v_obs: float) -> ObsLayout:
    """Layout of a rover's observation (SI units, world frame; heading as cos/sin)."""
    return ObsLayout(
        (
            ObsField("position", (2,), -diag, diag),
            ObsField("heading", (2,), -1.0, 1.0),
            ObsField("velocity", (2,), -5.0, 5.0),
            ObsField("speed", (1,), -5.0, 5.0),
            ObsField("yaw_rate", (1,), -20.0, 20.0),
            ObsField("goal_rel", (2,), -diag, diag),
            ObsField("leader_rel", (3,), -diag, diag),
            ObsField("leader_vel", (3,), -5.0, 5.0),
            ObsField(
                "obstacles",
                (k_obstacles, len(OBSTACLE_FEATURES)),
                -max(diag, v_obs),
                max(diag, v_obs),
                OBSTACLE_FEATURES,
            ),
            ObsField(
                "teammates",
                (max(1, n_mates), len(ROVER_MATE_FEATURES)),
                -diag,
                diag,
                ROVER_MATE_FEATURES,
            ),
            ObsField("time_left_frac", (1,), 0.0, 1.0),
        )
    )
