"""Scenario files: round trip, and errors that name the file and the field."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import hetswarm_marl
from hetswarm_marl.config import QuadrotorParams, RoverParams
from hetswarm_marl.scenarios import (
    builtin_names,
    load_builtin,
    load_scenario,
    save_scenario,
    scenario_from_dict,
)
from hetswarm_marl.scenarios.spec import DRONE_RADIUS_M, ROVER_RADIUS_M

GOOD = {
    "name": "mine",
    "arena": {"x_min": 0, "x_max": 10, "y_min": -3, "y_max": 3},
    "drones": [{"start": [0.5, 0.0], "goal": [9.5, 0.0]}],
    "rovers": [{"start": [0.5, -0.6], "goal": [9.5, -0.6]}],
    "obstacles": [
        {"kind": "tall", "position": [3.0, 0.5], "radius": 0.2},
        {"kind": "low", "shape": "box", "position": [5.0, -0.5], "half_extents": [0.2, 0.3]},
        {
            "kind": "tall",
            "position": [6.0, 0.0],
            "motion": {"kind": "linear", "speed": 0.6, "points": [[6.0, -2.0], [6.0, 2.0]]},
        },
    ],
}


DRONE, ROVER = GOOD["drones"][0], GOOD["rovers"][0]


def _circle(radius: float) -> dict:
    return {"kind": "circular", "speed": 1.0, "radius": radius, "points": [[6.0, 0.0]]}


def _loop(*points: list[float]) -> dict:
    return {"kind": "waypoints", "speed": 0.5, "points": [[6.0, -2.0], *points]}


def _write(tmp_path, data, suffix=".yaml"):
    path = tmp_path / f"scenario{suffix}"
    path.write_text(json.dumps(data) if suffix == ".json" else yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_file_loads_and_round_trips(tmp_path, suffix):
    spec = load_scenario(_write(tmp_path, GOOD, suffix))
    assert spec.name == "mine" and len(spec.obstacles) == 3 and spec.obstacles[2].moving
    out = tmp_path / f"again{suffix}"
    save_scenario(spec, out)
    assert load_scenario(out) == spec


def test_env_runs_a_user_scenario_file(tmp_path):
    env = hetswarm_marl.parallel_env(scenario=str(_write(tmp_path, GOOD)))
    env.reset(seed=0)
    assert env.scenario.name == "mine"
    env.close()


def _broken(**changes):
    data = json.loads(json.dumps(GOOD))
    for path, value in changes.items():
        node = data
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if value is KeyError:
            del node[last]
        else:
            node[int(last) if last.isdigit() else last] = value
    return data


@pytest.mark.parametrize(
    "changes,field",
    [
        ({"obstacles__0__position": [0.6, 0.0]}, "obstacles[0]"),  # overlaps the drone's start
        ({"drones__0__goal": [12.0, 0.0]}, "drones[0].goal"),  # outside the arena
        ({"obstacles__1__colour": "red"}, "obstacles[1]"),  # unknown key
        ({"speed_limit": 3}, "<root>"),  # unknown top-level key
        ({"obstacles__0__kind": "medium"}, "obstacles[0].kind"),
        ({"obstacles__2__motion__points": [[6.0, -2.0]]}, "obstacles[2].motion.points"),
        ({"rovers__0__start": KeyError}, "rovers[0].start"),
        ({"obstacles__0__radius": "big"}, "obstacles[0].radius"),
        ({"time_limit_s": -1}, "time_limit_s"),
        ({"drones__0__goal": [0.5, 0.0]}, "drones[0].goal"),  # the goal is the start
        ({"rovers__0__goal": [0.7, -0.6]}, "rovers[0].goal"),  # within goal_tolerance_m of it
        ({"rovers": [ROVER, {"start": [0.5, -0.6], "goal": [9.5, 0.6]}]}, "rovers[1].start"),
        ({"rovers": [ROVER, {"start": [0.5, 0.6], "goal": [9.5, -0.4]}]}, "rovers[1].goal"),
        ({"drones": [DRONE, {"start": [0.5, 0.1], "goal": [9.5, 1.0]}]}, "drones[1].start"),
        ({"obstacles__2__motion": _circle(1e-310)}, "obstacles[2].motion.radius"),
        ({"obstacles__2__motion": _circle(1e-4)}, "obstacles[2].motion.radius"),
        ({"obstacles__2__motion__points": [[6.0, 0.0], [6.0, 1e-310]]}, "motion.points[1]"),
        ({"obstacles__2__motion": _loop([6.0, 2.0], [6.0, 2.0000001])}, "motion.points[2]"),
    ],
)
def test_bad_files_name_file_and_field(tmp_path, changes, field):
    path = _write(tmp_path, _broken(**changes))
    with pytest.raises(ValueError) as err:
        load_scenario(path)
    assert str(path) in str(err.value)
    assert field in str(err.value)


def test_a_goal_at_the_start_names_the_agent_and_the_tolerance(tmp_path):
    """Such an agent counts as arrived before it moves: a run reported 100% success."""
    path = _write(tmp_path, _broken(rovers__0__goal=[0.5, -0.6]))
    with pytest.raises(ValueError, match=r"'rovers\[0\]\.goal'.*goal_tolerance_m.*rover_0"):
        load_scenario(path)


def test_two_rovers_on_one_spot_name_both_agents(tmp_path):
    rovers = [ROVER, {"start": [0.5, -0.6], "goal": [9.5, 0.6]}]
    with pytest.raises(ValueError, match="rover_0 and rover_1 would overlap") as err:
        load_scenario(_write(tmp_path, _broken(rovers=rovers)))
    assert "scenario.yaml" in str(err.value)


def test_close_but_clear_agents_and_small_motions_load_and_run(tmp_path):
    """Spacing is by each vehicle's footprint (drones 0.06 m, rovers 0.22 m in radius); a
    drone may start above a rover; 1 mm circles and zero-length segments (a rest) are fine."""
    data = _broken(
        drones=[DRONE, {"start": [0.5, 0.2], "goal": [9.5, 0.2]}],
        rovers=[
            {"start": [0.5, 0.0], "goal": [9.5, -0.6]},
            {"start": [0.5, -0.5], "goal": [9.5, 0.6]},
        ],
        obstacles__2__motion=_circle(1e-3),
        obstacles__1__motion={"kind": "linear", "speed": 0.5, "points": [[5.0, -0.5]] * 2},
    )
    path = _write(tmp_path, data)
    spec = load_scenario(path)
    assert len(spec.drones) == 2 and len(spec.rovers) == 2
    env = hetswarm_marl.parallel_env(scenario=str(path), n_drones=2, n_rovers=2)
    try:
        env.reset(seed=0)
        obs, *_ = env.step({a: np.zeros(env.action_space(a).shape) for a in env.agents})
        assert all(np.isfinite(o).all() for o in obs.values())
    finally:
        env.close()


def test_env_refuses_a_subnormal_circle_instead_of_crashing_in_step():
    """A 1e-310 m radius once passed and the first step() raised "math domain error"."""
    spec = scenario_from_dict(_broken(obstacles__2__motion=_circle(1e-310)))
    with pytest.raises(ValueError, match=r"'obstacles\[2\]\.motion\.radius'.*at least 0\.001 m"):
        hetswarm_marl.parallel_env(scenario=spec)


def test_default_footprints_match_the_vehicle_configs():
    assert QuadrotorParams().collision_radius == DRONE_RADIUS_M
    assert RoverParams().body_radius == ROVER_RADIUS_M


def test_invalid_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("drones: [unclosed")
    with pytest.raises(ValueError, match="bad.yaml"):
        load_scenario(bad)
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        load_scenario(tmp_path / "nope.yaml")


def test_builtins_match_the_paper_layouts():
    names = builtin_names()
    assert {"paper-static-a", "paper-static-b", "paper-static-c", "paper-static-d"} <= set(names)
    for n in names:
        spec = load_builtin(n)
        route = abs(spec.drones[0].goal[0] - spec.drones[0].start[0])
        assert 8.0 <= route <= 12.0  # the paper's 8-12 m routes
        kinds = {o.kind for o in spec.obstacles}
        assert kinds == {"tall", "low"}
    dyn = load_builtin("paper-dynamic-dense")
    moving = [o for o in dyn.obstacles if o.moving]
    assert {o.kind for o in moving} == {"tall", "low"}
    with pytest.raises(ValueError, match="paper-static-a"):
        load_builtin("paper-static-z")


def test_rovers_clear_for_the_default_chassis_overlap_for_a_longer_one(tmp_path):
    """0.5 m apart clears two default rovers (0.22 m footprints), not two 0.8 m long ones."""
    rovers = [
        {"start": [0.5, 0.0], "goal": [9.5, -0.6]},
        {"start": [0.5, -0.5], "goal": [9.5, 0.6]},
    ]
    path = _write(tmp_path, _broken(rovers=rovers))
    env = hetswarm_marl.parallel_env(scenario=str(path), n_rovers=2)
    env.reset(seed=0)
    env.close()
    long_rover = hetswarm_marl.parallel_env(scenario=str(path), n_rovers=2, rover={"length": 0.8})
    with pytest.raises(ValueError, match="rover_0 and rover_1 would overlap"):
        long_rover.reset(seed=0)
    long_rover.close()
