"""Eq. 2 shapes how the rover follows in the env: a scripted leader cruises along a line and
stops; a softer link makes the rover lag and overshoot more, a stiffer one less."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from hetswarm_marl.scenarios.spec import AgentSpec, ScenarioSpec

LINE = ScenarioSpec(
    name="line",
    drones=(AgentSpec((0.7, 0.0), (9.3, 0.0)),),
    rovers=(AgentSpec((0.3, 0.0), (9.3, -2.0)),),  # goal far off: no goal capture
)
CTRL_HZ = 48
CLIMB, CRUISE, SETTLE = 2 * CTRL_HZ, 10 * CTRL_HZ, 8 * CTRL_HZ
TRAIL = 0.3


def _follow(env, overrides: dict) -> tuple[float, float]:
    """(cruise lag, overshoot) in m: the leader's lead over the rover in the last 2 s of a
    0.35 m/s cruise, and how far the rover ends beyond its resting point (TRAIL behind the
    stopped leader; the rover does not back up along the path)."""
    team = make_expert_team(env, "paper", overrides)
    obs, _ = env.reset(seed=1, options={"scenario": LINE})
    rover = team["rover_0"]
    lags = []
    infos = {}
    for n in range(CLIMB + CRUISE + SETTLE):
        vx = 0.35 if CLIMB <= n < CLIMB + CRUISE else 0.0
        vz = float(np.clip(2.0 * (1.0 - obs["drone_0"][2]), -1.0, 1.0))
        drone_act = np.array([vx, 0.0, vz], np.float32)
        rover_act, _ = rover.predict(obs["rover_0"])
        obs, _, _, _, infos = env.step({"drone_0": drone_act, "rover_0": rover_act})
        assert env.agents, infos
        if CLIMB + CRUISE - 2 * CTRL_HZ <= n < CLIMB + CRUISE:
            lags.append(infos["drone_0"]["position"][0] - infos["rover_0"]["position"][0])
    rest = infos["drone_0"]["position"][0] - TRAIL
    return float(np.mean(lags)), float(infos["rover_0"]["position"][0] - rest)


@pytest.fixture(scope="module")
def env():
    e = hetswarm_marl.parallel_env(scenario=LINE)
    yield e
    e.close()


def test_stiffer_link_lags_and_overshoots_less(env):
    stiff = _follow(env, {"impedance.stiffness": 9.0, "impedance.damping": 5.0})
    soft = _follow(env, {"impedance.stiffness": 1.0, "impedance.damping": 1.0})
    # cruise lag: trail + d v / k (0.19 m stiff, 0.35 m soft) plus a little tracking error
    assert stiff[0] == pytest.approx(TRAIL + 5.0 * 0.35 / 9.0, abs=0.05)
    assert soft[0] == pytest.approx(TRAIL + 1.0 * 0.35 / 1.0, abs=0.05)
    assert soft[0] > stiff[0] + 0.1
    # overshoot past the resting point when the leader stops
    assert soft[1] > stiff[1] + 0.05
    assert stiff[1] < 0.08
