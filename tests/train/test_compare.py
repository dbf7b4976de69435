"""``python -m train.compare`` scores with eval's statistics: the table's Wilson interval and
the paired difference against the expert, on synthetic records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from train import compare
from train.compare import difference_note, table


def _records(wins, n: int = 10) -> list[dict]:
    return [
        {
            "suite": "failure",
            "index": i,
            "scenario": f"failure-r{1 + i % 2}-{i}",
            "seed": 50 + i,
            "success": i in wins,
            "speed_ratio": float(1 + i % 2),
        }
        for i in range(n)
    ]


def test_the_note_gives_the_paired_difference_with_its_t_interval():
    named = {"expert": _records((0, 1, 2, 3, 4, 8)), "residual": _records(range(8))}
    # differences 1, 1, 1 (episodes 5-7), -1 (8), six 0: mean 0.2, se 0.2, t(0.975, 9) 2.262
    assert difference_note(named) == (
        "- residual - expert: +20.0% (paired 95% CI [-25.2%, +65.2%]; "
        "3 episodes won, 1 lost, 10 pairs)"
    )


def test_the_table_gives_wilson_intervals_and_each_speed_ratio():
    named = {"expert": _records((0, 1, 2, 3, 4, 8))}
    text = table(named, {"expert": "agents.expert"})
    # Wilson 6/10: [31.3%, 83.2%]; ratio 1 (even episodes): 0, 2, 4, 8; ratio 2: 1, 3
    assert "| expert | agents.expert | 10 | 60.0% | [31.3%, 83.2%] | 4/5 | 2/5 |" in text


def _eval_run(folder: Path) -> bytes:
    folder.mkdir()
    (folder / "episodes.jsonl").write_text('{"key": "smoke/0"}\n')
    (folder / "run.json").write_text("{}\n")
    return (folder / "episodes.jsonl").read_bytes()


def test_out_holding_results_is_refused_before_any_episode_runs(tmp_path, monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(compare, "run_policy", lambda *a, **k: ran.append(a) or [])
    out = tmp_path / "evrun"
    before = _eval_run(out)
    with pytest.raises(SystemExit) as exc:
        compare.main(["--episodes", "1", "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--out" in err and "already holds results" in err and "episodes.jsonl" in err
    assert ran == [] and (out / "episodes.jsonl").read_bytes() == before


@pytest.mark.parametrize(
    "extra,named",
    [
        (["--episodes", "1000000000"], "--episodes must lie in [1, 100000]"),
        (["--episodes", "0"], "--episodes must lie in [1, 100000]"),
        (["--workers", "100000"], "--workers in [1, 256]"),
        (["--seed", "-1"], "--seed must be >= 0"),
    ],
)
def test_counts_out_of_range_are_refused_before_any_episode_is_built(
    extra, named, monkeypatch, capsys
):
    """--episodes 10**9 built a billion suite scenarios before the first episode (eval's own
    CLI bounds it); --workers is bounded as eval's is."""
    monkeypatch.setattr(compare, "run_policy", lambda *a, **k: pytest.fail("ran episodes"))
    with pytest.raises(SystemExit) as exc:
        compare.main(extra)
    assert exc.value.code == 2
    assert named in capsys.readouterr().err


def test_out_that_is_a_file_is_refused_before_any_episode_runs(tmp_path, monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(compare, "run_policy", lambda *a, **k: ran.append(a) or [])
    out = tmp_path / "notes.txt"
    out.write_text("mine")
    with pytest.raises(SystemExit):
        compare.main(["--episodes", "1", "--out", str(out)])
    assert "is not a directory" in capsys.readouterr().err
    assert ran == [] and out.read_text() == "mine"


def test_results_are_written_whole_into_a_fresh_out(tmp_path, monkeypatch):
    records = _records((0,), n=2)
    monkeypatch.setattr(compare, "run_policy", lambda *a, **k: records)
    out = tmp_path / "cmp"
    assert compare.main(["--episodes", "2", "--out", str(out)]) == 0
    lines = (out / "episodes.jsonl").read_text().splitlines()
    assert [json.loads(x)["policy"] for x in lines] == ["expert", "expert"]
    assert "| expert |" in (out / "summary.md").read_text()
    assert sorted(x.name for x in out.iterdir()) == ["episodes.jsonl", "summary.md"]


def test_a_model_folder_without_a_learner_is_named(tmp_path, capsys):
    folder = tmp_path / "model"
    folder.mkdir()
    (folder / "config.yaml").write_text("algo: ppo\n")
    (folder / "model.zip").write_bytes(b"")
    with pytest.raises(SystemExit):
        compare.main(["--episodes", "1", "--policy", f"mine={folder}"])
    err = capsys.readouterr().err
    assert "config.yaml" in err and "'learner' must be an agent name" in err
