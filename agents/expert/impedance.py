"""Virtual impedance link from the leader drone to a follower rover (paper eq. 2).

Per planar axis, ``m * x'' + d * x' + k * x = F_ext(t)`` with ``F_ext = force_gain * v_leader``.
The state is advanced with the exact zero-order-hold discretisation for the fixed control period
``dt`` (never the wall clock), so a replay is bit-identical. The rover's desired position is
``leader + offset_gain * x + formation_offset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ImpedanceParams:
    """Mass-spring-damper of the leader-follower link (the paper group's values)."""

    mass: float = 5.0
    """Virtual mass m (kg)."""
    damping: float = 2.0
    """Virtual damping d (N s/m)."""
    stiffness: float = 0.1
    """Virtual spring constant k (N/m)."""
    force_gain: float = 0.45 * 0.01
    """External force per unit leader velocity (N s/m): ``F_ext = force_gain * v_leader``."""
    offset_gain: float = 0.2
    """Weight of the link displacement x in the follower's setpoint (dimensionless)."""

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.damping < 0 or self.stiffness < 0:
            raise ValueError("ImpedanceParams: mass must be > 0, damping and stiffness >= 0")


def zoh_matrices(p: ImpedanceParams, dt: float) -> tuple[tuple[float, ...], tuple[float, float]]:
    """Exact discretisation of ``[x, v]' = A [x, v] + B F`` over ``dt`` with F held constant.

    Returns ``(Ad, Bd)`` with ``Ad = (a11, a12, a21, a22)``, from the series of the matrix
    exponential of the augmented system (``A dt`` is small, so 30 terms reach round-off).
    """
    if dt <= 0:
        raise ValueError("dt must be positive")
    # augmented 3x3 matrix M = [[0, 1, 0], [-k/m, -d/m, 1/m], [0, 0, 0]] * dt
    m = [
        [0.0, dt, 0.0],
        [-p.stiffness / p.mass * dt, -p.damping / p.mass * dt, dt / p.mass],
        [0.0, 0.0, 0.0],
    ]
    result = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    term = [row[:] for row in result]
    for n in range(1, 30):
        term = [[sum(t[q] * m[q][j] for q in range(3)) / n for j in range(3)] for t in term]
        result = [[result[i][j] + term[i][j] for j in range(3)] for i in range(3)]
    ad = (result[0][0], result[0][1], result[1][0], result[1][1])
    return ad, (result[0][2], result[1][2])


class ImpedanceLink:
    """Planar (x, y) impedance link state, advanced once per control step."""

    def __init__(self, p: ImpedanceParams, dt: float):
        self.p = p
        self.dt = dt
        self._ad, self._bd = zoh_matrices(p, dt)
        self.reset()

    def reset(self) -> None:
        self.x = [0.0, 0.0]
        self.v = [0.0, 0.0]

    def step(self, fx: float, fy: float) -> tuple[float, float]:
        """Advance one period under external force ``(fx, fy)``; return the displacement x."""
        a11, a12, a21, a22 = self._ad
        b1, b2 = self._bd
        for i, f in ((0, fx), (1, fy)):
            x, v = self.x[i], self.v[i]
            self.x[i] = a11 * x + a12 * v + b1 * f
            self.v[i] = a21 * x + a22 * v + b2 * f
        return self.x[0], self.x[1]

    def follow(
        self,
        leader_x: float,
        leader_y: float,
        leader_vx: float,
        leader_vy: float,
        offset_x: float,
        offset_y: float,
    ) -> tuple[float, float]:
        """Advance under the leader's velocity and return the follower's desired position."""
        g = self.p.force_gain
        dx, dy = self.step(g * leader_vx, g * leader_vy)
        k = self.p.offset_gain
        return leader_x + k * dx + offset_x, leader_y + k * dy + offset_y


def step_response(p: ImpedanceParams, force: float, t: float) -> tuple[float, float]:
    """Closed-form ``(x, x')`` at time ``t`` for a constant force from rest (for tests/docs)."""
    m, d, k = p.mass, p.damping, p.stiffness
    if k == 0.0:
        if d == 0.0:
            return force * t * t / (2 * m), force * t / m
        tau = m / d
        e = math.exp(-t / tau)
        return force / d * (t - tau * (1 - e)), force / d * (1 - e)
    x_ss = force / k
    disc = d * d - 4 * m * k
    if disc > 0:
        r = math.sqrt(disc)
        s1, s2 = (-d + r) / (2 * m), (-d - r) / (2 * m)
        c1, c2 = x_ss * s2 / (s1 - s2), -x_ss * s1 / (s1 - s2)
        e1, e2 = math.exp(s1 * t), math.exp(s2 * t)
        return x_ss + c1 * e1 + c2 * e2, c1 * s1 * e1 + c2 * s2 * e2
    if disc == 0:
        s = -d / (2 * m)
        e = math.exp(s * t)
        return x_ss * (1 - (1 - s * t) * e), x_ss * s * s * t * e
    wd = math.sqrt(-disc) / (2 * m)
    sig = d / (2 * m)
    e = math.exp(-sig * t)
    x = x_ss * (1 - e * (math.cos(wd * t) + sig / wd * math.sin(wd * t)))
    v = x_ss * e * (sig * sig / wd + wd) * math.sin(wd * t)
    return x, v
