"""Rover: a differential-drive body built from ``RoverParams`` plus its onboard drive controller.

Command level: forward speed (m/s) and yaw rate (rad/s). The drive controller runs a PI loop on
the measured forward speed and yaw rate (correcting wheel slip) and turns the result into the two
wheel-speed targets of Bullet's velocity motors (``v +- w * track / 2``) / wheel radius.
"""

from __future__ import annotations

import math

from hetswarm_marl.config import RoverParams
from hetswarm_marl.sim.bodies import CHASSIS_HEIGHT_M, load_body, rover_urdf
from hetswarm_marl.sim.bullet import p
from hetswarm_marl.sim.world import BulletWorld

__all__ = ["CHASSIS_HEIGHT_M", "Rover", "yaw_of"]


class Rover:
    """One rover body in a world plus its drive-controller state. The body is built from
    ``params`` (chassis mass and footprint, wheel radius, track), so the wheel-speed commands
    and Bullet agree."""

    def __init__(self, world: BulletWorld, params: RoverParams):
        self.world = world
        self.params = params
        c = world.client
        self.body = load_body(world, rover_urdf(params), (0.0, 0.0, CHASSIS_HEIGHT_M))
        names = {
            p.getJointInfo(self.body, j, physicsClientId=c)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=c))
        }
        self.wheels = (names["left_wheel_joint"], names["right_wheel_joint"])
        # chassis (and its caster spheres) slide; wheels grip
        p.changeDynamics(self.body, -1, lateralFriction=0.0, physicsClientId=c)
        for w in self.wheels:
            p.changeDynamics(
                self.body, w, lateralFriction=1.0, rollingFriction=0.0, physicsClientId=c
            )
        self.reset((0.0, 0.0), 0.0)

    def reset(self, xy: tuple[float, float], yaw: float) -> None:
        c = self.world.client
        q = p.getQuaternionFromEuler((0.0, 0.0, yaw))
        p.resetBasePositionAndOrientation(
            self.body, (xy[0], xy[1], CHASSIS_HEIGHT_M), q, physicsClientId=c
        )
        p.resetBaseVelocity(self.body, (0, 0, 0), (0, 0, 0), physicsClientId=c)
        for w in self.wheels:
            p.resetJointState(self.body, w, 0.0, 0.0, physicsClientId=c)
        self.speed_int = 0.0
        self.yaw_int = 0.0
        self._set_wheels(0.0, 0.0)

    def read_state(self) -> tuple[tuple, tuple, tuple, tuple]:
        """(position, quaternion xyzw, linear velocity, angular velocity), world frame."""
        c = self.world.client
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        vel, ang = p.getBaseVelocity(self.body, physicsClientId=c)
        return pos, quat, vel, ang

    def command(self, speed: float, yaw_rate: float, state, dt: float) -> None:
        """Track forward speed (m/s) and yaw rate (rad/s), clipped to the limits."""
        pr = self.params
        speed = max(-pr.max_speed, min(pr.max_speed, speed))
        yaw_rate = max(-pr.max_yaw_rate, min(pr.max_yaw_rate, yaw_rate))
        _, quat, vel, ang = state
        yaw = yaw_of(quat)
        v_meas = vel[0] * math.cos(yaw) + vel[1] * math.sin(yaw)
        e_v = speed - v_meas
        e_w = yaw_rate - ang[2]
        self.speed_int = max(-0.5, min(0.5, self.speed_int + e_v * dt))
        self.yaw_int = max(-1.0, min(1.0, self.yaw_int + e_w * dt))
        v_cmd = speed + pr.speed_kp * e_v + pr.speed_ki * self.speed_int
        w_cmd = yaw_rate + pr.yaw_kp * e_w + pr.yaw_ki * self.yaw_int
        half = 0.5 * pr.track
        self._set_wheels(
            (v_cmd - w_cmd * half) / pr.wheel_radius, (v_cmd + w_cmd * half) / pr.wheel_radius
        )

    def command_wheels(self, left: float, right: float) -> None:
        """Low-level mode: wheel angular speeds (rad/s)."""
        self._set_wheels(left, right)

    def _set_wheels(self, left: float, right: float) -> None:
        f = self.params.wheel_force
        p.setJointMotorControlArray(
            self.body,
            self.wheels,
            p.VELOCITY_CONTROL,
            targetVelocities=(left, right),
            forces=(f, f),
            physicsClientId=self.world.client,
        )


def yaw_of(quat) -> float:
    """Yaw (rad) of an xyzw quaternion."""
    x, y, z, w = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
