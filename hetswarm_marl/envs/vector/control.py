"""Onboard controllers of every vehicle of every world, as numpy over (worlds, vehicles).

``DroneControl`` is ``hetswarm_marl.sim.quadrotor.Quadrotor``'s flight controller and motor
model and ``RoverControl`` the PI drive controller of ``hetswarm_marl.sim.rover.Rover``,
batched: the same operations in the same order (see ``exact`` for the few elementwise library
calls), so the commands agree bit for bit with the scalar env's. The state that the scalar
objects keep between control steps (reference point, integrators, rotor thrust and torque)
lives here in arrays; ``load`` copies a world's freshly reset scalar objects into a row.
"""

from __future__ import annotations

import math

import numpy as np

from hetswarm_marl.config import QuadrotorParams, RoverParams
from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.sim.quadrotor import _MOTORS, G, Quadrotor
from hetswarm_marl.sim.rover import Rover

_SX = np.array([m[0] for m in _MOTORS], np.float64)
_SY = np.array([m[1] for m in _MOTORS], np.float64)
_SPIN = np.array([m[2] for m in _MOTORS], np.float64)
Rows = slice | np.ndarray
"""The worlds a command is for: ``ALL`` or an index array."""
ALL = slice(None)

_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])
_E_PLUS, _E_MINUS = np.array([7, 2, 3]), np.array([5, 6, 1])
"""Flat indices of (R_d^T R)[2,1], [0,2], [1,0] and [1,2], [2,0], [0,1]: the vee map."""


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a0 b0 + a1 b1 + a2 b2`` over the last axis, summed left to right."""
    p = a * b
    return (p[..., 0] + p[..., 1]) + p[..., 2]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``quadrotor._cross`` over the last axis: component i is a[i+1] b[i+2] - a[i+2] b[i+1]."""
    return a.take(_NEXT, -1) * b.take(_PREV, -1) - a.take(_PREV, -1) * b.take(_NEXT, -1)


def _unit(a: np.ndarray) -> np.ndarray:
    n = np.sqrt(_dot(a, a))
    n[n == 0.0] = 1.0
    return a / n[..., None]


def _limit(xy: np.ndarray, lim) -> None:
    """``if n > lim: x, y = x * lim / n, y * lim / n`` on ``xy[..., :2]``, in place, with
    ``n = math.hypot(x, y)``."""
    n = ex.hypot(xy[..., 0], xy[..., 1])
    over = n > lim
    if over.any():
        for k in (0, 1):
            np.divide(xy[..., k] * lim, n, out=xy[..., k], where=over)


