"""``python -m train.stages`` and ``train.imitate --val-episodes``: an imitation run's learning
curve from evaluating each stage folder with the eval package. Tiny budgets on smoke layouts."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from eval.cli import main as eval_main
from train.collect import main as collect_main
from train.curve import IMITATION_AXIS, RL_AXIS, figure, read_curve
from train.imitate import main as imitate_main
from train.stages import Validation, read_stages, validate_stages
from train.stages import main as stages_main

DATASET = "test/rover-stages-v0"


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("datasets")
    argv = ["--learner", "rover_0", "--suite", "smoke", "--episodes", "2", "--time-limit", "2"]
    assert collect_main(argv + ["--dataset-id", DATASET, "--out", str(root)]) == 0
    return root


def imitate(datasets, out, *extra: str) -> int:
    argv = ["--dataset", DATASET, "--data-root", str(datasets), "--out", str(out), "--rounds"]
    argv += ["1", "--epochs", "2", "--dagger-epochs", "1", "--episodes-per-round", "1"]
    return imitate_main(argv + list(extra))


@pytest.fixture(scope="module")
def run(datasets, tmp_path_factory):
    """BC + one DAgger round with ``--val-episodes 2``: validation episodes of 2 s (the
    dataset's time limit, which the DAgger rollouts keep too)."""
    out = tmp_path_factory.mktemp("imitate") / "bc-rover"
    assert imitate(datasets, out, "--val-episodes", "2", "--val-seed", "5") == 0
    return out


def _rows(run) -> list[dict[str, str]]:
    with (run / "eval.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _records(folder) -> list[dict]:
    lines = (folder / "episodes.jsonl").read_text().splitlines()
    return sorted((json.loads(line) for line in lines), key=lambda r: r["index"])


def test_every_stage_is_a_point_of_the_learning_curve(run):
    summary = json.loads((run / "imitation.json").read_text())["stages"]
    rows = _rows(run)
    assert [r["stage"] for r in rows] == ["bc", "dagger-1"]
    assert int(rows[0]["timesteps"]) == summary[0]["samples"]
    assert int(rows[1]["timesteps"]) == summary[1]["aggregated"] > int(rows[0]["timesteps"])
    assert rows[0]["rollout_episodes"] == "" and int(rows[1]["rollout_episodes"]) == 1
    for row in rows:
        records = _records(run / "validation" / "smoke-s5" / row["stage"])
        assert len(records) == int(row["n"]) == 2
        assert all(f"rover_0={run / row['stage']}" in r["policies"] for r in records)
        assert int(row["successes"]) == sum(r["success"] for r in records)
        assert float(row["success_rate"]) == int(row["successes"]) / 2
        assert float(row["ci_low"]) <= float(row["success_rate"]) <= float(row["ci_high"])
    assert (run / "learning_curve.png").stat().st_size > 1000


def test_the_curve_counts_expert_labelled_decisions(run):
    curve = read_curve(run)
    assert curve.axis == IMITATION_AXIS
    assert curve.decisions == tuple(int(r["timesteps"]) for r in _rows(run))
    assert figure([curve]).axes[0].get_xlabel() == IMITATION_AXIS


def test_an_rl_runs_curve_keeps_its_axis(tmp_path):
    (tmp_path / "eval.csv").write_text("timesteps,success_rate,n\n100,0.5,4\n")
    assert read_curve(tmp_path).axis == RL_AXIS


def test_a_stage_is_validated_as_python_m_eval_runs_it(run, tmp_path):
    """Without the test's time limit, a stage's validation episodes are the records of
    ``python -m eval`` on the same suite, episodes and seed."""
    copy = tmp_path / "run"
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns("validation", "eval.csv"))
    validate_stages(copy, Validation(episodes=2, seed=7, suite="smoke"))
    argv = ["--suite", "smoke", "--episodes", "2", "--seed", "7", "--workers", "1"]
    argv += ["--policy", f"rover_0={copy / 'bc'}", "--out", str(tmp_path / "eval")]
    assert eval_main(argv + ["--no-progress", "--no-figures"]) == 0
    keys = ("scenario", "seed", "success", "termination_reason", "steps")
    ours = [[r[k] for k in keys] for r in _records(copy / "validation" / "smoke-s7" / "bc")]
    theirs = [[r[k] for k in keys] for r in _records(tmp_path / "eval")]
    assert ours == theirs


def test_a_second_call_resumes_and_loses_nothing(run):
    folder = run / "validation" / "smoke-s5" / "bc"
    before = (folder / "episodes.jsonl").read_bytes()
    rows = validate_stages(run, Validation(episodes=2, seed=5, time_limit_s=2.0))
    assert (folder / "episodes.jsonl").read_bytes() == before
    assert [str(r["successes"]) for r in rows] == [r["successes"] for r in _rows(run)]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such file"),
        ("{not json", "not JSON"),
        ('{"stages": []}', "non-empty list"),
        ('{"stages": [{"stage": "../elsewhere"}]}', "not found"),
        ('{"stages": [{"stage": "bc", "samples": -1}]}', "'samples'"),
        ("[" * 200_000, "nested too deeply"),
        ("x" * (5 << 20), "larger than 4 MiB"),
    ],
)
def test_a_run_without_good_stage_records_is_named(tmp_path, content, message):
    (tmp_path / "bc").mkdir()
    if content is not None:
        (tmp_path / "imitation.json").write_text(content)
    with pytest.raises(ValueError, match=message) as info:
        read_stages(tmp_path)
    assert "imitation.json" in str(info.value)


def test_the_command_says_what_is_wrong(tmp_path, capsys):
    assert stages_main([str(tmp_path)]) == 2
    assert "imitation.json" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        stages_main([str(tmp_path), "--episodes", "x"])


@pytest.mark.parametrize(
    "flags", [["--val-episodes", "-2"], ["--val-episodes", "2", "--val-workers", "0"]]
)
def test_bad_validation_flags_are_refused_before_training(datasets, tmp_path, capsys, flags):
    assert imitate(datasets, tmp_path / "out", *flags) == 2
    assert "--val-episodes" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_run_stopped_in_a_round_keeps_the_stages_before_it(datasets, tmp_path, monkeypatch):
    """imitation.json is rewritten after every stage, so a run that dies in round 2 still
    lists bc and dagger-1, and its curve can be drawn from them."""
    import train.imitate as imitate_module

    real = imitate_module.save_stage

    def failing(model, stats, count, plan, folder):
        if folder.name == "dagger-2":
            raise OSError("No space left on device")
        real(model, stats, count, plan, folder)

    monkeypatch.setattr(imitate_module, "save_stage", failing)
    out = tmp_path / "stopped"
    assert imitate(datasets, out, "--rounds", "2", "--episodes-per-round", "1") == 2
    assert [s.name for s in read_stages(out)] == ["bc", "dagger-1"]
    rows = validate_stages(out, Validation(episodes=1, seed=3, time_limit_s=2.0))
    assert [r["stage"] for r in rows] == ["bc", "dagger-1"]
