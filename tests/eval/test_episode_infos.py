"""eval decodes the env's numeric infos: records and trajectories keep the outcome's names."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import eval.episode as episode
import hetswarm_marl
from eval.episode import load_trajectory, run_task, save_result
from eval.tasks import EpisodeTask


class Constant:
    """A policy that always gives the same action."""

    def __init__(self, action):
        self.action = np.asarray(action, np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.action, state

    def reset(self) -> None:
        pass


def _task(spec) -> EpisodeTask:
    return EpisodeTask("custom", 0, spec, 0, 0, (("drone_0", "zero"), ("rover_0", "zero")))


def test_a_collision_is_recorded_by_name(monkeypatch, wall_ahead, tmp_path):
    team = {"drone_0": Constant([0.6, 0.0, 0.0]), "rover_0": Constant([0.0, 0.0])}
    monkeypatch.setattr(episode, "build_team", lambda *args: team)  # flies into the wall
    env = hetswarm_marl.parallel_env(scenario=wall_ahead)
    try:
        result = run_task(env, _task(wall_ahead))
    finally:
        env.close()
    rec = result.record
    assert rec["termination_reason"] == "collision" and rec["success"] is False
    assert (rec["collision_agent"], rec["collision_kind"]) == ("drone_0", "tall")
    assert json.loads(json.dumps(rec)) == rec
    save_result(result, tmp_path)
    traj, _ = load_trajectory(tmp_path / rec["trajectory"])
    assert traj.termination_reason == "collision"
    assert traj.collided_with["drone_0"][-1] == "tall"
    assert set(traj.collided_with["rover_0"]) == {None}


def test_a_time_limit_is_recorded_by_name(open_field):
    spec = replace(open_field, time_limit_s=0.25)
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        rec = run_task(env, _task(spec)).record
    finally:
        env.close()
    assert rec["termination_reason"] == "time_limit"
    assert rec["steps"] == 12 and rec["collision_kind"] is None
    assert rec["success"] is False and rec["completion_time_s"] is None


@pytest.mark.parametrize("code", [7, -1])
def test_an_unknown_code_is_refused_with_its_name(code):
    rec = episode.Recorder(["drone_0"], {})
    info = {"t": 0.0, "position": np.zeros(3), "collided_with": code}
    with pytest.raises(ValueError, match=f"unknown collided_with code {code}"):
        rec.add({"drone_0": info})
