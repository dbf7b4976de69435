"""Obstacle motions are pure functions of time with exact velocities."""

from __future__ import annotations

import pytest

from hetswarm_marl.sim.motion import Motion

MOTIONS = [
    Motion("linear", 0.7, 0.3, ((0.0, 0.0), (1.0, 2.0))),
    Motion("circular", 0.5, 0.0, ((1.0, 1.0),), radius=0.8),
    Motion("waypoints", 0.6, 0.0, ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0))),
]


@pytest.mark.parametrize("m", MOTIONS, ids=lambda m: m.kind)
def test_velocity_is_the_derivative_of_position_and_speed_is_kept(m):
    for t in (0.1, 1.3, 2.9, 5.5, 7.7):
        h = 1e-6
        p0, p1 = m.position_at((0, 0), t - h), m.position_at((0, 0), t + h)
        vx, vy = m.velocity_at((0, 0), t)
        assert (p1[0] - p0[0]) / (2 * h) == pytest.approx(vx, abs=1e-4)
        assert (p1[1] - p0[1]) / (2 * h) == pytest.approx(vy, abs=1e-4)
        assert (vx**2 + vy**2) ** 0.5 == pytest.approx(m.speed, rel=1e-6)


def test_linear_motion_goes_back_and_forth_between_its_points():
    m = Motion("linear", 1.0, 0.0, ((0.0, 0.0), (2.0, 0.0)))
    assert m.position_at((9, 9), 0.0) == (0.0, 0.0)
    assert m.position_at((9, 9), 2.0) == pytest.approx((2.0, 0.0))
    assert m.position_at((9, 9), 3.0) == pytest.approx((1.0, 0.0))
    assert m.position_at((9, 9), 4.0) == pytest.approx((0.0, 0.0))


def test_static_stays_at_its_base():
    assert Motion().position_at((3.0, 4.0), 12.0) == (3.0, 4.0)
