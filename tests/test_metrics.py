"""hetswarm_marl.metrics on synthetic trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hetswarm_marl import metrics as m
from hetswarm_marl.scenarios.spec import ObstacleSpec
from hetswarm_marl.sim.motion import Motion

DT = 0.1


def line(x0, x1, n, y=0.0, z=0.0):
    x = np.linspace(x0, x1, n)
    return np.column_stack([x, np.full(n, y), np.full(n, z)])


def test_path_length_and_speeds_of_a_straight_line():
    p = line(0.0, 10.0, 101)  # 0.1 m per sample
    assert m.path_length(p) == pytest.approx(10.0)
    v = m.speeds(p, DT)
    assert v.shape == (100,)
    assert np.allclose(v, 1.0)
    s = m.speed_stats(p, DT)
    assert (s.mean, s.max, s.n) == (pytest.approx(1.0), pytest.approx(1.0), 100)


def test_path_length_of_a_square_and_degenerate_paths():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    assert m.path_length(sq) == pytest.approx(4.0)
    assert m.path_length(sq[:1]) == 0.0
    assert m.speeds(sq[:1], DT).size == 0
    assert m.speed_stats(sq[:1], DT) == m.Stats(None, None, 0)


def test_speed_profile_max_of_an_accelerating_path():
    x = 0.5 * np.arange(11) ** 2 * DT**2  # x = t^2 / 2: speed grows
    p = np.column_stack([x, np.zeros(11)])
    v = m.speeds(p, DT)
    assert v.max() == pytest.approx((x[-1] - x[-2]) / DT)
    assert m.speed_stats(p, DT).mean == pytest.approx(x[-1] / (10 * DT))


def test_clearance_cylinder_and_box_centre_to_surface():
    cyl = ObstacleSpec(kind="tall", position=(0.0, 0.0), radius=0.5)
    box = ObstacleSpec(kind="low", position=(5.0, 0.0), shape="box", half_extents=(1.0, 0.5))
    t = np.zeros(3)
    xy = np.array([[2.0, 0.0], [5.0, 2.0], [7.0, 1.5]])
    assert np.allclose(
        m.surface_distances(cyl, xy, t), [1.5, math.hypot(5, 2) - 0.5, math.hypot(7, 1.5) - 0.5]
    )
    assert np.allclose(m.surface_distances(box, xy, t), [2.0, 1.5, math.hypot(1.0, 1.0)])
    inside = m.surface_distances(box, np.array([[5.0, 0.0]]), np.zeros(1))
    assert inside[0] == pytest.approx(-0.5)  # negative inside
    assert m.min_clearance(xy, [cyl, box], t) == pytest.approx(math.hypot(1.0, 1.0))
    assert m.min_clearance(xy, [], t) == math.inf


def test_clearance_follows_a_moving_obstacle():
    # obstacle moves along y from (0, -2) to (0, 2) at 1 m/s; the agent sits at (1, 0)
    ob = ObstacleSpec(
        kind="tall",
        position=(0.0, -2.0),
        radius=0.2,
        motion=Motion(kind="linear", speed=1.0, points=((0.0, -2.0), (0.0, 2.0))),
    )
    times = np.arange(0.0, 4.01, 0.5)
    xy = np.tile([1.0, 0.0], (len(times), 1))
    c = m.clearance_series(xy, [ob], times)
    assert c.argmin() == 4  # t = 2 s: obstacle at (0, 0)
    assert c.min() == pytest.approx(0.8)
    assert c[0] == pytest.approx(math.hypot(1, 2) - 0.2)


def test_drones_avoid_tall_only_rovers_both():
    tall = ObstacleSpec(kind="tall", position=(0.0, 0.0))
    low = ObstacleSpec(kind="low", position=(1.0, 0.0))
    assert m.obstacles_avoided_by("drone_0", [tall, low]) == (tall,)
    assert m.obstacles_avoided_by("rover_0", [tall, low]) == (tall, low)


def test_polyline_distances_and_path_deviation():
    ref = np.array([[0.0, 0.0], [10.0, 0.0]])
    f = line(0.0, 10.0, 11, y=0.5)
    f[5, 1] = 1.5  # one excursion
    dev = m.path_deviation(f, ref)
    assert dev.max == pytest.approx(1.5)
    assert dev.mean == pytest.approx((10 * 0.5 + 1.5) / 11)
    # beyond the end of the reference: distance to the end point
    assert m.polyline_distances(np.array([[13.0, 4.0]]), ref)[0] == pytest.approx(5.0)
    # a single-vertex reference is a point
    assert m.polyline_distances(np.array([[3.0, 4.0]]), ref[:1])[0] == pytest.approx(5.0)
    # masked: only the excursion
    mask = np.zeros(11, bool)
    mask[5] = True
    assert m.path_deviation(f, ref, mask) == m.Stats(1.5, 1.5, 1)
    assert m.path_deviation(f, ref, np.zeros(11, bool)) == m.Stats(None, None, 0)


def test_deviation_from_a_densely_sampled_circle_with_simplification():
    ang = np.linspace(0, np.pi, 2000)
    ref = np.column_stack([np.cos(ang), np.sin(ang)])  # unit half circle
    pts = 1.3 * ref[::100]  # 0.3 m outside it
    exact = m.path_deviation(pts, ref)
    thin = m.path_deviation(pts, ref, spacing_m=0.02)
    assert exact.mean == pytest.approx(0.3, abs=1e-6)
    assert thin.mean == pytest.approx(0.3, abs=1e-4)
    assert len(m.simplify_path(ref, 0.02)) < 200


def test_near_obstacles_mask():
    low = ObstacleSpec(kind="low", position=(5.0, 0.0), radius=0.5)
    p = line(0.0, 10.0, 11, y=0.0)
    near = m.near_obstacles(p, [low], np.zeros(11), within_m=1.0)
    # surface distance |x - 5| - 0.5 <= 1  <=>  3.5 <= x <= 6.5
    assert near.tolist() == [False] * 4 + [True] * 3 + [False] * 4


def test_link_lengths_and_pointwise_deviation():
    lead = line(0.0, 10.0, 11)
    rover = line(-1.0, 9.0, 11, y=-1.0)
    assert np.allclose(m.link_lengths(rover, lead), math.sqrt(2))
    plan = rover[:, :2].copy()
    plan[3] = [np.nan, np.nan]
    plan[4, 1] += 0.4
    s = m.pointwise_deviation(rover, plan)
    assert (s.max, s.n) == (pytest.approx(0.4), 10)


def test_outcome_functions():
    t = np.arange(0, 5.01, 0.5)
    assert m.is_success("goal") and not m.is_success("collision") and not m.is_success(None)
    assert m.completion_time("goal", t) == 5.0
    assert m.completion_time("time_limit", t) is None
    p = line(0.0, 10.0, len(t))
    assert m.arrival_time(p, (8.0, 0.0), 0.3, t) == 4.0
    assert m.arrival_time(p, (8.0, 5.0), 0.3, t) is None


def test_first_collision_is_the_earliest_and_ties_follow_agent_order():
    hits = {"drone_0": [None, None, "tall"], "rover_0": [None, "low", "low"]}
    assert m.first_collision(hits) == m.Collision("rover_0", "low", 1)
    tie = {"drone_0": [None, "tall"], "rover_0": [None, "low"]}
    assert m.first_collision(tie, ["rover_0", "drone_0"]).agent == "rover_0"
    assert m.first_collision({"drone_0": [None, None]}) is None


def test_episode_metrics_of_a_synthetic_team():
    n = 101
    t = np.arange(n) * DT
    drone = line(0.0, 10.0, n, z=1.0)
    rover = line(0.0, 10.0, n, y=-0.5)
    tall = ObstacleSpec(kind="tall", position=(5.0, 1.0), radius=0.2)
    low = ObstacleSpec(kind="low", position=(5.0, -1.5), radius=0.3)
    traj = m.Trajectory(
        times=t,
        positions={"drone_0": drone, "rover_0": rover},
        obstacles=(tall, low),
        leaders={"rover_0": "drone_0"},
        collided_with={"drone_0": [None] * n, "rover_0": [None] * n},
        termination_reason="goal",
        goals={"drone_0": (10.0, 0.0), "rover_0": (10.0, -0.5)},
        goal_tolerance_m=0.25,
    )
    out = m.episode_metrics(traj)
    assert out["success"] is True and out["completion_time_s"] == pytest.approx(10.0)
    assert out["collision_agent"] is None
    assert out["drone_0.path_length_m"] == pytest.approx(10.0)
    assert out["drone_0.min_clearance_m"] == pytest.approx(0.8)  # tall only
    assert out["rover_0.min_clearance_m"] == pytest.approx(0.7)  # low at 1.0 - 0.3
    assert out["rover_0.mean_speed_mps"] == pytest.approx(1.0)
    assert out["rover_0.deviation_from_leader_route_m"] == pytest.approx(0.5)
    assert out["rover_0.deviation_from_leader_route_near_low_m"] == pytest.approx(0.5)
    assert out["rover_0.near_low_samples"] > 0
    assert out["rover_0.link_length_mean_m"] == pytest.approx(0.5)
    assert out["rover_0.arrival_time_s"] == pytest.approx(9.8)  # first sample within 0.25 m
    assert "rover_0.deviation_planned_m" not in out  # no plan recorded
    assert "rover_0.deviation_m" not in out  # renamed: it includes the formation offset
    assert out["failure_cause"] is None


# ---------------------------------------------------------------------- the paper's metrics
def _team(n=101, rover=None, **kw):
    t = np.arange(n) * DT
    drone = line(0.0, 10.0, n, z=1.0)
    rover = line(0.0, 10.0, n, y=-0.5) if rover is None else rover
    base = dict(
        times=t,
        positions={"drone_0": drone, "rover_0": rover},
        leaders={"rover_0": "drone_0"},
        collided_with={"drone_0": [None] * n, "rover_0": [None] * n},
        termination_reason="goal",
        goals={"drone_0": (10.0, 0.0), "rover_0": (10.0, -0.5)},
        goal_tolerance_m=0.25,
    )
    return m.Trajectory(**(base | kw))


def test_deviation_from_the_planned_path_over_the_route_and_near_low_obstacles():
    n = 101
    rover = line(0.0, 10.0, n, y=-0.5)
    rover[45:56, 1] = -0.9  # deflected 0.4 m round the low obstacle at x = 5
    planned = line(0.0, 10.0, n, y=-0.5)[:, :2]
    planned[:, 1] += 0.1  # the plan sits 0.1 m to the side everywhere ...
    planned[45:56, 1] = -0.4  # ... and the rover leaves it by 0.5 m while deflecting
    planned[-1] = np.nan  # the last sample has no plan (no predict after the last step)
    low = ObstacleSpec(kind="low", position=(5.0, -1.5), radius=0.2)
    traj = _team(rover=rover, obstacles=(low,), planned={"rover_0": planned})
    out = m.episode_metrics(traj)
    assert out["rover_0.deviation_planned_m"] == pytest.approx((89 * 0.1 + 11 * 0.5) / 100)
    assert out["rover_0.deviation_planned_max_m"] == pytest.approx(0.5)
    # near = within NEAR_LOW_M of the surface: |y + 1.5| - 0.2 <= 0.75 holds for the 11
    # deflected samples only (0.4 m from the surface); the others are 0.8 m away
    assert out["rover_0.deviation_planned_near_low_m"] == pytest.approx(0.5)
    # the leader's route is 0.5 m away (the formation offset), 0.9 m while deflected
    assert out["rover_0.deviation_from_leader_route_m"] == pytest.approx((90 * 0.5 + 11 * 0.9) / n)
    assert out["rover_0.deviation_from_leader_route_near_low_m"] == pytest.approx(0.9)


def test_share_of_time_disconnected_from_the_leader():
    n = 101
    state = np.zeros(n)
    state[20:45] = 1.0  # linked to a ground obstacle for 25 samples
    state[-1] = np.nan
    traj = _team(diagnostics={"rover_0": {"link_state": state}})
    assert m.episode_metrics(traj)["rover_0.disconnected_share"] == pytest.approx(25 / 100)
    assert "rover_0.disconnected_share" not in m.episode_metrics(_team())


def test_table_ii_time_is_the_leader_drones_arrival_not_the_teams():
    n = 101
    drone = line(0.0, 10.0, n, z=1.0)
    drone[60:] = [10.0, 0.0, 1.0]  # at the goal from t = 6 s
    traj = _team(positions={"drone_0": drone, "rover_0": line(0.0, 10.0, n, y=-0.5)})
    out = m.episode_metrics(traj)
    assert out["leader_arrival_time_s"] == pytest.approx(6.0)
    assert out["completion_time_s"] == pytest.approx(10.0)  # the team's: the rover's arrival
    lost = dict(traj.goals) | {"drone_0": (10.0, 5.0)}
    assert m.episode_metrics(_team(goals=lost))["leader_arrival_time_s"] is None


def test_body_to_surface_clearance_of_the_rover_footprint_and_the_drone():
    from hetswarm_marl.config import QuadrotorParams, RoverParams

    rover, drone = m.rover_footprint(RoverParams()), m.drone_footprint(QuadrotorParams())
    ob = ObstacleSpec(kind="low", position=(1.0, 0.0), radius=0.2)
    xy, t = np.zeros((3, 2)), np.zeros(3)
    yaw = np.array([0.0, np.pi / 2, np.nan])
    d = m.footprint_distances(rover, ob, xy, yaw, t)
    # facing it: 1 - 0.2 - half length 0.18; side on: the wheel's outer edge, 0.15 + 0.05 out;
    # heading unknown: the enclosing circle (body_radius)
    assert d[0] == pytest.approx(0.62)
    assert d[1] == pytest.approx(0.6)
    assert d[2] == pytest.approx(0.8 - RoverParams().body_radius)
    assert m.footprint_distances(drone, ob, xy, None, t) == pytest.approx(0.8 - 0.06)
    traj = _team(
        n=3,
        rover=np.zeros((3, 3)),
        obstacles=(ob,),
        headings={"rover_0": yaw},
        footprints={"rover_0": rover},
        goals={},
    )
    out = m.episode_metrics(traj)
    assert out["rover_0.min_clearance_m"] == pytest.approx(0.8)  # centre-to-surface
    assert out["rover_0.min_clearance_body_m"] == pytest.approx(0.8 - RoverParams().body_radius)
    assert "drone_0.min_clearance_body_m" not in out  # no footprint given


def _boundary(footprint, xy, yaw, n=720):
    """Dense points on the footprint's outline, in the world."""
    pts = []
    hl, hw = footprint.half_length, footprint.half_width
    s = np.linspace(-1, 1, n)
    pts += [np.column_stack([s * hl, np.full(n, v)]) for v in (hw, -hw)]
    pts += [np.column_stack([np.full(n, v), s * hw]) for v in (hl, -hl)]
    a = np.linspace(0, 2 * np.pi, n)
    pts += [np.column_stack([x + r * np.cos(a), y + r * np.sin(a)]) for x, y, r in footprint.discs]
    p = np.vstack(pts)
    c, sn = math.cos(yaw), math.sin(yaw)
    return np.column_stack([xy[0] + c * p[:, 0] - sn * p[:, 1], xy[1] + sn * p[:, 0] + c * p[:, 1]])


