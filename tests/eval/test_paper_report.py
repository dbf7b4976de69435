"""``python -m eval paper``: which runs it makes (profiles, CBS, the ablation) and what the
report says row by row."""

from __future__ import annotations

import argparse
import json

import pytest

from eval import paper
from eval.app import RunOutcome
from eval.paper import Plan, experiments, make_plan, report_markdown
from eval.policies import PolicyError
from eval.summary import summary_rows


def _args(**kw) -> argparse.Namespace:
    base = dict(
        dynamic_episodes=30,
        failure_episodes=50,
        ablation_episodes=None,
        no_ablation=False,
        no_cbs=False,
    )
    return argparse.Namespace(**(base | kw))


ADDITIONS = {"avoid": {"avoid.enabled": True}, "escape": {"apf.escape": True}}


def _accept(spec: str) -> None:
    return None


def test_the_ablation_is_built_from_the_additions_as_specs(monkeypatch):
    monkeypatch.setattr(paper, "ablation_additions", lambda: (ADDITIONS, None))
    plan = make_plan(_args(), check=_accept)
    assert plan.experts == ("expert:paper", "expert") and plan.cbs == ("cbs:paper", "cbs")
    assert plan.additions == {
        "avoid": "expert:paper,avoid.enabled=true",
        "escape": "expert:paper,apf.escape=true",
    }
    runs = {e.name: e for e in experiments(plan)}
    for name in ("expert-paper-static", "expert-dynamic", "cbs-paper-static", "cbs-cases"):
        assert name in runs, name
    assert runs["expert-paper-dynamic"].episodes == 30
    avoid = runs["ablation-avoid-dynamic"]
    assert (avoid.policy, avoid.suites, avoid.episodes) == (
        "expert:paper,avoid.enabled=true",
        ("paper-dynamic",),
        30,
    )
    assert runs["ablation-escape-failure"].episodes == 50
    assert not any(n.startswith("ablation-paper") for n in runs)  # the main runs are its base
    quick = {e.name: e for e in experiments(make_plan(_args(ablation_episodes=3), _accept))}
    assert quick["ablation-avoid-dynamic"].episodes == 3
    assert quick["ablation-paper-dynamic"].policy == "expert:paper"  # its own baseline
    assert quick["ablation-default-failure"].episodes == 3


def test_what_cannot_run_is_left_out_and_the_report_says_why(monkeypatch):
    monkeypatch.setattr(paper, "ablation_additions", lambda: (ADDITIONS, None))

    def no_cbs_paper(spec: str) -> None:
        if spec == "cbs:paper":
            raise PolicyError("unknown cbs profile 'paper'")

    plan = make_plan(_args(), check=no_cbs_paper)
    assert plan.cbs == ("cbs",)
    assert not any(e.policy == "cbs:paper" for e in experiments(plan))
    text = report_markdown({}, plan, 0)
    assert "`cbs:paper` not run: unknown cbs profile 'paper'" in text
    plan = make_plan(_args(no_ablation=True, no_cbs=True), check=_accept)
    assert not plan.additions and not plan.cbs
    assert not any(e.name.startswith(("ablation-", "cbs")) for e in experiments(plan))


def _rec(i, scenario, success=True, suite="paper-static", **metrics):
    return {
        "key": f"{suite}|{i}|{scenario}",
        "suite": suite,
        "index": i,
        "scenario": scenario,
        "seed": i,
        "policies": "p",
        "success": success,
        "termination_reason": "goal" if success else "collision",
        "failure_cause": None if success else "fast_obstacle",
        **metrics,
    }


def _outcome(tmp_path, records):
    return RunOutcome(tmp_path, records, summary_rows(records), len(records), 1.0, ())


def _static(tmp_path, deviation, arrival, clearance):
    recs = [
        _rec(
            i,
            f"paper-static-{c}",
            **{
                "rover_0.deviation_planned_near_low_m": deviation,
                "rover_0.deviation_planned_m": deviation / 2,
                "rover_0.deviation_from_leader_route_m": 0.5,
                "drone_0.path_length_m": 8.5,
                "rover_0.path_length_m": 9.0,
                "leader_arrival_time_s": arrival,
                "completion_time_s": arrival + 3.0,
                "rover_0.min_clearance_m": clearance,
                "rover_0.min_clearance_body_m": clearance - 0.22,
                "drone_0.min_clearance_m": 0.33,
            },
        )
        for i, c in enumerate("abcd")
    ]
    return _outcome(tmp_path, recs)


