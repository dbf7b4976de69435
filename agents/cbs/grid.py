"""Occupancy grids of a scenario for the CBS planner.

Two layers:

- ground (2D, shape ``(nx, ny)``) for rovers: tall and low obstacles, inflated by the rover's
  body radius plus a margin;
- air (3D, shape ``(nx, ny, nz)``) for drones: tall obstacles only (drones fly over low ones),
  inflated by the drone's radius plus a margin, on a few altitude levels. One level is exactly
  the scenario's flight height.

Cell ``(ix, iy[, iz])`` has its centre at ``(x_min + (ix + 0.5) * res, y_min + (iy + 0.5) * res
[, z_levels[iz]])``. A cell is occupied when its centre lies within the inflation distance
(robot radius + margin) of an obstacle's surface, or within the boundary inflation (robot radius
+ ``boundary_margin``, default the margin) of the arena's edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hetswarm_marl.scenarios.spec import (
    MAX_SIZE_M,
    Arena,
    ObstacleSpec,
    ScenarioSpec,
    check_range,
)

MIN_RESOLUTION_M = 0.02
"""Finest cell edge accepted (m): the vehicles are 0.12-0.44 m across."""
MIN_Z_STEP_M = 0.05
"""Closest altitude levels accepted (m)."""
MAX_GRID_CELLS = 1_000_000
"""Most cells of one layer (the air layer: all its levels): finer grids of a large arena are
refused before they are allocated (the planner searches them in Python)."""
ROVER_RADIUS_M = 0.222
"""Default rover body radius (m): half the diagonal of the 0.36 m x 0.26 m chassis."""
DRONE_RADIUS_M = 0.06
"""Default drone collision radius (m)."""


LENGTHS = (
    "margin",
    "air_margin",
    "boundary_margin",
    "rover_radius",
    "drone_radius",
    "z_min",
    "z_max",
    "z_step",
)
"""``GridParams`` lengths, each in [0, ``MAX_SIZE_M``] (a scenario's largest size, m): beyond,
the rasterisation's cell counts overflow."""


@dataclass(frozen=True)
class GridParams:
    """How a scenario is rasterised."""

    resolution: float = 0.1
    """Cell edge length (m)."""
    margin: float = 0.08
    """Extra clearance added to the robot radius when inflating obstacles (m); the ground layer's,
    and the air layer's unless ``air_margin`` is set."""
    air_margin: float | None = None
    """Margin of the air layer (m); ``None``: ``margin``."""
    boundary_margin: float | None = None
    """Extra clearance to the arena's edges, added to the robot radius (m); ``None``: the
    layer's obstacle margin."""
    rover_radius: float = ROVER_RADIUS_M
    """Rover body radius used for the ground layer (m)."""
    drone_radius: float = DRONE_RADIUS_M
    """Drone radius used for the air layer (m)."""
    z_min: float = 0.3
    """Lowest altitude level of the air layer (m)."""
    z_max: float | None = None
    """Highest altitude allowed (m); ``None``: the arena's ceiling minus the drone inflation."""
    z_step: float = 0.4
    """Spacing of the air layer's altitude levels (m)."""
    inflate_boundary: bool = True
    """Also block cells closer than the inflation distance to the arena's edges."""

    def __post_init__(self) -> None:
        if not self.resolution >= MIN_RESOLUTION_M or not math.isfinite(self.resolution):
            raise ValueError(
                f"GridParams.resolution must be a finite cell size >= {MIN_RESOLUTION_M} m, "
                f"got {self.resolution}"
            )
        for name in ("margin", "air_margin", "boundary_margin", "rover_radius", "drone_radius"):
            value = getattr(self, name)
            if value is not None and not value >= 0:
                raise ValueError(f"GridParams.{name} must be >= 0, got {value}")
        if not self.z_step >= MIN_Z_STEP_M or not math.isfinite(self.z_step):
            raise ValueError(
                f"GridParams.z_step must be a finite spacing >= {MIN_Z_STEP_M} m, got {self.z_step}"
            )
        for name in ("resolution", *LENGTHS):
            value = getattr(self, name)
            if value is not None:
                check_range(value, "GridParams ", name, 0.0, MAX_SIZE_M)

    def inflation(self, layer: str) -> float:
        """Distance obstacles are grown by on ``layer`` ("ground" or "air"): radius + margin (m)."""
        if layer == "ground":
            return self.rover_radius + self.margin
        margin = self.margin if self.air_margin is None else self.air_margin
        return self.drone_radius + margin

    def boundary_inflation(self, layer: str) -> float:
        """Distance kept from the arena's edges on ``layer`` (m)."""
        if self.boundary_margin is None:
            return self.inflation(layer)
        radius = self.rover_radius if layer == "ground" else self.drone_radius
        return radius + self.boundary_margin


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A 2D or 3D boolean occupancy grid with world <-> cell conversions."""

    occupied: np.ndarray
    """``True`` where the robot's centre may not be; shape ``(nx, ny)`` or ``(nx, ny, nz)``."""
    origin: tuple[float, float]
    """World (x, y) of the grid's lower corner (m)."""
    resolution: float
    """Cell edge length (m)."""
    inflation: float
    """Distance obstacles were grown by (m)."""
    z_levels: tuple[float, ...] = ()
    """Altitude of each level (m); empty for a 2D grid."""

    @property
    def ndim(self) -> int:
        return self.occupied.ndim

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(int(n) for n in self.occupied.shape)

    def world_to_cell(self, p: tuple[float, ...] | np.ndarray) -> tuple[int, ...]:
        """Cell containing world point ``p`` ((x, y) or (x, y, z)), clamped into the grid."""
        nx, ny = self.shape[:2]
        ix = _clamp(math.floor((float(p[0]) - self.origin[0]) / self.resolution), nx)
        iy = _clamp(math.floor((float(p[1]) - self.origin[1]) / self.resolution), ny)
        if self.ndim == 2:
            return (ix, iy)
        if len(p) < 3:
            raise ValueError(f"a 3D grid needs (x, y, z), got {tuple(p)}")
        iz = int(np.argmin(np.abs(np.asarray(self.z_levels) - float(p[2]))))
        return (ix, iy, iz)

    def cell_to_world(self, cell: tuple[int, ...]) -> tuple[float, ...]:
        """World coordinates of a cell's centre."""
        x = self.origin[0] + (cell[0] + 0.5) * self.resolution
        y = self.origin[1] + (cell[1] + 0.5) * self.resolution
        if self.ndim == 2:
            return (x, y)
        return (x, y, self.z_levels[cell[2]])

    def is_free(self, cell: tuple[int, ...]) -> bool:
        """Inside the grid and not occupied."""
        if any(c < 0 or c >= n for c, n in zip(cell, self.shape, strict=True)):
            return False
        return not bool(self.occupied[cell])

    def nearest_free(self, cell: tuple[int, ...], max_radius: int = 10) -> tuple[int, ...] | None:
        """The free cell nearest to ``cell`` (within ``max_radius`` cells), or ``None``."""
        if self.is_free(cell):
            return cell
        free = np.argwhere(~self.occupied)
        if len(free) == 0:
            return None
        d2 = np.sum((free - np.asarray(cell)) ** 2, axis=1)
        k = int(np.argmin(d2))
        if d2[k] > max_radius * max_radius:
            return None
        return tuple(int(v) for v in free[k])


def ground_grid(
    spec: ScenarioSpec, params: GridParams | None = None, t: float = 0.0
) -> OccupancyGrid:
    """2D grid for rovers at time ``t``: tall and low obstacles, inflated."""
    params = params or GridParams()
    inflation = params.inflation("ground")
    xs, ys = _centres(spec.arena, params.resolution)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    occ = _edges(spec.arena, gx, gy, params, "ground")
    for ob in spec.obstacles:
        occ |= _surface_distance(ob, gx, gy, t) <= inflation
    return OccupancyGrid(occ, (spec.arena.x_min, spec.arena.y_min), params.resolution, inflation)


def air_grid(spec: ScenarioSpec, params: GridParams | None = None, t: float = 0.0) -> OccupancyGrid:
    """3D grid for drones at time ``t``: tall obstacles only, inflated, on altitude levels."""
    params = params or GridParams()
    inflation = params.inflation("air")
    levels = altitude_levels(spec, params)
    xs, ys = _centres(spec.arena, params.resolution, len(levels))
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    plane = _edges(spec.arena, gx, gy, params, "air")
    occ = np.repeat(plane[:, :, None], len(levels), axis=2)
    z = np.asarray(levels)
    for ob in spec.obstacles:
        if ob.kind != "tall":
            continue
        foot = _surface_distance(ob, gx, gy, t) <= inflation
        below_top = z <= ob.height_m + inflation
        occ |= foot[:, :, None] & below_top[None, None, :]
    origin = (spec.arena.x_min, spec.arena.y_min)
    return OccupancyGrid(occ, origin, params.resolution, inflation, tuple(levels))


def altitude_levels(spec: ScenarioSpec, params: GridParams) -> list[float]:
    """Levels ``flight_height + k * z_step`` that lie in ``[z_min, z_max]`` (m), ascending."""
    top = params.z_max
    if top is None:
        top = spec.arena.z_max - params.inflation("air")
    h = spec.flight_height_m
    below = math.floor((h - params.z_min) / params.z_step + 1e-9)
    above = math.floor((top - h) / params.z_step + 1e-9)
    return [h + k * params.z_step for k in range(-max(below, 0), max(above, 0) + 1)]


def _centres(arena: Arena, res: float, levels: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres along x and y; ``ValueError`` if the layer (``levels`` planes) would
    exceed ``MAX_GRID_CELLS``."""
    nx = max(1, math.ceil((arena.x_max - arena.x_min) / res - 1e-9))
    ny = max(1, math.ceil((arena.y_max - arena.y_min) / res - 1e-9))
    if nx * ny * levels > MAX_GRID_CELLS:
        raise ValueError(
            f"GridParams.resolution {res} m gives {nx} x {ny} x {levels} cells over this "
            f"arena, more than {MAX_GRID_CELLS:,}; use a coarser resolution"
        )
    xs = arena.x_min + (np.arange(nx) + 0.5) * res
    ys = arena.y_min + (np.arange(ny) + 0.5) * res
    return xs, ys


def _edges(
    arena: Arena, gx: np.ndarray, gy: np.ndarray, params: GridParams, layer: str
) -> np.ndarray:
    """Cells blocked by the arena's edges (none when ``inflate_boundary`` is off)."""
    if not params.inflate_boundary:
        return np.zeros(gx.shape, bool)
    return _boundary(arena, gx, gy, params.boundary_inflation(layer))


def _boundary(arena: Arena, gx: np.ndarray, gy: np.ndarray, inflation: float) -> np.ndarray:
    inside = (
        (gx >= arena.x_min + inflation)
        & (gx <= arena.x_max - inflation)
        & (gy >= arena.y_min + inflation)
        & (gy <= arena.y_max - inflation)
    )
    return ~inside


def _surface_distance(ob: ObstacleSpec, gx: np.ndarray, gy: np.ndarray, t: float) -> np.ndarray:
    """Vectorised ``spec.surface_distance`` over arrays of points (m)."""
    cx, cy = ob.motion.position_at(ob.position, t)
    dx, dy = gx - cx, gy - cy
    if ob.shape == "cylinder":
        return np.hypot(dx, dy) - ob.radius
    hx, hy = ob.half_extents
    qx, qy = np.abs(dx) - hx, np.abs(dy) - hy
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return outside + np.minimum(np.maximum(qx, qy), 0.0)


def _clamp(i: int, n: int) -> int:
    return min(max(i, 0), n - 1)
