"""Parts of the harness: statistics, summary rows, store, policies, recorder, paper report."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import hetswarm_marl
from eval.app import RunOutcome
from eval.config import RunConfig
from eval.episode import Recorder, run_task
from eval.paper import report_markdown
from eval.policies import PolicyError, build_team, check_spec, parse_assignments
from eval.runner import Worker
from eval.stats import mean_ci, t975, wilson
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


def _rec(i, scenario, success, ratio=None, **metrics):
    return {
        "key": f"s|{i}",
        "suite": "s",
        "index": i,
        "scenario": scenario,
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
    (tmp_path / "episodes.jsonl").write_text('{"key": "a"}\n{"key": "b"}\n{"ke')
    assert [r["key"] for r in read_records(tmp_path)] == ["a", "b"]
    assert (tmp_path / "episodes.jsonl").read_text() == '{"key": "a"}\n{"key": "b"}\n'
    (tmp_path / "episodes.jsonl").write_text('{"key": "a"}\ngarbage\n{"key": "b"}\n')
    with pytest.raises(RunMismatch, match="damaged"):
        read_records(tmp_path)


def test_episode_seeds_depend_on_seed_and_index_only():
    cfg = RunConfig(suites=("smoke",), episodes=3, seed=7)
    seeds = [t.seed for t in build_tasks(cfg)]
    assert seeds == [episode_seed(7, i) for i in range(3)]
    assert len(set(seeds)) == 3
    assert [t.seed for t in build_tasks(replace(cfg, workers=2))] == seeds


def test_policy_specs_and_missing_hooks(tmp_path):
    agents = ["drone_0", "rover_0"]
    assert parse_assignments([], agents) == {"drone_0": "expert", "rover_0": "expert"}
    assert parse_assignments(["rover_0=zero"], agents)["rover_0"] == "zero"
    with pytest.raises(PolicyError, match="valid"):
        check_spec("nothing-like-this")
    model = tmp_path / "model.zip"
    model.write_bytes(b"")
    try:
        import agents.sb3  # noqa: F401
    except ImportError:
        with pytest.raises(PolicyError, match="agents.sb3.load_policy"):
            check_spec(str(model))
    else:
        check_spec(str(model))  # exists and the hook imports


def test_recorder_keeps_plans_of_policies_that_expose_them(short_scenarios):
    from eval.tasks import load_scenario_arg

    spec = load_scenario_arg(short_scenarios[0])
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        team = build_team(env, {"drone_0": "zero", "rover_0": "zero"}, spec, 0)

        class Planner:  # a rover policy that says where it meant to be
            planned_position = (1.0, -0.5)

        team["rover_0"] = Planner()
        obs, infos = env.reset(seed=0)
        rec = Recorder(list(env.possible_agents), team)
        rec.add(infos)
        for _ in range(5):
            obs, _, _, _, infos = env.step(
                {a: np.zeros(env.action_space(a).shape) for a in env.agents}
            )
            rec.add(infos)
        traj = rec.trajectory(env, None)
    finally:
        env.close()
    assert set(traj.planned) == {"rover_0"} and traj.planned["rover_0"].shape == (6, 2)
    out = episode_metrics(traj)
    start = np.asarray(spec.rovers[0].start)
    assert out["rover_0.planned_deviation_m"] == pytest.approx(
        np.linalg.norm(start - (1.0, -0.5)), abs=0.05
    )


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


def test_paper_report_puts_measured_values_beside_the_paper(tmp_path):
    def outcome(records):
        return RunOutcome(tmp_path, records, summary_rows(records), len(records), 1.0, ())

    static = [
        _rec(
            i,
            f"paper-static-{c}",
            True,
            **{
                "rover_0.deviation_near_low_m": 0.41,
                "drone_0.path_length_m": 8.5,
                "completion_time_s": 26.0,
                "rover_0.min_clearance_m": 0.27,
                "drone_0.min_clearance_m": 0.33,
            },
        )
        for i, c in enumerate("abcd")
    ]
    dynamic = [_rec(i, f"paper-dynamic-{i}", i != 0) for i in range(10)]
    text = report_markdown(
        {"expert-static": outcome(static), "expert-dynamic": outcome(dynamic)},
        "agents.cbs missing",
        0,
    )
    assert "90% (27/30)" in text and "90% (9/10)" in text
    assert "| a | 0.45 | 0.41 |" in text
    assert "8.18 / 8.50" in text and "25.05 / 26.00" in text
    assert "CBS not run: agents.cbs missing" in text
    assert "0.25 / 0.27" in text and "0.38 / 0.33" in text
    assert "n/a" in text  # the dynamic cases and CBS were not run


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
    errors = pytest.importorskip("agents.cbs.errors")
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
