"""Virtual impedance link from the leader drone to a follower rover (paper eq. 2).

``m * Δẍ + d * Δẋ + k * Δx = F_ext(t)`` per planar axis, where (the paper) Δx is "the difference
between the current and desired mobile robot position" and F_ext "the virtual external force
applied as an input from the leader drone". Two readings are implemented (``ImpedanceParams.mode``):

``"paper"`` (default): a virtual mass ``m`` sits at the rover's *reference point* r (the point
the rover's tracker follows: its planned position). It is tied by a spring ``k`` to the desired
point p_d and by a damper ``d`` to the ground: ``m r̈ = k (p_d - r) - d ṙ``. In the path frame
(``FormationParams.frame``, the default) r and p_d are arc lengths along the leader's recorded
path (p_d ``trail`` metres behind the leader), so the reference never leaves the path the drone
flew round the tall obstacles; in the world frame they are planar points (the leader plus an
offset), one link per axis. With ``Δx = r - p_d`` this is
eq. 2 with ``F_ext = -m p̈_d - d ṗ_d``: the leader's motion is the input. So m, d and k shape the
following: at a steady leader speed v the reference lags ``d v / k`` behind p_d; when the leader
stops the reference overshoots and settles as a second-order system with natural frequency
``sqrt(k / m)`` and damping ratio ``ζ = d / (2 sqrt(k m))``; a sudden jump of p_d (a new
formation point) is followed with the classic step response. Within one control period p_d is
taken to move at its observed velocity, so ``F_ext = -d ṗ_d`` is constant over the period and the
exact zero-order-hold discretisation is exact for piecewise-linear p_d (the velocity changes
at the period boundaries are the impulses of ``-m p̈_d``: the reference's velocity is continuous).

``"reference"``: the paper group's public code. A tiny virtual displacement x obeys
``m ẍ + d ẋ + k x = force_gain * v_leader`` (their m 5, d 2, k 0.1: ``ref_*``) and the reference
point is ``p_d + offset_gain * x``: with their values x settles at ~16 mm with a ~17 s time
constant, so the reference is in effect p_d itself.

Both use the fixed control period ``dt`` (never the wall clock), so a replay is bit-identical.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

IMPEDANCE_MODES = ("paper", "reference")


@dataclass(frozen=True)
class ImpedanceParams:
    """Mass-spring-damper of the leader-follower link (see the module docstring)."""

    mode: str = "paper"
    """``"paper"``: the mass sits at the rover's reference point, Δx = reference - desired;
    ``"reference"``: the group's code (tiny displacement driven by the leader's velocity)."""
    mass: float = 1.0
    """Virtual mass m (kg), paper mode."""
    damping: float = 5.0
    """Virtual damping d (N s/m), paper mode: cruise lag ``d v / k`` (0.19 m at 0.35 m/s)."""
    stiffness: float = 9.0
    """Virtual spring constant k (N/m), paper mode: natural frequency ``sqrt(k/m)`` 3 rad/s,
    damping ratio 0.83 (the group's later per-obstacle link values m 1, d 5, k 9)."""
    force_gain: float = 0.45 * 0.01
    """Reference mode: external force per unit leader velocity (N s/m)."""
    offset_gain: float = 0.2
    """Reference mode: weight of the displacement x in the reference point (dimensionless)."""
    ref_mass: float = 5.0
    """Reference mode: virtual mass (kg) (the group's value)."""
    ref_damping: float = 2.0
    """Reference mode: virtual damping (N s/m)."""
    ref_stiffness: float = 0.1
    """Reference mode: virtual spring constant (N/m)."""

    def __post_init__(self) -> None:
        if self.mode not in IMPEDANCE_MODES:
            raise ValueError(f"ImpedanceParams.mode: {self.mode!r} not in {IMPEDANCE_MODES}")
        for prefix in ("", "ref_"):
            if getattr(self, prefix + "mass") <= 0:
                raise ValueError(f"ImpedanceParams.{prefix}mass must be > 0")
            for name in ("damping", "stiffness"):
                if getattr(self, prefix + name) < 0:
                    raise ValueError(f"ImpedanceParams.{prefix}{name} must be >= 0")

    @property
    def natural_frequency(self) -> float:
        """``sqrt(k / m)`` (rad/s) of the paper-mode link."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def damping_ratio(self) -> float:
        """``d / (2 sqrt(k m))`` of the paper-mode link (inf without a spring)."""
        km = self.stiffness * self.mass
        return self.damping / (2.0 * math.sqrt(km)) if km > 0 else math.inf

    def reference_variant(self) -> ImpedanceParams:
        """The raw mass-spring-damper of the reference mode (``ref_*`` as mass, damping, k)."""
        return dataclasses.replace(
            self, mass=self.ref_mass, damping=self.ref_damping, stiffness=self.ref_stiffness
        )


def zoh_matrices(p: ImpedanceParams, dt: float) -> tuple[tuple[float, ...], tuple[float, float]]:
    """Exact discretisation of ``[x, v]' = A [x, v] + B F`` over ``dt`` with F held constant,
    for the mass, damping and stiffness of ``p``.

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
    """Planar (x, y) mass-spring-damper state (mass, damping, stiffness of ``p``), advanced
    once per control step under an external force."""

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
        """Reference mode: advance under ``force_gain`` times the leader's velocity and return
        ``leader + offset_gain * x + offset``."""
        g = self.p.force_gain
        dx, dy = self.step(g * leader_vx, g * leader_vy)
        k = self.p.offset_gain
        return leader_x + k * dx + offset_x, leader_y + k * dy + offset_y


class LeaderLink:
    """The rover's reference point r and its velocity, driven by the desired point (eq. 2).

    ``step(desired, desired velocity)`` advances one control period and returns the reference
    for the end of the period; ``dx``, ``dy`` are Δx = r - p_d there. ``restart`` puts the
    reference at a given state (reconnection from where the rover is); before the first step
    or restart the reference starts at the desired point, at rest.
    """

    def __init__(self, p: ImpedanceParams, dt: float):
        self.p = p
        self.dt = dt
        if p.mode == "paper":
            self._ad, self._bd = zoh_matrices(p, dt)
        self._raw = ImpedanceLink(p.reference_variant(), dt)
        self.reset()

    def reset(self) -> None:
        self._raw.reset()
        self.started = False
        self.x = self.y = self.vx = self.vy = 0.0
        self.dx = self.dy = 0.0

    def restart(self, x: float, y: float, vx: float, vy: float) -> None:
        """Reference at ``(x, y)`` moving at ``(vx, vy)`` (paper mode; the reference mode keeps
        its displacement, the group's code had no reconnection)."""
        self.x, self.y, self.vx, self.vy = x, y, vx, vy
        self.started = True

    def step(self, px: float, py: float, pvx: float, pvy: float) -> tuple[float, float]:
        """Advance under the desired point ``(px, py)`` moving at ``(pvx, pvy)``; return r."""
        if self.p.mode == "reference":
            return self._step_reference(px, py, pvx, pvy)
        if not self.started:
            self.restart(px, py, 0.0, 0.0)
        dt, d = self.dt, self.p.damping
        a11, a12, a21, a22 = self._ad
        b1, b2 = self._bd
        ex, evx = self.x - px, self.vx - pvx
        ey, evy = self.y - py, self.vy - pvy
        fx, fy = -d * pvx, -d * pvy
        ex, evx = a11 * ex + a12 * evx + b1 * fx, a21 * ex + a22 * evx + b2 * fx
        ey, evy = a11 * ey + a12 * evy + b1 * fy, a21 * ey + a22 * evy + b2 * fy
        self.dx, self.dy = ex, ey
        self.x, self.y = px + pvx * dt + ex, py + pvy * dt + ey
        self.vx, self.vy = pvx + evx, pvy + evy
        return self.x, self.y

    def _step_reference(self, px: float, py: float, pvx: float, pvy: float) -> tuple[float, float]:
        raw, g = self._raw, self.p.offset_gain
        x, y = raw.step(self.p.force_gain * pvx, self.p.force_gain * pvy)
        self.dx, self.dy = g * x, g * y
        self.x, self.y = px + self.dx, py + self.dy
        self.vx, self.vy = pvx + g * raw.v[0], pvy + g * raw.v[1]
        self.started = True
        return self.x, self.y


def step_response(p: ImpedanceParams, force: float, t: float) -> tuple[float, float]:
    """Closed-form ``(x, x')`` at time ``t`` for a constant force from rest (for tests/docs)."""
    return free_response(p, 0.0, 0.0, force, t)


def free_response(
    p: ImpedanceParams, x0: float, v0: float, force: float, t: float
) -> tuple[float, float]:
    """Closed-form ``(x, x')`` at ``t`` of ``m x'' + d x' + k x = force`` from ``(x0, v0)``."""
    m, d, k = p.mass, p.damping, p.stiffness
    if k == 0.0:
        if d == 0.0:
            return x0 + v0 * t + force * t * t / (2 * m), v0 + force * t / m
        tau = m / d
        e = math.exp(-t / tau)
        v_inf = force / d
        return x0 + v_inf * t + (v0 - v_inf) * tau * (1 - e), v_inf + (v0 - v_inf) * e
    x_ss = force / k
    y0 = x0 - x_ss  # homogeneous part: y'' + (d/m) y' + (k/m) y = 0
    disc = d * d - 4 * m * k
    if disc > 0:
        r = math.sqrt(disc)
        s1, s2 = (-d + r) / (2 * m), (-d - r) / (2 * m)
        c1 = (v0 - s2 * y0) / (s1 - s2)
        c2 = y0 - c1
        e1, e2 = math.exp(s1 * t), math.exp(s2 * t)
        return x_ss + c1 * e1 + c2 * e2, c1 * s1 * e1 + c2 * s2 * e2
    if disc == 0:
        s = -d / (2 * m)
        e = math.exp(s * t)
        c2 = v0 - s * y0
        return x_ss + (y0 + c2 * t) * e, (c2 + s * (y0 + c2 * t)) * e
    wd = math.sqrt(-disc) / (2 * m)
    sig = d / (2 * m)
    e = math.exp(-sig * t)
    b = (v0 + sig * y0) / wd
    cw, sw = math.cos(wd * t), math.sin(wd * t)
    x = x_ss + e * (y0 * cw + b * sw)
    v = e * ((-sig * y0 + b * wd) * cw + (-sig * b - y0 * wd) * sw)
    return x, v
