"""Where the expert finds each entry of an observation table, read from the layout.

The obstacle and teammate fields of an observation are tables (one row per obstacle or
teammate); ``TableColumns.of(layout, field, needed)`` resolves, once, the stride of a row and
the index of each named entry the expert reads, from the layout's own column names
(``ObsLayout.columns``). The expert never assumes an order: a layout that puts ``valid``
first, or adds entries, is read correctly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

OBSTACLE_COLUMNS = ("near_dx", "near_dy", "dist", "vx", "vy", "radius", "is_low", "valid")
"""Obstacle entries the expert reads."""
DRONE_MATE_COLUMNS = ("dx", "dy", "dz", "valid")
"""Drone teammate entries the expert reads."""
ROVER_MATE_COLUMNS = ("dx", "dy", "vx", "vy", "valid")
"""Rover teammate entries the expert reads."""


@dataclass(frozen=True)
class TableColumns:
    """Row stride and entry indices of one table field (``index[name]``, 0-based in a row)."""

    stride: int
    index: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, name: str) -> int:
        return self.index[name]

    @classmethod
    def of(cls, layout: Any, name: str, needed: tuple[str, ...]) -> TableColumns:
        """Columns of ``layout``'s table field ``name``; ValueError naming the field and the
        entries it lacks."""
        try:
            names = tuple(layout.columns(name))
        except (AttributeError, KeyError) as exc:
            raise ValueError(f"observation layout gives no entry names for {name!r}") from exc
        missing = [n for n in needed if n not in names]
        if missing:
            raise ValueError(f"observation field {name!r} lacks entries {missing} (has {names})")
        return cls(len(names), {n: names.index(n) for n in needed})

    @classmethod
    def named(cls, names: tuple[str, ...]) -> TableColumns:
        """Columns of a row laid out as ``names``."""
        return cls(len(names), {n: i for i, n in enumerate(names)})


DEFAULT_OBSTACLES = TableColumns.named(OBSTACLE_COLUMNS)
"""The env's obstacle row (``hetswarm_marl.envs.layout.OBSTACLE_FEATURES``), for callers of
the low-level functions that pass raw rows."""
DEFAULT_DRONE_MATES = TableColumns.named(("dx", "dy", "dz", "vx", "vy", "vz", "valid"))
"""The env's drone teammate row."""