class DroneControl:
    """Flight controllers of ``(W, D)`` quadrotors with one ``QuadrotorParams``."""

    def __init__(self, n_worlds: int, n_drones: int, params: QuadrotorParams):
        self.params = p = params
        shape = (n_worlds, n_drones)
        self.ref = np.zeros((*shape, 3))
        self.vel_int = np.zeros((*shape, 3))
        self.c1 = np.zeros((*shape, 3))
        """(cos, sin, 0) of the yaw reference (constant over an episode)."""
        self.thrust = np.zeros(shape)
        """Net rotor thrust along body z (N), applied every substep."""
        self.torque = np.zeros((*shape, 3))
        """Net rotor torque, world frame (N m), applied every substep."""
        h = p.arm / math.sqrt(2.0)
        self._h4, self._g4 = 4 * h, 4 * (p.km / p.kf)
        self._lever = np.stack([_SY * h, -(_SX * h), _SPIN * (p.km / p.kf), np.ones(4)])
        """Per motor: y arm, minus x arm (``ty -= x f``), drag ratio, 1: the terms of the net
        torques and thrust (``(-x) f`` is ``-(x f)`` exactly)."""
        self._f_max = p.kf * p.max_rpm**2
        self._tan_tilt = math.tan(p.max_tilt_rad)
        self._pos_kp, self._vel_kp, self._vel_ki = (
            np.array(g, np.float64) for g in (p.pos_kp, p.vel_kp, p.vel_ki)
        )
        self._neg_att_kp = -np.array(p.att_kp, np.float64)
        self._att_kd = np.array(p.att_kd, np.float64)

    def load(self, w: int, drones: list[Quadrotor]) -> None:
        """Row ``w`` from a world's (just reset) scalar quadrotors."""
        for d, q in enumerate(drones):
            self.ref[w, d] = q.ref
            self.vel_int[w, d] = q.vel_int
            self.c1[w, d] = (math.cos(q.yaw_ref), math.sin(q.yaw_ref), 0.0)
            self.thrust[w, d] = q._thrust[2]
            self.torque[w, d] = q._world_torque

    # ------------------------------------------------------------------ commands
    def command_velocity(self, v: np.ndarray, state: tuple, dt: float, rows: Rows = ALL) -> None:
        """``Quadrotor.command_velocity`` for setpoints ``v`` (W', D, 3), m/s, of the worlds
        ``rows`` (``state``: their (pos, quat, vel, ang))."""
        p = self.params
        pos, quat, vel, ang = state
        v = v.copy()
        _limit(v, p.max_speed_xy)
        v[..., 2] = ex.py_clip(v[..., 2], -p.max_speed_z, p.max_speed_z)
        lead = p.ref_lead_m
        ref = ex.py_max(pos - lead, ex.py_min(pos + lead, self.ref[rows] + v * dt))
        self.ref[rows] = ref
        self._track(v + self._pos_kp * (ref - pos), quat, vel, ang, dt, rows)

    def command_rpm(self, rpm: np.ndarray, quat: np.ndarray, rows: Rows = ALL) -> None:
        """``Quadrotor.command_rpm`` for motor speeds ``rpm`` (W', D, 4) of the worlds
        ``rows``."""
        p = self.params
        w = ex.py_max(0.0, ex.py_min(p.max_rpm, rpm))
        self._set_forces(p.kf * ex.square(w), ex.matrix_of(quat), rows)

    def _track(self, v_cmd: np.ndarray, quat, vel, ang, dt: float, rows: Rows) -> None:
        p = self.params
        err = v_cmd - vel
        self.vel_int[rows] = integ = ex.py_clip(self.vel_int[rows] + err * dt, -2.0, 2.0)
        acc = self._vel_kp * err + self._vel_ki * integ
        az = acc[..., 2] = ex.py_max(-0.8 * G, ex.py_min(G, acc[..., 2])) + G
        _limit(acc, az * self._tan_tilt)
        f = p.mass * acc
        r = ex.matrix_of(quat)
        thrust = _dot(f, r[..., 2::3])
        torque = self._attitude_torque(f, r, ang, self.c1[rows])
        self._mix(ex.py_max(0.0, thrust), torque, r, rows)

    def _attitude_torque(self, f, r, ang, c1) -> np.ndarray:
        sq = ex.square(f)
        fn = np.sqrt((sq[..., 0] + sq[..., 1]) + sq[..., 2])
        fn[fn == 0.0] = 1.0
        rd = np.empty((*f.shape[:-1], 3, 3))  # rows b1, b2, b3 (R_d's columns)
        b3 = rd[..., 2, :] = f / fn[..., None]
        b2 = rd[..., 1, :] = _unit(_cross(b3, c1))
        rd[..., 0, :] = _cross(b2, b3)
        rc = r.reshape(*r.shape[:-1], 3, 3).swapaxes(-1, -2)  # rc[j]: column j of R
        # m[i, j] = rd[i] . rc[j] (each dot summed left to right, as the scalar _dot); the
        # error's entries are m[2,1] - m[1,2], m[0,2] - m[2,0], m[1,0] - m[0,1]
        m = _dot(rd[..., :, None, :], rc[..., None, :, :]).reshape(*rd.shape[:-2], 9)
        e = 0.5 * (m.take(_E_PLUS, -1) - m.take(_E_MINUS, -1))
        w = _dot(rc, ang[..., None, :])
        return self._neg_att_kp * e - self._att_kd * w

    def _mix(self, thrust: np.ndarray, torque: np.ndarray, r: np.ndarray, rows: Rows) -> None:
        """Per-motor thrusts (..., 4) from collective thrust and body torques."""
        tx, ty, tz = (torque[..., k : k + 1] for k in range(3))
        f = thrust[..., None] / 4 + tx * _SY / self._h4 - ty * _SX / self._h4
        f = f + tz * _SPIN / self._g4
        self._set_forces(ex.py_max(0.0, ex.py_min(self._f_max, f)), r, rows)

    def _set_forces(self, forces: np.ndarray, r: np.ndarray, rows: Rows) -> None:
        """Net thrust and world-frame torque of rotor thrusts ``forces`` (..., 4), summed
        motor by motor as ``Quadrotor.set_forces`` does: ``cumsum`` adds in order, and the
        final ``+ 0.0`` gives a zero total the sign the scalar sum, which starts at 0.0, has."""
        terms = self._lever * forces[..., None, :]  # (..., 4 quantities, 4 motors)
        acc = np.cumsum(terms, axis=-1)[..., -1] + 0.0
        self.thrust[rows] = acc[..., 3]
        self.torque[rows] = _dot(r.reshape(*r.shape[:-1], 3, 3), acc[..., None, :3])