def _dynamic(tmp_path, fails, suite="paper-dynamic", n=10):
    recs = [_rec(i, f"{suite}-{i}", i not in fails, suite) for i in range(n)]
    return _outcome(tmp_path, recs)


def test_the_report_names_profile_and_definition_row_by_row(tmp_path):
    plan = Plan(
        experts=("expert:paper", "expert"),
        cbs=("cbs:paper", "cbs"),
        additions={"avoid": "expert:paper,avoid.enabled=true"},
        dynamic_episodes=10,
        ablation_dynamic=10,
    )
    runs = {
        "expert-paper-static": _static(tmp_path, 0.41, 26.0, 0.27),
        "expert-static": _static(tmp_path, 0.30, 28.0, 0.31),
        "expert-paper-dynamic": _dynamic(tmp_path, {0, 1, 2}),
        "expert-dynamic": _dynamic(tmp_path, {0}),
        "cbs-paper-static": _static(tmp_path, 0.0, 30.0, 0.74),
        "ablation-avoid-dynamic": _dynamic(tmp_path, {0}),
    }
    text = report_markdown(runs, plan, 0)
    assert "| a | `expert:paper` | 0.45 | 0.41 | 0.20 | 0.50 |" in text  # Table I
    assert "| a | `expert` | 0.45 | 0.30 |" in text
    # Table II: the leader's arrival beside the paper's time, the team's time after it
    assert "| `expert:paper` | 8.18 / 8.50 | 25.05 / 26.00 | 29.00 |" in text
    # Table III: the paper's CBS values beside the CBS rows, centre / body clearance
    assert "| 1 (paper-static-a) | `cbs:paper` | 10.39 / 9.00 | 7.5 / 8.50 |" in text
    assert "0.73; 0.74 / 0.52" in text and "0.25; 0.27 / 0.05" in text
    assert "| 1 (paper-static-a) | `cbs` | 10.39 / n/a |" in text  # not run: n/a
    # success with its failures by cause, and the paired ablation difference (+20 points)
    assert "| `expert:paper` | paper-dynamic | 70% (7/10) [40, 89] | fast_obstacle 3 |" in text
    assert "| avoid | `expert:paper,avoid.enabled=true` | n/a | 90% (9/10) [60, 98]; +20" in text
    for definition in ("deviation_planned_m", "leader_arrival_time_s", "min_clearance_body_m"):
        assert definition in text
    assert "## What still differs from the paper, and why" in text
    assert "a-d: `expert:paper` 0.41 m; `expert` 0.30 m (paper 0.43-0.45 m)" in text


def test_speed_near_obstacles_is_a_paired_comparison(tmp_path):
    recs = [
        _rec(
            i,
            f"paper-static-{c}",
            **{"drone_0.speed_near_obstacles_mps": 0.30 + 0.02 * i, "drone_0.speed_away_mps": 0.35},
        )
        for i, c in enumerate("abcd")
    ]
    plan = Plan(experts=("expert",), cbs=(), additions={})
    text = report_markdown({"expert-static": _outcome(tmp_path, recs)}, plan, 0)
    line = next(x for x in text.splitlines() if x.startswith("| `expert` | drone_0 |"))
    assert "0.33 | 0.35 | -0.020 [" in line and "(4 episodes)" in line


@pytest.mark.slow
def test_quick_paper_report_end_to_end(tmp_path, capsys):
    """The whole command with one episode per generated suite (about a minute on 2 cores)."""
    from eval.cli import main

    out = tmp_path / "paper"
    args = ["paper", "--out", str(out), "--workers", "1", "--no-progress", "--no-figures"]
    args += ["--dynamic-episodes", "1", "--failure-episodes", "1", "--ablation-episodes", "1"]
    assert main(args) == 0
    text = (out / "paper_report.md").read_text()
    for title in ("Table I", "Table II", "Table III", "Ablation", "Speed near obstacles"):
        assert title in text
    rows = json.loads((out / "expert-paper-static" / "summary.json").read_text())
    assert rows[0]["policies"] == "drone_0=expert:paper,rover_0=expert:paper"
    assert rows[0]["rover_0.deviation_planned_m"] is not None


def test_paired_success_difference_stays_within_a_rate_difference(tmp_path):
    base = _dynamic(tmp_path, set(), n=4)
    worse = _dynamic(tmp_path, {0}, n=4)  # one episode lost: -25 points, t half-width ~80
    assert paper.paired_success_diff(worse, base) == "-25 [-100, +55]"
    assert paper.paired_success_diff(None, base) == "n/a"
