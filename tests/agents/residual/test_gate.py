"""Threat gate: open only near fast obstacles; training wrapper and deployed policy agree."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from agents.residual import (
    GatedRepeat,
    GateParams,
    ResidualActionWrapper,
    ResidualPolicy,
    ThreatGate,
    ThreatView,
)
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES
from hetswarm_marl.scenarios.suites import get_suite
from hetswarm_marl.wrappers import SingleAgentEnv

REPEAT = 6


def _obs_with(layout, speed: float, dist: float, valid: float = 1.0) -> np.ndarray:
    k, f = layout.shapes["obstacles"]
    rows = np.zeros((k, f), np.float32)
    row = dict.fromkeys(OBSTACLE_FEATURES, 0.0) | {
        "near_dx": dist,
        "dist": dist,
        "vy": speed,
        "radius": 0.25,
        "valid": valid,
    }
    rows[0] = [row[name] for name in OBSTACLE_FEATURES]
    obs = np.zeros(layout.size, np.float32)
    sl = layout.slices["obstacles"]
    obs[sl.start : sl.start + k * f] = rows.ravel()
    return obs


@pytest.mark.parametrize("agent", ["drone_0", "rover_0"])
def test_gate_opens_only_for_a_fast_obstacle_within_range(agent):
    env = hetswarm_marl.parallel_env(scenario="failure")
    gate = ThreatGate(env.obs_layout(agent), GateParams(min_speed=0.35, max_distance=2.0))
    layout = env.obs_layout(agent)
    assert gate(_obs_with(layout, speed=1.2, dist=1.5))
    assert not gate(_obs_with(layout, speed=0.24, dist=0.5))  # slow background mover
    assert not gate(_obs_with(layout, speed=1.2, dist=2.5))  # fast but far
    assert not gate(_obs_with(layout, speed=1.2, dist=1.0, valid=0.0))  # padding row
    env.close()


def test_bad_gate_parameters_name_the_field():
    with pytest.raises(ValueError, match="gate.max_distance"):
        GateParams(max_distance=0.0)
    with pytest.raises(ValueError, match="gate.min_speed"):
        GateParams(min_speed=-1.0)


@pytest.mark.parametrize(
    "field, value",
    [
        ("min_speed", 1e300),  # its square overflowed: OverflowError at the first call
        ("min_speed", math.inf),  # a gate that can never open
        ("min_speed", math.nan),
        ("min_speed", "0.3"),  # TypeError from the comparison
        ("max_distance", math.nan),
        ("max_distance", math.inf),
        ("max_distance", True),
    ],
)
def test_non_finite_or_non_numeric_gate_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"gate.{field} must be"):
        GateParams(**{field: value})


def test_a_threat_view_refuses_a_negative_or_non_finite_speed():
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    layout = env.obs_layout("drone_0")
    env.close()
    for bad in (-1.0, math.nan, 1e300):
        with pytest.raises(ValueError, match="threat view min_speed must be"):
            ThreatView(layout, min_speed=bad)

    for bad in (0, 10**9, 2.5, True, "2"):  # 10**9 built a Box of 10**10 entries
        with pytest.raises(ValueError, match="n_threats must be an integer in"):
            ThreatView(layout, n_threats=bad)


class TanhResidual:
    """A deterministic stand-in for a trained residual: delta = tanh of some inputs."""

    def __init__(self, n: int):
        self.n = n

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, np.float32)
        return np.tanh(obs[: self.n] + obs[-self.n :]).astype(np.float32), state

    def reset(self) -> None:
        pass


def _spec():
    return get_suite("failure", 5, seed=3)[4]  # speed ratio 3: the gate opens mid-route


def _view(env, agent, threat: bool):
    return ThreatView(env.obs_layout(agent)) if threat else None


def _training_rollout(agent: str, spec, seed: int, threat: bool = False):
    """Executed actions (one per env step) and decision count through GatedRepeat."""
    env = hetswarm_marl.parallel_env(scenario="failure")
    team = make_expert_team(env)
    partners = {a: p for a, p in team.items() if a != agent}
    view = ResidualActionWrapper(
        SingleAgentEnv(env, agent, partners), team[agent], 0.7, True, _view(env, agent, threat)
    )
    executed: list[np.ndarray] = []
    inner_step = view.step

    def record(action):
        out = inner_step(action)
        executed.append(out[4]["executed_action"])
        return out

    view.step = record
    gate = ThreatGate(env.obs_layout(agent))
    gated = GatedRepeat(view, gate, REPEAT)
    residual = TanhResidual(view.env.action_space.shape[0])
    obs, _ = gated.reset(seed=seed, options={"scenario": spec})
    skipped_at_reset = len(executed)
    decisions, steps = 0, skipped_at_reset
    while True:
        assert gate(view.last_raw_observation), "a decision was asked for with the gate closed"
        obs, _, term, trunc, info = gated.step(residual.predict(obs)[0])
        decisions += 1
        steps += info["env_steps"]
        if term or trunc:
            break
    assert steps == len(executed)
    env.close()
    return executed, decisions, skipped_at_reset


def _deployed_rollout(agent: str, spec, seed: int, threat: bool = False):
    env = hetswarm_marl.parallel_env(scenario="failure")
    team = make_expert_team(env)
    n = env.action_space(agent).shape[0]
    base = make_expert_team(env)[agent]
    gate = ThreatGate(env.obs_layout(agent))
    view = _view(env, agent, threat)
    team[agent] = ResidualPolicy(base, TanhResidual(n), 0.7, True, REPEAT, gate, view)
    obs, _ = env.reset(seed=seed, options={"scenario": spec})
    for p in team.values():
        p.reset()
    executed = []
    while env.agents:
        acts = {a: team[a].predict(obs[a])[0] for a in env.agents}
        executed.append(acts[agent])
        obs, *_ = env.step(acts)
    env.close()
    return executed


@pytest.mark.parametrize("threat", [False, True], ids=["full", "threat-view"])
@pytest.mark.parametrize("agent", ["drone_0", "rover_0"])
def test_gated_training_and_deployment_execute_the_same_actions(agent, threat):
    spec, seed = _spec(), 11
    trained, decisions, skipped = _training_rollout(agent, spec, seed, threat)
    deployed = _deployed_rollout(agent, spec, seed, threat)
    assert skipped > 48, "the gate should stay closed for the first second at least"
    assert 0 < decisions < len(trained) / REPEAT
    assert len(trained) == len(deployed)
    np.testing.assert_array_equal(np.array(trained), np.array(deployed))


def test_while_closed_the_expert_acts_unchanged():
    spec, seed = _spec(), 11
    trained, _, skipped = _training_rollout("drone_0", spec, seed)
    env = hetswarm_marl.parallel_env(scenario="failure")
    team = make_expert_team(env)
    obs, _ = env.reset(seed=seed, options={"scenario": spec})
    for t in range(skipped):
        acts = {a: team[a].predict(obs[a])[0] for a in env.agents}
        np.testing.assert_array_equal(trained[t], acts["drone_0"])
        obs, *_ = env.step(acts)
    env.close()


def test_reset_gives_up_with_a_clear_error_when_the_gate_never_opens():
    static = dataclasses.replace(get_suite("paper-static", 1)[0], time_limit_s=0.5)
    env = hetswarm_marl.parallel_env(scenario=static)
    team = make_expert_team(env)
    partners = {a: p for a, p in team.items() if a != "drone_0"}
    view = ResidualActionWrapper(SingleAgentEnv(env, "drone_0", partners), team["drone_0"], 0.5)
    gated = GatedRepeat(view, ThreatGate(env.obs_layout("drone_0")), 24)
    with pytest.raises(RuntimeError, match="gate never opened"):
        gated.reset(seed=0)
    env.close()