class RoverControl:
    """Drive controllers of ``(W, R)`` rovers with one ``RoverParams``."""

    def __init__(self, n_worlds: int, n_rovers: int, params: RoverParams):
        self.params = params
        self.speed_int = np.zeros((n_worlds, n_rovers))
        self.yaw_int = np.zeros((n_worlds, n_rovers))
        self.wheels = np.zeros((n_worlds, n_rovers, 2))
        """Wheel-speed targets (rad/s) sent to Bullet's velocity motors this step."""

    def load(self, w: int, rovers: list[Rover]) -> None:
        for j, r in enumerate(rovers):
            self.speed_int[w, j] = r.speed_int
            self.yaw_int[w, j] = r.yaw_int

    def command(self, speed, yaw_rate, cos_sin, vel, ang, dt: float, rows: Rows = ALL) -> None:
        """``Rover.command`` for (W', R) speeds and yaw rates of the worlds ``rows``;
        ``cos_sin`` (W', R, 2) of the rovers' yaw in the state read at the last snapshot."""
        p = self.params
        speed = ex.py_clip(speed, -p.max_speed, p.max_speed)
        yaw_rate = ex.py_clip(yaw_rate, -p.max_yaw_rate, p.max_yaw_rate)
        v_meas = vel[..., 0] * cos_sin[..., 0] + vel[..., 1] * cos_sin[..., 1]
        e_v = speed - v_meas
        e_w = yaw_rate - ang[..., 2]
        self.speed_int[rows] = s_int = ex.py_clip(self.speed_int[rows] + e_v * dt, -0.5, 0.5)
        self.yaw_int[rows] = w_int = ex.py_clip(self.yaw_int[rows] + e_w * dt, -1.0, 1.0)
        v_cmd = speed + p.speed_kp * e_v + p.speed_ki * s_int
        w_cmd = yaw_rate + p.yaw_kp * e_w + p.yaw_ki * w_int
        half = 0.5 * p.track
        wheels = np.empty((*v_cmd.shape, 2))
        wheels[..., 0] = (v_cmd - w_cmd * half) / p.wheel_radius
        wheels[..., 1] = (v_cmd + w_cmd * half) / p.wheel_radius
        self.wheels[rows] = wheels

    def command_wheels(self, left, right, rows: Rows = ALL) -> None:
        wheels = np.empty((*np.shape(left), 2))
        wheels[..., 0], wheels[..., 1] = left, right
        self.wheels[rows] = wheels