def test_footprint_distance_matches_a_dense_outline_for_boxes_and_cylinders():
    from hetswarm_marl.config import RoverParams

    fp = m.rover_footprint(RoverParams())
    rng = np.random.default_rng(3)
    for k in range(40):
        half = tuple(float(h) for h in rng.uniform(0.1, 0.4, 2))
        shape = "box" if k % 2 else "cylinder"
        ob = ObstacleSpec(kind="low", position=(0.0, 0.0), shape=shape, half_extents=half)
        xy, yaw = rng.uniform(-1.0, 1.0, 2), float(rng.uniform(-np.pi, np.pi))
        got = m.footprint_distances(fp, ob, xy[None], np.array([yaw]), np.zeros(1))[0]
        outline = _boundary(fp, xy, yaw)
        ref = m.surface_distances(ob, outline, np.zeros(len(outline))).min()
        if ref > 0.01:  # apart: the outline's nearest point
            assert got == pytest.approx(ref, abs=2e-3), (k, xy, yaw)
        else:  # touching or overlapping
            assert got < 0.01, (k, xy, yaw)


def test_drones_move_faster_near_obstacles_is_measured_while_cruising():
    tall = ObstacleSpec(kind="tall", position=(5.0, 0.6), radius=0.2)  # near: |x - 5| <= 0.25
    x = [0.0]
    while x[-1] < 10.0:  # 0.6 m/s within the APF's reach of the obstacle, 0.3 m/s elsewhere
        x.append(x[-1] + (0.06 if abs(x[-1] - 5.0) <= 0.25 else 0.03))
    x = np.array(x)
    x[:5] = 0.0  # waits at the start: left out (not cruising), like the goal
    n = len(x)
    drone = np.column_stack([x, np.zeros(n), np.ones(n)])
    traj = _team(
        n=n,
        positions={"drone_0": drone, "rover_0": drone.copy()},
        obstacles=(tall,),
        goals={"drone_0": (float(x[-1]), 0.0)},
    )
    out = m.episode_metrics(traj)
    assert out["drone_0.speed_near_obstacles_mps"] == pytest.approx(0.6)
    assert out["drone_0.speed_away_mps"] == pytest.approx(0.3)


def test_a_trajectory_without_samples_has_metrics_of_nothing():
    """An empty trajectory (no sample recorded) was an IndexError inside ``cruising``."""
    low = ObstacleSpec(kind="low", position=(5.0, -1.5), radius=0.3)
    traj = _team(n=0, obstacles=(low,), termination_reason=None)
    out = m.episode_metrics(traj)
    assert out["duration_s"] == 0.0 and out["success"] is False
    assert out["rover_0.path_length_m"] == 0.0
    assert out["rover_0.mean_speed_mps"] is None and out["rover_0.min_clearance_m"] is None
    assert out["rover_0.speed_away_mps"] is None
    assert m.cruising(np.zeros((0, 3)), (1.0, 1.0), 0.5).shape == (0,)
