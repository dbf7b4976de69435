"""Impedance link (paper eq. 2): exact discretisation matches the mass-spring-damper solution,
in the paper reading (Δx = reference - desired, the leader's motion as input) and in the
reference code's reading (a tiny displacement driven by the leader's velocity)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.expert.impedance import (
    ImpedanceLink,
    ImpedanceParams,
    LeaderLink,
    free_response,
    step_response,
    zoh_matrices,
)

PAPER = ImpedanceParams()
GROUP = ImpedanceParams(mass=5.0, damping=2.0, stiffness=0.1)  # the group's m, d, k
REFERENCE = ImpedanceParams(mode="reference")
DT = 1.0 / 48.0


@pytest.mark.parametrize(
    "params",
    [
        GROUP,  # overdamped
        PAPER,  # m 1, d 5, k 9: underdamped, zeta 0.83
        ImpedanceParams(mass=1.0, damping=0.4, stiffness=4.0),  # lightly damped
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


@pytest.mark.parametrize("params", [GROUP, PAPER])
def test_closed_form_agrees_with_scipy(params):
    signal = pytest.importorskip("scipy.signal")
    m, d, k = params.mass, params.damping, params.stiffness
    t = np.linspace(0.0, 40.0, 81)
    _, y = signal.step(signal.lti([1.0], [m, d, k]), T=t)
    ours = [step_response(params, 1.0, ti)[0] for ti in t]
    np.testing.assert_allclose(ours, y, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    "params",
    [PAPER, ImpedanceParams(mass=1.0, damping=1.0, stiffness=1.0), GROUP],
    ids=["paper", "soft", "group"],
)
def test_paper_link_step_response_follows_the_second_order_solution(params):
    """The desired point jumps by 1 m (a new formation point): the reference follows with the
    classic step response, overshoot exp(-pi zeta / sqrt(1 - zeta^2)) when underdamped."""
    link = LeaderLink(params, DT)
    link.restart(0.0, 0.0, 0.0, 0.0)
    peak = 0.0
    for n in range(1, 48 * 20 + 1):
        x, _ = link.step(1.0, 0.0, 0.0, 0.0)
        e, de = free_response(params, -1.0, 0.0, 0.0, n * DT)
        assert x == pytest.approx(1.0 + e, abs=1e-9)
        assert link.vx == pytest.approx(de, abs=1e-9)
        assert link.dx == pytest.approx(e, abs=1e-9)
        peak = max(peak, x)
    zeta = params.damping_ratio
    if zeta < 1.0:
        expected = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
        assert peak - 1.0 == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize(
    "params", [PAPER, ImpedanceParams(mass=1.0, damping=1.0, stiffness=1.0)], ids=["paper", "soft"]
)
def test_paper_link_ramp_response_lags_by_d_v_over_k(params):
    """The desired point starts moving at v from rest: exact second-order solution, and the
    reference settles d v / k behind it (the cruise lag)."""
    v = 0.35
    link = LeaderLink(params, DT)
    link.restart(0.0, 0.0, 0.0, 0.0)
    for n in range(48 * 30):
        t = n * DT
        x, y = link.step(v * t, 0.0, v, 0.0)
        e, de = free_response(params, 0.0, -v, -params.damping * v, t + DT)
        assert x == pytest.approx(v * (t + DT) + e, abs=1e-9)
        assert link.vx == pytest.approx(v + de, abs=1e-9)
        assert y == 0.0
    lag = v * 48 * 30 * DT - link.x
    assert lag == pytest.approx(params.damping * v / params.stiffness, rel=1e-6)


def test_paper_link_lag_and_overshoot_grow_as_the_spring_softens():
    """Leader cruises then stops: a softer link lags more and overshoots more."""

    def run(params):
        link = LeaderLink(params, DT)
        link.restart(0.0, 0.0, 0.0, 0.0)
        pos = 0.0
        for _ in range(48 * 15):
            link.step(pos, 0.0, 0.35, 0.0)
            pos += 0.35 * DT
        lag = pos - link.x
        peak = link.x
        for _ in range(48 * 15):
            peak = max(peak, link.step(pos, 0.0, 0.0, 0.0)[0])
        return lag, peak - pos

    stiff = run(ImpedanceParams(mass=1.0, damping=5.0, stiffness=9.0))
    soft = run(ImpedanceParams(mass=1.0, damping=1.0, stiffness=1.0))
    assert soft[0] > stiff[0] + 0.1
    assert soft[1] > stiff[1] + 0.02


def test_reference_mode_settles_at_force_over_stiffness():
    link = LeaderLink(REFERENCE, DT)
    v_leader = 0.35
    for _ in range(48 * 300):
        link.step(0.0, 0.0, v_leader, 0.0)
    steady = REFERENCE.force_gain * v_leader / REFERENCE.ref_stiffness
    assert link.dx == pytest.approx(REFERENCE.offset_gain * steady, rel=1e-3)
    assert abs(link.dx) < 0.004  # the reference code's link is inert: ~3 mm


def test_reference_mode_is_leader_plus_weighted_displacement():
    link = LeaderLink(REFERENCE, DT)
    raw = ImpedanceLink(REFERENCE.reference_variant(), DT)
    for _ in range(100):
        x, y = link.step(2.0, 0.5, 0.4, 0.0)
        sx, sy = raw.follow(2.0, 1.0, 0.4, 0.0, 0.0, -0.5)
        assert (x, y) == pytest.approx((sx, sy))


def test_reset_returns_to_rest_and_replays_identically():
    link = ImpedanceLink(GROUP, DT)
    first = [link.step(0.3, 0.1) for _ in range(50)]
    link.reset()
    assert link.x == [0.0, 0.0] and link.v == [0.0, 0.0]
    assert [link.step(0.3, 0.1) for _ in range(50)] == first
    leader = LeaderLink(PAPER, DT)
    first = [leader.step(0.01 * n, 0.0, 0.3, 0.0) for n in range(50)]
    leader.reset()
    assert [leader.step(0.01 * n, 0.0, 0.3, 0.0) for n in range(50)] == first


def test_discretisation_uses_the_control_period_only():
    ad_a, bd_a = zoh_matrices(GROUP, DT)
    ad_b, bd_b = zoh_matrices(GROUP, DT)
    assert ad_a == ad_b and bd_a == bd_b
    assert all(math.isfinite(v) for v in ad_a + bd_a)
    with pytest.raises(ValueError):
        zoh_matrices(GROUP, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mode": "spring"}, "mode"),
        ({"mass": 0.0}, "mass"),
        ({"damping": -1.0}, "damping"),
        ({"ref_stiffness": -0.1}, "ref_stiffness"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ImpedanceParams(**kwargs)
