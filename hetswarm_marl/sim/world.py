"""BulletWorld: one bound PyBullet client, fixed-step physics, contacts and clean shutdown.

Every PyBullet call in the project goes through a world's ``client`` id; calls without a
client id would reach client 0 (possibly another env's world). ``close()`` is idempotent.
"""

from __future__ import annotations

import logging
import os

from hetswarm_marl.sim.bullet import p

log = logging.getLogger(__name__)


class BulletWorld:
    """A PyBullet physics client: DIRECT by default, GUI on request (needs a display)."""

    def __init__(
        self,
        sim_hz: int = 240,
        solver_iterations: int = 10,
        gui: bool = False,
        cone_friction: bool = False,
    ):
        if gui and not _display_available():
            raise RuntimeError(
                "render_mode='human' opens PyBullet's GUI, which needs a display (DISPLAY is "
                "unset). Use render_mode='rgb_array' or None on a headless machine."
            )
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to the PyBullet physics server")
        self.gui = gui
        self.dt = 1.0 / sim_hz
        c = self.client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=solver_iterations,
            enableConeFriction=int(cone_friction),
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self.ground = p.createMultiBody(0, plane, physicsClientId=c)
        p.changeDynamics(self.ground, -1, lateralFriction=1.0, physicsClientId=c)
        self._closed = False

    def step(self) -> None:
        p.stepSimulation(physicsClientId=self.client)

    def forget_contacts(self, bodies: list[int]) -> None:
        """Drop Bullet's cached contact points (and their warm-start impulses) of ``bodies``.

        Re-posing a body near where it was keeps its old contact points alive, so the first
        steps of a new episode would depend on the last one. Moving the bodies far apart and
        running collision detection once invalidates those points; callers re-pose the bodies
        afterwards."""
        c = self.client
        for i, body in enumerate(bodies):
            p.resetBasePositionAndOrientation(
                body, (1.0e4 + 10.0 * i, 1.0e4, 50.0), (0, 0, 0, 1), physicsClientId=c
            )
        p.performCollisionDetection(physicsClientId=c)

    def contacts_of(self, body: int) -> list[int]:
        """Ids of the bodies in contact with ``body`` after the last step."""
        pts = p.getContactPoints(bodyA=body, physicsClientId=self.client)
        return [pt[2] for pt in pts]

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            p.disconnect(physicsClientId=self.client)
        except p.error:  # already gone (e.g. the server died); nothing left to release
            log.debug("PyBullet client %s was already disconnected", self.client)


def _display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
