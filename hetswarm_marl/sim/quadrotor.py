"""Quadrotor: CF2X-class rigid body (built from ``QuadrotorParams``), four-motor thrust model and
an onboard flight controller.

Motor model: rotor ``i`` at rpm ``w_i`` gives thrust ``kf w_i^2`` along the body z axis at its arm
tip and drag torque ``km w_i^2`` about body z (sign by spin direction). Bullet clears external
forces after every step, so the forces are re-applied on every physics substep.

Flight controller (runs at the control rate, like an autopilot's outer loops):
velocity setpoint -> reference point integrated from it (holds position when the setpoint is 0)
-> desired acceleration (PI on velocity) -> thrust vector, tilt-limited -> desired attitude ->
body torques (PD on the SO(3) attitude error) -> motor rpm by inverting the X mixer.
All maths is in plain floats: this runs on the env's hot path.
"""

from __future__ import annotations

import math

from hetswarm_marl.config import QuadrotorParams
from hetswarm_marl.sim.bodies import load_body, quadrotor_urdf
from hetswarm_marl.sim.bullet import p
from hetswarm_marl.sim.world import BulletWorld

G = 9.81
# X configuration: (x sign, y sign, spin sign); spin +1 = counter-clockwise seen from above
_MOTORS = ((1, -1, -1), (-1, -1, 1), (-1, 1, -1), (1, 1, 1))


