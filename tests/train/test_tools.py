"""The fps benchmark and the comparison tool run end to end on tiny budgets."""

from __future__ import annotations

import json

import pytest

from train import bench, compare
from train.evaluate import EpisodeResult, summarize, wilson_interval


def test_wilson_interval_brackets_the_rate():
    lo, hi = wilson_interval(60, 100)
    assert lo < 0.6 < hi and hi - lo == pytest.approx(0.19, abs=0.01)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0


def test_summary_counts_successes():
    res = [
        EpisodeResult("a", True, "goal", 5.0, 10, 1.0),
        EpisodeResult("b", False, "collision", -5.0, 20, 2.0),
    ]
    s = summarize(res)
    assert s["n"] == 2 and s["success_rate"] == 0.5 and s["mean_steps"] == 15


def test_bench_prints_a_table_with_the_ratio(capsys):
    assert bench.main(["--env-steps", "128", "--repeats", "2"]) == 0
    out = capsys.readouterr().out
    assert "| PPO.learn on that stack (64 decisions) | 2 |" in out
    assert "bare ParallelEnv" in out


def test_compare_evaluates_the_expert_and_writes_records(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert compare.main(["--suite", "smoke", "--episodes", "1", "--out", str(out)]) == 0
    assert "| expert | agents.expert | 1 |" in capsys.readouterr().out
    rows = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    assert rows[0]["policy"] == "expert" and (out / "summary.md").is_file()


def test_compare_rejects_a_bad_policy_argument(tmp_path):
    with pytest.raises(SystemExit):
        compare.main(["--policy", f"x={tmp_path}", "--episodes", "1"])
