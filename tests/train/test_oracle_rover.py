"""``train.oracle_rover``: the privileged rover teacher's check predicts movers by their true
future (the same margins as the expert's while a mover goes straight, other ones once it turns
round inside the horizon), and ``python -m train.distill`` distils it into a rover residual
that ``python -m eval``'s loader reads."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.expert import make_expert_team
from agents.expert.avoidance import AvoidParams, MovingObstacleCheck, arc_table
from agents.expert.follower import Obstacle
from agents.residual import ThreatView, compose
from agents.residual.distill import teacher_delta
from agents.sb3 import load_policy
from hetswarm_marl.scenarios.spec import ObstacleSpec
from hetswarm_marl.sim.motion import Motion
from tests.train.conftest import failure_env_fixture, short_distill_config
from train import distill
from train.oracle_rover import OracleCheck, OracleRoverTeacher

CONFIG = "train/configs/distill_rover_oracle.yaml"
LANE = Motion(kind="linear", speed=1.0, points=((2.0, -2.0), (2.0, 2.0)))
"""A crosser sweeping x = 2 between y = -2 and y = +2 at 1 m/s (from -2 at t = 0)."""


def _margins(t0: float) -> tuple[list[float], list[float]]:
    """Margins of every candidate arc of a rover at the origin heading +x, against the crosser
    at time ``t0``, by the expert's check and by the oracle's."""
    spec = ObstacleSpec("tall", (2.0, 0.0), radius=0.25, motion=LANE)
    now = LANE.position_at(spec.position, t0)
    vel = LANE.velocity_at(spec.position, t0)
    ob = Obstacle(now[0], now[1], 0.25, vel[0], vel[1])
    base = MovingObstacleCheck(AvoidParams())
    oracle = OracleCheck(base, lambda: (t0, [(spec, now)]))
    n = len(base._times)
    arcs = [arc_table(v, w, base._times) for v in (0.6, 0.3, 0.0) for w in (-1.5, 0.0, 1.5)]
    expert = [base._path_margin(a, ob, n, 0.3, 0.0, 0.0, 1.0, 0.0) for a in arcs]
    known = [oracle._path_margin(a, ob, n, 0.3, 0.0, 0.0, 1.0, 0.0) for a in arcs]
    return expert, known


def test_the_oracle_agrees_with_constant_velocity_while_the_mover_goes_straight():
    expert, known = _margins(0.5)  # at y = -1.5 heading +y; it turns at +2, 3.5 s away
    np.testing.assert_allclose(known, expert, rtol=0, atol=1e-9)


def test_the_oracle_sees_a_turn_the_constant_velocity_check_misses():
    expert, known = _margins(3.2)  # at y = +1.2 heading +y; it turns at +2 in 0.8 s
    assert not np.allclose(known, expert, atol=1e-3)


rover_env = pytest.fixture(scope="module")(failure_env_fixture)


def test_the_teacher_agrees_with_the_expert_without_movers_and_its_label_composes(rover_env):
    env, obs = rover_env
    teacher = OracleRoverTeacher(env, "rover_0")
    expert = make_expert_team(env)["rover_0"]
    view = ThreatView(env.obs_layout("rover_0"))
    o = np.asarray(obs["rover_0"], np.float32)
    base = np.asarray(expert.predict(o)[0], np.float32)
    teacher.advance(o)
    assert teacher.corrected(o, base) is base  # no mover near at the start: the same command
    other = np.clip(base + np.float32(0.4), -1, 1)
    teacher._action = other  # a correction, as the oracle's evasion makes
    delta = teacher_delta(teacher, view, o, base, 1.5)
    np.testing.assert_allclose(compose(base, view.to_world(delta, o), 1.5), other, atol=1e-6)


@pytest.fixture
def short_config(tmp_path):
    return short_distill_config(tmp_path, CONFIG, 20.0, 1)  # long enough to meet the crosser


def test_a_short_rover_run_writes_a_rover_residual_eval_loads(tmp_path, short_config, rover_env):
    out = tmp_path / "run"
    args = ["--config", str(short_config), "--out", str(out), "--episodes", "2"]
    assert distill.main([*args, "--rounds", "1", "--episodes-per-round", "1", "--epochs", "2"]) == 0
    summary = json.loads((out / "distill.json").read_text())
    assert summary["teacher"] == "oracle-rover"
    assert [s["stage"] for s in summary["stages"]] == ["bc", "dagger-1"]
    assert summary["stages"][0]["new_pairs"] > 0
    env, obs = rover_env
    policy = load_policy(str(out / "stages" / "dagger-1"), env, "rover_0")
    action = policy.predict(np.asarray(obs["rover_0"], np.float32))[0]
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