class Quadrotor:
    """One quadrotor body in a world plus its onboard controller state. The body is built from
    ``params`` (mass, inertia, collision radius), so the controller and Bullet agree."""

    def __init__(self, world: BulletWorld, params: QuadrotorParams):
        self.world = world
        self.params = params
        self.body = load_body(world, quadrotor_urdf(params))
        c = world.client
        p.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        h = params.arm / math.sqrt(2.0)
        self._arms = tuple((sx * h, sy * h, 0.0) for sx, sy, _ in _MOTORS)
        self._f_max = params.kf * params.max_rpm**2
        self.rpm = [params.hover_rpm] * 4
        self._forces = [params.mass * G / 4] * 4
        self._r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        self.reset((0.0, 0.0, 1.0), 0.0)

    # ---------------------------------------------------------------- state
    def reset(self, position: tuple[float, float, float], yaw: float) -> None:
        c = self.world.client
        q = p.getQuaternionFromEuler((0.0, 0.0, yaw))
        p.resetBasePositionAndOrientation(self.body, position, q, physicsClientId=c)
        p.resetBaseVelocity(self.body, (0, 0, 0), (0, 0, 0), physicsClientId=c)
        self.ref = list(position)
        self.yaw_ref = yaw
        self.vel_int = [0.0, 0.0, 0.0]
        self._r = p.getMatrixFromQuaternion(q)
        self.set_forces([self.params.mass * G / 4] * 4)

    def read_state(self) -> tuple[tuple, tuple, tuple, tuple]:
        """(position, quaternion xyzw, linear velocity, angular velocity), world frame."""
        c = self.world.client
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        vel, ang = p.getBaseVelocity(self.body, physicsClientId=c)
        return pos, quat, vel, ang

    # ---------------------------------------------------------------- control
    def command_velocity(self, v_sp: tuple[float, float, float], state, dt: float) -> None:
        """Track a world-frame velocity setpoint (m/s), clipped to the speed limits."""
        pr = self.params
        vx, vy, vz = v_sp
        n = math.hypot(vx, vy)
        if n > pr.max_speed_xy:
            vx, vy = vx * pr.max_speed_xy / n, vy * pr.max_speed_xy / n
        vz = max(-pr.max_speed_z, min(pr.max_speed_z, vz))
        pos = state[0]
        ref = self.ref
        for i, v in enumerate((vx, vy, vz)):
            ref[i] += v * dt
            # the reference may lead the body only a little (no wind-up when blocked)
            lead = pr.ref_lead_m
            ref[i] = max(pos[i] - lead, min(pos[i] + lead, ref[i]))
        kp = pr.pos_kp
        v_cmd = (
            vx + kp[0] * (ref[0] - pos[0]),
            vy + kp[1] * (ref[1] - pos[1]),
            vz + kp[2] * (ref[2] - pos[2]),
        )
        self._track(v_cmd, state, dt)

    def command_position(self, target: tuple[float, float, float], state, dt: float) -> None:
        """Fly to a world-frame position (m) at up to the speed limits (for trackers)."""
        pos = state[0]
        kp = self.params.pos_kp
        v = tuple(kp[i] * (target[i] - pos[i]) for i in range(3))
        self.ref = list(pos)
        self.command_velocity(v, state, dt)

    def command_rpm(self, rpm: tuple[float, float, float, float], state) -> None:
        """Low-level mode: set the four motor speeds directly (rpm, clipped to [0, max])."""
        mx = self.params.max_rpm
        kf = self.params.kf
        self._r = p.getMatrixFromQuaternion(state[1])
        self.set_forces([kf * max(0.0, min(mx, w)) ** 2 for w in rpm])

    def _track(self, v_cmd, state, dt: float) -> None:
        pr = self.params
        _, quat, vel, ang = state
        ax, ay, az = (0.0, 0.0, 0.0)
        acc = []
        for i in range(3):
            err = v_cmd[i] - vel[i]
            self.vel_int[i] = max(-2.0, min(2.0, self.vel_int[i] + err * dt))
            acc.append(pr.vel_kp[i] * err + pr.vel_ki[i] * self.vel_int[i])
        ax, ay, az = acc
        az = max(-0.8 * G, min(G, az)) + G
        lim = az * math.tan(pr.max_tilt_rad)
        n = math.hypot(ax, ay)
        if n > lim:
            ax, ay = ax * lim / n, ay * lim / n
        fx, fy, fz = pr.mass * ax, pr.mass * ay, pr.mass * az
        r = p.getMatrixFromQuaternion(quat)  # row-major R (body -> world)
        self._r = r
        thrust = fx * r[2] + fy * r[5] + fz * r[8]
        torque = self._attitude_torque((fx, fy, fz), r, ang)
        self._mix(max(0.0, thrust), torque)

    def _attitude_torque(self, f, r, ang) -> tuple[float, float, float]:
        pr = self.params
        fn = math.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2) or 1.0
        b3 = (f[0] / fn, f[1] / fn, f[2] / fn)
        c1 = (math.cos(self.yaw_ref), math.sin(self.yaw_ref), 0.0)
        b2 = _unit(_cross(b3, c1))
        b1 = _cross(b2, b3)
        # R columns: world coords of body axes. R_d = [b1 b2 b3].
        rc = ((r[0], r[3], r[6]), (r[1], r[4], r[7]), (r[2], r[5], r[8]))  # columns of R
        rd = (b1, b2, b3)
        # e_R = 0.5 vee(R_d^T R - R^T R_d); entry (i, j) of R_d^T R is rd[i] . rc[j], and vee
        # reads entries (2, 1), (0, 2), (1, 0) of the skew matrix
        e = (
            0.5 * (_dot(rd[2], rc[1]) - _dot(rc[2], rd[1])),
            0.5 * (_dot(rd[0], rc[2]) - _dot(rc[0], rd[2])),
            0.5 * (_dot(rd[1], rc[0]) - _dot(rc[1], rd[0])),
        )
        # body rates = R^T omega_world
        w = (_dot(rc[0], ang), _dot(rc[1], ang), _dot(rc[2], ang))
        return tuple(-pr.att_kp[i] * e[i] - pr.att_kd[i] * w[i] for i in range(3))

    def _mix(self, thrust: float, torque: tuple[float, float, float]) -> None:
        """Invert the X mixer: per-motor thrusts from collective thrust and body torques."""
        pr = self.params
        h = pr.arm / math.sqrt(2.0)
        gamma = pr.km / pr.kf
        tx, ty, tz = torque
        forces = []
        for sx, sy, s in _MOTORS:
            # thrust = sum f; tx = sum y_i f; ty = -sum x_i f; tz = sum s_i gamma f
            f = thrust / 4 + tx * sy / (4 * h) - ty * sx / (4 * h) + tz * s / (4 * gamma)
            forces.append(max(0.0, min(self._f_max, f)))
        self.set_forces(forces)

    def set_forces(self, forces: list[float]) -> None:
        """Set the four rotor thrusts (N) and derive rpm, net thrust and body torques."""
        pr = self.params
        self._forces = forces
        self.rpm = [math.sqrt(f / pr.kf) for f in forces]
        gamma = pr.km / pr.kf
        tx = ty = tz = 0.0
        for (x, y, _), (_, _, s), f in zip(self._arms, _MOTORS, forces, strict=True):
            tx += y * f
            ty -= x * f
            tz += s * gamma * f
        self._thrust = (0.0, 0.0, sum(forces))
        self._body_torque = (tx, ty, tz)
        self._world_torque = _rotate(self._r, self._body_torque)

    # ---------------------------------------------------------------- physics
    def apply_motor_forces(self) -> None:
        """Apply the rotors' net thrust (body z, at the centre of mass) and net torque (call
        before every substep). The four arm-tip thrusts are summed into the equivalent force and
        torque: two PyBullet calls instead of five. The torque is rotated to the world frame with
        the attitude of the last control step (LINK_FRAME torques on a base are unreliable in
        PyBullet); the attitude changes little within one control step."""
        c = self.world.client
        b = self.body
        p.applyExternalForce(b, -1, self._thrust, (0.0, 0.0, 0.0), p.LINK_FRAME, physicsClientId=c)
        p.applyExternalTorque(b, -1, self._world_torque, p.WORLD_FRAME, physicsClientId=c)


def _rotate(r, v):
    """Row-major rotation matrix ``r`` (9 floats) times vector ``v``."""
    return (
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    )


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _unit(a):
    n = math.sqrt(_dot(a, a)) or 1.0
    return (a[0] / n, a[1] / n, a[2] / n)
