"""Obstacle bodies: a pool of static (mass 0) Bullet bodies, re-posed from pure motion functions.

Bodies are created once per distinct geometry and reused across resets (re-posing is ~100x
cheaper than reloading); unused pool bodies are parked far outside the arena. Moving obstacles
are kinematic: their pose is set from ``Motion.position_at(t)`` before every physics substep.

The bodies are made with maximal coordinates (plain static rigid bodies). As fixed-base
multibodies, PyBullet's default, each cost about 0.4 us of every substep even when parked (a
third of a substep's physics with 24 obstacles and a grown pool); as rigid bodies they cost
almost nothing. Vehicle trajectories are bit-identical either way (90 expert episodes compared,
collisions included), so no model trained before is stale.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from hetswarm_marl.scenarios.spec import ObstacleSpec
from hetswarm_marl.sim.world import BulletWorld

_COLOURS = {"tall": (0.1, 0.1, 0.1, 1.0), "low": (0.1, 0.6, 0.2, 1.0)}
_PARK_Z = -20.0


def geometry_key(ob: ObstacleSpec) -> tuple:
    size = (
        (round(ob.radius, 4),)
        if ob.shape == "cylinder"
        else tuple(round(h, 4) for h in ob.half_extents)
    )
    return (ob.kind, ob.shape, size, round(ob.height_m, 4))


class ObstacleField:
    """The obstacles of the current scenario, with geometry arrays for fast clearance queries."""

    def __init__(self, world: BulletWorld):
        self.world = world
        self._pool: dict[tuple, list[int]] = {}
        self.specs: tuple[ObstacleSpec, ...] = ()
        self.bodies: list[int] = []
        self.kind_of_body: dict[int, str] = {}
        self._moving: list[int] = []

    def load(self, specs: tuple[ObstacleSpec, ...]) -> None:
        """Pose the pool's bodies for ``specs`` (creating bodies only for new geometries)."""
        c = self.world.client
        free = {k: list(v) for k, v in self._pool.items()}
        self.specs = specs
        self.bodies = []
        for ob in specs:
            key = geometry_key(ob)
            body = free[key].pop() if free.get(key) else self._create(ob, key)
            self.bodies.append(body)
        for k, spare in free.items():
            for i, body in enumerate(spare):
                park = (-1000.0 - 10.0 * i, -1000.0 - 10.0 * len(k[2]), _PARK_Z)
                p.resetBasePositionAndOrientation(body, park, (0, 0, 0, 1), physicsClientId=c)
        self.kind_of_body = {b: ob.kind for b, ob in zip(self.bodies, specs, strict=True)}
        self._moving = [i for i, ob in enumerate(specs) if ob.moving]
        self.radius = np.array([ob.radius for ob in specs], np.float64)
        self.bounding_radius = np.array([ob.bounding_radius for ob in specs], np.float64)
        self.half = np.array([ob.half_extents for ob in specs], np.float64).reshape(-1, 2)
        self.is_box = np.array([ob.shape == "box" for ob in specs], bool)
        self.is_low = np.array([ob.kind == "low" for ob in specs], bool)
        self.centres = np.array([ob.position for ob in specs], np.float64).reshape(-1, 2)
        self.velocities = np.zeros_like(self.centres)
        self.pose_at(0.0)

    def _create(self, ob: ObstacleSpec, key: tuple) -> int:
        c = self.world.client
        h = ob.height_m
        if ob.shape == "cylinder":
            col = p.createCollisionShape(
                p.GEOM_CYLINDER, radius=ob.radius, height=h, physicsClientId=c
            )
            vis = p.createVisualShape(
                p.GEOM_CYLINDER,
                radius=ob.radius,
                length=h,
                rgbaColor=_COLOURS[ob.kind],
                physicsClientId=c,
            )
        else:
            ext = (*ob.half_extents, h / 2)
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=ext, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=ext, rgbaColor=_COLOURS[ob.kind], physicsClientId=c
            )
        # maximal coordinates: a plain static rigid body, which Bullet's multibody pipeline
        # skips; a fixed-base multibody (the default) costs every substep, parked or not
        body = p.createMultiBody(
            0, col, vis, (0, 0, _PARK_Z), useMaximalCoordinates=True, physicsClientId=c
        )
        self._pool.setdefault(key, []).append(body)
        return body

    def pose_at(self, t: float) -> None:
        """Set every obstacle to its pose at time ``t`` (all at load, moving ones after)."""
        c = self.world.client
        idx = range(len(self.specs)) if t == 0.0 else self._moving
        for i in idx:
            ob = self.specs[i]
            x, y = ob.motion.position_at(ob.position, t)
            self.centres[i] = (x, y)
            p.resetBasePositionAndOrientation(
                self.bodies[i], (x, y, ob.height_m / 2), (0, 0, 0, 1), physicsClientId=c
            )

    def state_at(self, t: float) -> None:
        """Set the analytic centres and velocities of moving obstacles to time ``t`` (the
        bodies are not touched: ``pose_at`` moves them)."""
        for i in self._moving:
            ob = self.specs[i]
            self.centres[i] = ob.motion.position_at(ob.position, t)
            self.velocities[i] = ob.motion.velocity_at(ob.position, t)

    @property
    def has_moving(self) -> bool:
        return bool(self._moving)

    def surface_vectors(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For agent positions ``xy`` (A, 2): vectors to each obstacle's nearest surface point
        (A, N, 2) and signed centre-to-surface distances (A, N)."""
        d = self.centres[None, :, :] - xy[:, None, :]  # agent -> centre
        n = np.linalg.norm(d, axis=-1)
        safe = np.maximum(n, 1e-9)
        dist = n - self.radius[None, :]
        near = d * (dist / safe)[..., None]
        if self.is_box.any():
            b = self.is_box
            db = d[:, b, :]
            q = np.abs(db) - self.half[None, b, :]
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
            inside = np.minimum(q.max(axis=-1), 0.0)
            dist[:, b] = outside + inside
            # nearest point of the box to the agent, relative to the agent
            clamp = np.clip(-db, -self.half[None, b, :], self.half[None, b, :])
            near[:, b, :] = db + clamp
        return near, dist
