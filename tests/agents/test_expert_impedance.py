"""Impedance link (paper eq. 2): exact discretisation matches the mass-spring-damper solution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.expert.impedance import ImpedanceLink, ImpedanceParams, step_response, zoh_matrices

PAPER = ImpedanceParams()
DT = 1.0 / 48.0


@pytest.mark.parametrize(
    "params",
    [
        PAPER,  # overdamped (the paper group's m 5, d 2, k 0.1)
        ImpedanceParams(mass=1.0, damping=0.4, stiffness=4.0),  # underdamped
        ImpedanceParams(mass=1.0, damping=2.0, stiffness=1.0),  # critically damped
        ImpedanceParams(mass=2.0, damping=1.0, stiffness=0.0),  # no spring
    ],
)
def test_step_response_matches_the_closed_form(params):
    link = ImpedanceLink(params, DT)
    force = 0.7
    for n in range(1, 48 * 30 + 1):
        x, _ = link.step(force, -force)
        if n % 48 == 0:
            ref_x, ref_v = step_response(params, force, n * DT)
            assert x == pytest.approx(ref_x, rel=1e-9, abs=1e-12)
            assert link.v[0] == pytest.approx(ref_v, rel=1e-9, abs=1e-12)
            assert link.x[1] == pytest.approx(-ref_x, rel=1e-9, abs=1e-12)


def test_closed_form_agrees_with_scipy():
    signal = pytest.importorskip("scipy.signal")
    m, d, k = PAPER.mass, PAPER.damping, PAPER.stiffness
    t = np.linspace(0.0, 40.0, 81)
    _, y = signal.step(signal.lti([1.0], [m, d, k]), T=t)
    ours = [step_response(PAPER, 1.0, ti)[0] for ti in t]
    np.testing.assert_allclose(ours, y, rtol=1e-6, atol=1e-9)


def test_paper_link_settles_at_force_over_stiffness():
    link = ImpedanceLink(PAPER, DT)
    v_leader = 0.35
    for _ in range(48 * 300):
        link.follow(0.0, 0.0, v_leader, 0.0, 0.0, -0.5)
    steady = PAPER.force_gain * v_leader / PAPER.stiffness
    assert link.x[0] == pytest.approx(steady, rel=1e-3)


def test_follower_setpoint_is_leader_plus_weighted_link_plus_offset():
    link = ImpedanceLink(PAPER, DT)
    sx, sy = link.follow(2.0, 1.0, 0.0, 0.0, 0.0, -0.5)
    assert (sx, sy) == (2.0, 0.5)  # at rest: no link displacement
    for _ in range(100):
        sx, sy = link.follow(2.0, 1.0, 0.4, 0.0, 0.0, -0.5)
    assert sx == pytest.approx(2.0 + PAPER.offset_gain * link.x[0])
    assert sy == pytest.approx(0.5)


def test_reset_returns_to_rest_and_replays_identically():
    link = ImpedanceLink(PAPER, DT)
    first = [link.step(0.3, 0.1) for _ in range(50)]
    link.reset()
    assert link.x == [0.0, 0.0] and link.v == [0.0, 0.0]
    assert [link.step(0.3, 0.1) for _ in range(50)] == first


def test_discretisation_uses_the_control_period_only():
    ad_a, bd_a = zoh_matrices(PAPER, DT)
    ad_b, bd_b = zoh_matrices(PAPER, DT)
    assert ad_a == ad_b and bd_a == bd_b
    assert all(math.isfinite(v) for v in ad_a + bd_a)
    with pytest.raises(ValueError):
        zoh_matrices(PAPER, 0.0)
