"""Failed episodes classified by cause: in the record (from the trajectory) and in the summary."""

from __future__ import annotations

import numpy as np
import pytest

from eval.summary import markdown, summary_rows
from hetswarm_marl import metrics as m
from hetswarm_marl.scenarios.spec import ObstacleSpec
from hetswarm_marl.sim.motion import Motion


@pytest.mark.parametrize(
    ("reason", "kind", "speed", "cause"),
    [
        ("collision", "tall", 0.6, "fast_obstacle"),
        ("collision", "low", 0.4, "moving_obstacle"),  # as fast as the agents: not faster
        ("collision", "low", 0.0, "static_obstacle"),
        ("collision", "tall", None, "obstacle"),  # an old record: speed unknown
        ("collision", "rover", None, "agent"),
        ("collision", "ground", None, "ground"),
        ("out_of_arena", None, None, "out_of_arena"),
        ("time_limit", None, None, "time_out"),
        ("link_broken", None, None, "link_broken"),
        ("no_plan", None, None, "no_plan"),
        (None, None, None, "other"),
    ],
)
def test_failure_cause_of_each_ending(reason, kind, speed, cause):
    assert m.failure_cause(False, reason, kind, speed) == cause
    assert cause in m.FAILURE_CAUSES
    assert m.failure_cause(True, "goal") is None


def _collision(obstacles, rover_xy, t_hit):
    n = int(round(t_hit / 0.5)) + 1
    times = np.arange(n) * 0.5
    rover = np.tile([*rover_xy, 0.0], (n, 1))
    hits = [None] * (n - 1) + [obstacles[0].kind]
    return m.Trajectory(
        times=times,
        positions={"drone_0": np.tile([0.0, 3.0, 1.0], (n, 1)), "rover_0": rover},
        obstacles=tuple(obstacles),
        leaders={"rover_0": "drone_0"},
        collided_with={"drone_0": [None] * n, "rover_0": hits},
        termination_reason="collision",
    )


def test_the_record_names_the_speed_of_the_obstacle_that_was_hit():
    # a low obstacle crossing at 0.8 m/s reaches the rover at (0, 0) at t = 2 s; a static low
    # obstacle stands farther away
    mover = ObstacleSpec(
        kind="low",
        position=(0.0, -2.0),
        radius=0.2,
        motion=Motion(kind="linear", speed=0.8, points=((0.0, -2.0), (0.0, 2.0))),
    )
    still = ObstacleSpec(kind="low", position=(1.0, 0.0), radius=0.2)
    out = m.episode_metrics(_collision([mover, still], (0.0, 0.25), 2.0))
    assert out["collision_obstacle_speed_mps"] == pytest.approx(0.8)
    assert out["failure_cause"] == "fast_obstacle"
    slow = ObstacleSpec(kind="low", position=(0.0, -2.0), radius=0.2, motion=Motion())
    out = m.episode_metrics(_collision([still, slow], (0.75, 0.0), 1.0))
    assert out["collision_obstacle_speed_mps"] == 0.0
    assert out["failure_cause"] == "static_obstacle"


def _rec(i, **fields):
    base = {
        "key": f"s|{i}",
        "suite": "paper-dynamic",
        "index": i,
        "scenario": f"x-{i}",
        "seed": i,
        "policies": "p",
        "success": False,
    }
    return base | fields


def test_summary_counts_failures_by_cause_old_records_included():
    records = [
        _rec(0, success=True, termination_reason="goal", failure_cause=None),
        _rec(1, termination_reason="collision", failure_cause="fast_obstacle"),
        _rec(2, termination_reason="collision", failure_cause="fast_obstacle"),
        _rec(3, termination_reason="time_limit", failure_cause="time_out"),
        # written before failure_cause existed: classified from its fields
        _rec(4, termination_reason="collision", collision_kind="tall", collision_agent="drone_0"),
        _rec(5, termination_reason="link_broken", **{"rover_0.deviation_m": 0.45}),
    ]
    row = summary_rows(records)[0]
    assert row["group"] == "all"
    assert row["failure_causes"] == {
        "fast_obstacle": 2,
        "obstacle": 1,
        "time_out": 1,
        "link_broken": 1,
    }
    md = markdown([row])
    assert "fast_obstacle 2, obstacle 1, time_out 1, link_broken 1" in md
    # a metric under its name before the rename still summarises
    assert row["rover_0.deviation_m"] == 0.45 and "| rover_0.deviation_m |" in md
