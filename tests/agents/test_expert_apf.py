"""APF of the leader drone (paper eq. 1): direction, influence range, boundedness, escape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.expert.apf import (
    APFParams,
    StallEscape,
    attraction,
    obstacle_repulsion,
    repulsion_magnitude,
)
from agents.expert.expert import ExpertDronePolicy
from hetswarm_marl.envs.layout import drone_layout

P = APFParams()
LAYOUT = drone_layout(k_obstacles=4, n_mates=1, diag=12.0, z_max=3.0, v_obs=3.0)


def _entries(*rows: tuple[float, ...]) -> list[float]:
    """Obstacle entries (near_dx, near_dy, dist, vx, vy, radius, is_low, valid), padded to 4."""
    out = [v for r in rows for v in r]
    return out + [0.0, 0.0, 12.0, 0.0, 0.0, 0.0, 0.0, 0.0] * (4 - len(rows))


def _drone_obs(goal=(3.0, 0.0, 0.0), obstacles=(), mates=None) -> np.ndarray:
    rows = np.zeros((4, 8), np.float32)
    rows[:, 2] = 12.0
    for k, r in enumerate(obstacles):
        rows[k] = r
    m = np.zeros((1, 7), np.float32) if mates is None else np.asarray(mates, np.float32)
    return LAYOUT.pack(
        {
            "position": (1.0, 0.0, 1.0),
            "velocity": (0.0, 0.0, 0.0),
            "goal_rel": goal,
            "obstacles": rows,
            "teammates": m,
            "time_left_frac": 1.0,
        }
    )


def test_attraction_points_at_goal_with_constant_magnitude_far_away():
    fx, fy = attraction(3.0, 4.0, P)
    assert math.hypot(fx, fy) == pytest.approx(P.k_att)
    assert (fx, fy) == pytest.approx((0.6 * P.k_att, 0.8 * P.k_att))


def test_attraction_shrinks_linearly_near_the_goal():
    d = P.goal_slow_radius / 2
    assert math.hypot(*attraction(d, 0.0, P)) == pytest.approx(P.k_att / 2)
    assert attraction(0.0, 0.0, P) == (0.0, 0.0)


def test_repulsion_is_zero_beyond_the_influence_distance():
    assert repulsion_magnitude(P.d_safe + 1e-6, P) == 0.0
    assert repulsion_magnitude(P.d_safe, P) == pytest.approx(0.0)
    vals = _entries((0.6, 0.0, 0.6, 0, 0, 0.2, 0, 1))
    assert obstacle_repulsion(vals, 0, 4, P) == (0.0, 0.0)


def test_repulsion_follows_eq1_inside_the_influence_distance():
    d = 0.3
    assert repulsion_magnitude(d, P) == pytest.approx(P.k_rep * (1 / d - 1 / P.d_safe))


def test_repulsion_pushes_away_from_the_nearest_surface_point():
    # obstacle surface 0.2 m ahead (+x) and slightly left (+y) of the drone
    vals = _entries((0.2, 0.05, math.hypot(0.2, 0.05), 0, 0, 0.2, 0, 1))
    fx, fy = obstacle_repulsion(vals, 0, 4, P)
    assert fx < 0 and fy < 0
    assert math.atan2(fy, fx) == pytest.approx(math.atan2(-0.05, -0.2))


def test_repulsion_stays_bounded_at_and_inside_the_surface():
    cap = P.k_rep * (1 / P.d_min - 1 / P.d_safe)
    for dist in (1e-9, 0.0, -0.05):
        vals = _entries((0.01, 0.0, dist, 0, 0, 0.2, 0, 1))
        fx, fy = obstacle_repulsion(vals, 0, 4, P)
        assert math.isfinite(fx) and math.hypot(fx, fy) <= cap + 1e-9


def test_inside_an_obstacle_the_push_leads_out_through_the_nearest_surface():
    # centre inside: the nearest surface point lies 0.05 m to +x, so the way out is +x
    vals = _entries((0.05, 0.0, -0.05, 0, 0, 0.2, 0, 1))
    fx, _ = obstacle_repulsion(vals, 0, 4, P)
    assert fx > 0


def test_padding_rows_are_ignored():
    vals = _entries((0.1, 0.0, 0.1, 0, 0, 0.2, 0, 0))
    assert obstacle_repulsion(vals, 0, 4, P) == (0.0, 0.0)


def test_drone_flies_toward_the_goal_at_cruise_speed_in_free_space():
    pol = ExpertDronePolicy(LAYOUT, P, max_speed_xy=1.0, max_speed_z=0.5)
    act, _ = pol.predict(_drone_obs(goal=(3.0, 4.0, 0.0)))
    assert act.dtype == np.float32 and act.shape == (3,)
    assert act[:2] == pytest.approx(np.array([0.6, 0.8]) * P.cruise_speed, abs=1e-6)
    assert act[2] == 0.0


def test_drone_veers_away_from_an_obstacle_ahead():
    # tall obstacle 0.15 m ahead, a little to the left of the line to the goal
    near = (0.15, 0.03, math.hypot(0.15, 0.03), 0, 0, 0.2, 0, 1)
    act, _ = ExpertDronePolicy(LAYOUT, P).predict(_drone_obs(obstacles=[near]))
    assert act[0] < 0.0 and act[1] < 0.0


def test_drone_avoids_another_drone():
    mate = [[0.2, 0.05, 0.0, 0.0, 0.0, 0.0, 1.0]]
    act, _ = ExpertDronePolicy(LAYOUT, P).predict(_drone_obs(goal=(0.0, 0.0, 0.0), mates=mate))
    assert act[0] < 0.0


def test_drone_climbs_before_moving_sideways():
    act, _ = ExpertDronePolicy(LAYOUT, P).predict(_drone_obs(goal=(3.0, 0.0, 0.8)))
    assert act[0] == 0.0 and act[1] == 0.0 and act[2] == pytest.approx(1.0)


def test_escape_engages_only_after_a_stall_and_keeps_its_side():
    p = APFParams(escape=True)
    esc = StallEscape(p, dt=0.1)
    # progressing: no escape
    for k in range(30):
        assert esc.update(5.0 - 0.1 * k, -1.5, 0.0, 1.5, 0.0) == (0.0, 0.0)
    # stalled with attraction slightly to the left of the head-on repulsion
    steps = int(p.stall_window_s / 0.1) + 2
    forces = [esc.update(2.0, -1.5, 0.0, 1.5, 0.01) for _ in range(steps)]
    assert forces[0] == (0.0, 0.0)
    tx, ty = forces[-1]
    assert tx == pytest.approx(0.0, abs=1e-9) and ty == pytest.approx(p.k_tan)
    # the side stays locked while the escape holds, even if the attraction swaps sides
    assert esc.update(2.0, -1.5, 0.0, 1.5, -0.01)[1] == pytest.approx(p.k_tan)
    assert esc.active
    esc.reset()
    assert not esc.active


def test_drone_speed_is_the_force_it_feels():
    """Attraction alone gives the cruise speed; repulsion adding along the way makes the drone
    faster (the paper: agents move faster near obstacles), up to force_clip * cruise / k_att."""
    pol = ExpertDronePolicy(LAYOUT, P)
    pol.predict(_drone_obs(goal=(3.0, 0.0, 0.0)))
    assert pol.diagnostics["commanded_speed"] == pytest.approx(P.cruise_speed)
    # obstacle surface 0.2 m behind and a little beside: its push adds along the way
    behind = (-0.2, 0.05, math.hypot(0.2, 0.05), 0, 0, 0.2, 0, 1)
    act, _ = pol.predict(_drone_obs(goal=(3.0, 0.0, 0.0), obstacles=[behind]))
    speed = pol.diagnostics["commanded_speed"]
    assert speed > 1.5 * P.cruise_speed
    assert speed == pytest.approx(math.hypot(act[0], act[1]), rel=1e-6)
    assert speed <= P.force_clip * P.cruise_speed / P.k_att + 1e-9
    assert pol.diagnostics["apf_force"] > P.force_clip  # reported before the clip
    saturated = ExpertDronePolicy(LAYOUT, APFParams(force_clip=P.k_att))  # the old law
    saturated.predict(_drone_obs(goal=(3.0, 0.0, 0.0), obstacles=[behind]))
    assert saturated.diagnostics["commanded_speed"] == pytest.approx(P.cruise_speed)


def test_paper_faithful_defaults():
    assert (P.k_att, P.k_rep, P.d_safe, P.force_clip) == (1.5, 1.5, 0.45, 3.0)
    assert P.escape is False
    with pytest.raises(ValueError, match="d_min"):
        APFParams(d_min=0.5)
