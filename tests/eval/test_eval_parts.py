"""Parts of the harness: statistics, summary rows, store, policies, recorder, body clearance."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import eval.policies as policies
import hetswarm_marl
from eval.config import RunConfig
from eval.episode import Recorder, run_task
from eval.policies import PolicyError, build_team, check_spec, parse_assignments
from eval.runner import Worker
from eval.stats import mean_ci, paired_diff_ci, t975, wilson
from eval.store import RunMismatch, open_run, read_records
from eval.summary import markdown, summary_rows
from eval.tasks import build_tasks, episode_seed
from eval.video import FrameSampler
from hetswarm_marl.metrics import episode_metrics


def test_wilson_and_t_intervals():
    lo, hi = wilson(27, 30)
    assert (lo, hi) == (pytest.approx(0.7435, abs=1e-3), pytest.approx(0.9654, abs=1e-3))
    assert wilson(0, 5)[0] == 0.0 and wilson(5, 5)[1] == 1.0
    assert t975(1) == 12.706 and t975(30) == 2.042
    assert t975(31) == pytest.approx(2.0395, abs=2e-3)
    assert t975(10_000) == pytest.approx(1.96, abs=1e-3)
    mean, lo, hi, n = mean_ci([1.0, 2.0, 3.0, None, float("nan")])
    assert (mean, n) == (2.0, 3)
    assert hi - mean == pytest.approx(4.303 * 1.0 / math.sqrt(3))
    assert mean_ci([5.0])[1:] == (None, None, 1)


def test_paired_difference_interval_uses_the_pairs_only():
    a = [0.30, 0.32, 0.34, None, 0.40]
    b = [0.35, 0.35, 0.35, 0.35, float("nan")]
    mean, lo, hi, n = paired_diff_ci(a, b)  # pairs 0-2 only: differences -0.05, -0.03, -0.01
    assert (mean, n) == (pytest.approx(-0.03), 3)
    assert hi - mean == pytest.approx(4.303 * 0.02 / math.sqrt(3))
    with pytest.raises(ValueError, match="pairs"):
        paired_diff_ci([1.0], [1.0, 2.0])


def _rec(i, scenario, success, ratio=None, **metrics):
    return {
        "key": f"s|{i}",
        "suite": "s",
        "index": i,
        "scenario": scenario,
        "seed": i,
        "speed_ratio": ratio,
        "policies": "p",
        "success": success,
        "termination_reason": "goal" if success else "collision",
        "collision_agent": None if success else "rover_0",
        "collision_kind": None if success else "low",
        **metrics,
    }


def test_summary_rows_group_by_scenario_and_speed_ratio():
    recs = [
        _rec(i, f"x-{i % 2}", i % 3 != 0, 1.0 + i % 2, **{"rover_0.path_length_m": float(i)})
        for i in range(6)
    ]
    rows = summary_rows(recs)
    groups = [r["group"] for r in rows]
    assert groups == ["all", "scenario=x-0", "scenario=x-1", "speed_ratio=1", "speed_ratio=2"]
    top = rows[0]
    assert (top["episodes"], top["successes"]) == (6, 4)
    assert top["rover_0.path_length_m"] == pytest.approx(2.5)
    assert top["rover_0.path_length_m.n"] == 6
    assert top["collisions"] == {"rover_0:low": 2}
    assert rows[3]["speed_ratio"] == 1.0 and rows[3]["episodes"] == 3
    md = markdown(rows)
    assert "67% (4/6)" in md and "rover_0.path_length_m" in md


def test_store_refuses_another_run_and_repairs_a_torn_line(tmp_path):
    open_run(tmp_path, {"seed": 0})
    open_run(tmp_path, {"seed": 0})  # same identity: fine
    with pytest.raises(RunMismatch, match="seed"):
        open_run(tmp_path, {"seed": 1})
    a, b = (json.dumps(_rec(i, "x", True)) + "\n" for i in range(2))
    (tmp_path / "episodes.jsonl").write_text(a + b + '{"ke')
    assert [r["key"] for r in read_records(tmp_path)] == ["s|0", "s|1"]
    assert (tmp_path / "episodes.jsonl").read_text() == a + b
    (tmp_path / "episodes.jsonl").write_text(a + "garbage\n" + b)
    with pytest.raises(RunMismatch, match="line 2 is not JSON; the file is damaged"):
        read_records(tmp_path)


def test_episode_seeds_depend_on_seed_and_index_only():
    cfg = RunConfig(suites=("smoke",), episodes=3, seed=7)
    seeds = [t.seed for t in build_tasks(cfg)]
    assert seeds == [episode_seed(7, i) for i in range(3)]
    assert len(set(seeds)) == 3
    assert [t.seed for t in build_tasks(replace(cfg, workers=2))] == seeds


def test_policy_specs_and_missing_hooks(tmp_path, monkeypatch):
    agents = ["drone_0", "rover_0"]
    assert parse_assignments([], agents) == {"drone_0": "expert", "rover_0": "expert"}
    assert parse_assignments(["rover_0=zero"], agents)["rover_0"] == "zero"
    with pytest.raises(PolicyError, match="valid"):
        check_spec("nothing-like-this")
    model = tmp_path / "model.zip"
    model.write_bytes(b"")
    check_spec(str(model))  # exists and the hook (agents.sb3.load_policy) imports
    monkeypatch.setitem(policies._HOOKS, "path", (("agents.no_such_loader",), "load_policy"))
    with pytest.raises(PolicyError, match="needs agents.no_such_loader.load_policy"):
        check_spec(str(model))


class _Reporter:
    """A rover policy that drives forward and reports, as its plan, the position it read from
    the observation it acted on (so an aligned record has zero planned deviation)."""

    def __init__(self, layout, link_state=0.0):
        self.at = layout.slices["position"].start
        self.link_state = link_state
        self.diagnostics: dict = {}

    def reset(self):
        self.diagnostics = {}

    def predict(self, obs, deterministic=True):
        x, y = float(obs[self.at]), float(obs[self.at + 1])
        self.diagnostics = {"planned_x": x, "planned_y": y, "link_state": self.link_state}
        return np.array([0.6, 0.0], np.float32), None


def _record_steps(env, team, steps):
    obs, infos = env.reset(seed=0)
    rec = Recorder(list(env.possible_agents), team, {a: env.obs_layout(a) for a in env.agents})
    rec.add(infos, obs)
    for _ in range(steps):
        actions = {a: team[a].predict(obs[a])[0] for a in env.agents}
        rec.add_diagnostics()
        obs, _, _, _, infos = env.step(actions)
        rec.add(infos, obs)
    return rec.trajectory(env, None)


def test_recorder_keeps_policy_diagnostics_aligned_with_the_samples(short_scenarios, tmp_path):
    from eval.episode import load_trajectory, trajectory_bytes
    from eval.tasks import load_scenario_arg

    spec = load_scenario_arg(short_scenarios[0])
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        team = build_team(env, {"drone_0": "zero", "rover_0": "zero"}, spec, 0)
        team["rover_0"] = _Reporter(env.obs_layout("rover_0"), link_state=1.0)
        traj = _record_steps(env, team, 40)
    finally:
        env.close()
    assert set(traj.diagnostics) == {"rover_0"}  # zero policies report nothing
    assert traj.planned["rover_0"].shape == (41, 2)
    assert np.isnan(traj.planned["rover_0"][-1]).all()  # no predict after the last step
    assert np.isfinite(traj.headings["rover_0"]).all() and "drone_0" not in traj.headings
    out = episode_metrics(traj)
    assert out["rover_0.path_length_m"] > 0.3  # it moved, so a one-step shift would show
    assert out["rover_0.deviation_planned_m"] == pytest.approx(0.0, abs=1e-6)
    assert out["rover_0.disconnected_share"] == 1.0
    assert out["rover_0.min_clearance_body_m"] < out["rover_0.min_clearance_m"]
    path = tmp_path / "t.npz"
    path.write_bytes(trajectory_bytes(traj, spec))
    again, _ = load_trajectory(path)
    assert episode_metrics(again) == out  # what the figures and re-summaries see


def test_bad_policy_diagnostics_name_the_agent(short_scenarios):
    from eval.tasks import load_scenario_arg

    spec = load_scenario_arg(short_scenarios[0])
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        team = build_team(env, {"drone_0": "zero", "rover_0": "zero"}, spec, 0)
        team["rover_0"] = _Reporter(env.obs_layout("rover_0"), link_state="linked")
        with pytest.raises(TypeError, match=r"rover_0: policy.diagnostics\['link_state'\]"):
            _record_steps(env, team, 2)
    finally:
        env.close()


def test_body_clearance_is_zero_where_the_rover_touches_a_low_obstacle():
    from hetswarm_marl.scenarios.spec import AgentSpec, ObstacleSpec, ScenarioSpec

    spec = ScenarioSpec(
        name="bump",
        drones=(AgentSpec(start=(0.0, 2.0), goal=(5.0, 2.0)),),
        rovers=(AgentSpec(start=(0.0, 0.0), goal=(5.0, 0.0)),),
        obstacles=(ObstacleSpec(kind="low", position=(1.5, 0.0), radius=0.2),),
        time_limit_s=10.0,
    )
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        team = {"drone_0": build_team(env, {"drone_0": "zero"}, spec, 0)["drone_0"]}
        team["rover_0"] = _Reporter(env.obs_layout("rover_0"))
        obs, infos = env.reset(seed=0)
        rec = Recorder(list(env.possible_agents), team, {a: env.obs_layout(a) for a in env.agents})
        rec.add(infos, obs)
        for _ in range(480):  # bounded: 10 s
            actions = {a: team[a].predict(obs[a])[0] for a in env.agents}
            obs, _, _, _, infos = env.step(actions)
            rec.add(infos, obs)
            if not env.agents:
                break
        traj = rec.trajectory(env, "collision")
    finally:
        env.close()
    assert traj.collided_with["rover_0"][-1] == "low"
    out = episode_metrics(traj)
    # the chassis front (0.18 m ahead of the centre) touched it: centre clearance ~0.18 m
    assert out["rover_0.min_clearance_m"] == pytest.approx(0.18, abs=0.03)
    assert out["rover_0.min_clearance_body_m"] == pytest.approx(0.0, abs=0.02)
    assert out["failure_cause"] == "static_obstacle"


def test_metric_clearance_matches_the_env_infos(short_scenarios):
    cfg = RunConfig(
        scenario_files=(short_scenarios[1],),
        suites=(),
        policies=(("drone_0", "random"), ("rover_0", "random")),
    )
    (task,) = build_tasks(cfg)
    worker = Worker()
    env = worker.env_for(task)
    try:
        env.reset(seed=task.seed, options={"scenario": task.scenario})
        team = build_team(env, dict(task.policies), task.scenario, task.seed)
        obs, infos = env.reset(seed=task.seed, options={"scenario": task.scenario})
        lows = {a: infos[a]["min_clearance"] for a in env.agents}
        while env.agents:
            obs, _, _, _, infos = env.step({a: team[a].predict(obs[a])[0] for a in env.agents})
            lows = {a: min(lows[a], infos[a]["min_clearance"]) for a in lows}
        record = run_task(env, task).record
    finally:
        worker.close()
    for a, v in lows.items():
        assert record[f"{a}.min_clearance_m"] == pytest.approx(v, abs=1e-6)


def test_frame_sampler_stays_under_its_cap():
    class Env:
        def render(self):
            return np.zeros((2, 2, 3), np.uint8)

    s = FrameSampler(stride=1, max_frames=10)
    for _ in range(1000):
        s(Env())
    assert 5 <= len(s.frames) <= 10 and s.stride >= 64


def test_ray_backend_gives_the_same_records(tmp_path, short_scenarios):
    pytest.importorskip("ray")
    from eval.runner import run

    cfg = RunConfig(
        suites=(),
        scenario_files=tuple(short_scenarios),
        episodes=2,
        workers=2,
        policies=(("drone_0", "random"), ("rover_0", "zero")),
        progress=False,
        figures=False,
    )
    tasks = build_tasks(cfg)
    recs = {}
    for backend in ("local", "ray"):
        out = Path(tmp_path / backend)
        out.mkdir()
        _, recs[backend] = run(
            replace(cfg, backend=backend, workers=1 if backend == "local" else 2), tasks, out
        )
        assert (out / recs[backend][0]["trajectory"]).exists()
    key = lambda r: r["key"]  # noqa: E731
    assert sorted(recs["local"], key=key) == sorted(recs["ray"], key=key)
    assert json.dumps(recs["ray"])  # JSON-ready


def test_a_policy_without_a_plan_is_a_failed_episode(monkeypatch, short_scenarios):
    import agents.cbs.errors as errors
    import eval.episode as episode

    def no_plan(*args, **kwargs):
        raise errors.PlanningError("goal blocked")

    monkeypatch.setattr(episode, "build_team", no_plan)
    cfg = RunConfig(suites=(), scenario_files=(short_scenarios[0],))
    (task,) = build_tasks(cfg)
    worker = Worker()
    try:
        result = worker.run(task)
    finally:
        worker.close()
    assert result.record["success"] is False
    assert result.record["termination_reason"] == "no_plan"
    assert result.trajectory is None
