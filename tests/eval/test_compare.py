"""``python -m eval compare DIR_A DIR_B``: the paired difference of two runs' shared episodes,
checked against hand-computed numbers on synthetic records."""

from __future__ import annotations

import json

import pytest

from eval.cli import main
from eval.summary import paired_rows

A_WINS = range(8)  # A succeeds in episodes 0-7 of 10
B_WINS = (0, 1, 2, 3, 4, 8)  # B in 0-4 and 8: A alone in 5, 6, 7; B alone in 8
# differences 1, 1, 1, -1 and six 0: mean 0.2, sd sqrt(3.6 / 9), se 0.2; t(0.975, 9) = 2.262
# -> 0.2 -/+ 0.4524: [-0.2524, +0.6524], printed in points as "+20.0 [-25.2, +65.2]"


def _records(policies: str, wins, n: int = 10, suite: str = "failure") -> list[dict]:
    out = []
    for i in range(n):
        ok = i in wins
        rec = {
            "key": f"{suite}|{i}|crossing|{100 + i}|{policies}",
            "suite": suite,
            "index": i,
            "scenario": "crossing",
            "seed": 100 + i,
            "policies": policies,
            "success": ok,
            "speed_ratio": 1.0 if i < 5 else 2.0,
            "completion_time_s": 20.0 + i if ok else None,
        }
        out.append(rec)
    return out


def _run(tmp_path, name: str, records: list[dict], tail: str = ""):
    run = tmp_path / name
    run.mkdir()
    text = "".join(json.dumps(r) + "\n" for r in records) + tail
    (run / "episodes.jsonl").write_text(text)
    return run


def test_paired_rows_give_the_difference_and_its_t_interval():
    a, b = _records("drone_0=A", A_WINS), _records("drone_0=B", B_WINS)
    overall = paired_rows(a, b)[0]
    assert (overall["group"], overall["pairs"], overall["a_only"], overall["b_only"]) == (
        "all",
        10,
        3,
        1,
    )
    assert overall["success_diff"] == pytest.approx(0.2)
    lo, hi = overall["success_diff.ci95"]
    assert lo == pytest.approx(0.2 - 2.262 * 0.2) and hi == pytest.approx(0.2 + 2.262 * 0.2)
    # completion time over the 5 episodes both finished (0-4): A and B took the same time
    assert overall["completion_time_s.diff"] == 0.0 and overall["completion_time_s.diff.n"] == 5
    assert [r["group"] for r in paired_rows(a, b)] == ["all", "speed_ratio=1", "speed_ratio=2"]


def test_compare_prints_the_paired_interval(tmp_path, capsys):
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    b = _run(tmp_path, "b", _records("drone_0=B", B_WINS))
    assert main(["compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "| failure | all | 10 | 8/10 | 6/10 | +20.0 [-25.2, +65.2] | 3 | 1 |" in out
    # ratio 2 (episodes 5-9): A 3/5, B 1/5; differences 1, 1, 1, -1, 0: mean 0.4, se 0.4,
    # t(0.975, 4) = 2.776: [-0.710, +1.510], held to the possible [-1, +1]
    assert "| failure | speed_ratio=2 | 5 | 3/5 | 1/5 | +40.0 [-71.0, +100.0] | 3 | 1 |" in out
    assert "drone_0=A" in out and "drone_0=B" in out


def test_compare_pairs_only_shared_episodes_and_reads_without_repairing(tmp_path, capsys):
    """Episodes one run lacks are left out; a torn last line (a run still writing) is skipped
    and the file is not touched."""
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS), tail='{"key": "torn')
    b = _run(tmp_path, "b", _records("drone_0=B", B_WINS)[:4])
    before = (a / "episodes.jsonl").read_text()
    assert main(["compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "| failure | all | 4 | 4/4 | 4/4 | +0.0 [+0.0, +0.0] | 0 | 0 |" in out
    assert (a / "episodes.jsonl").read_text() == before


def test_compare_refuses_runs_without_shared_episodes_or_records(tmp_path, capsys):
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    other = _run(tmp_path, "b", _records("drone_0=B", B_WINS, suite="smoke"))
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(other)])
    assert "share no episodes" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(tmp_path / "missing")])
    assert "missing: no episodes.jsonl" in capsys.readouterr().err
    mixed = _run(tmp_path, "m", _records("drone_0=A", A_WINS) + _records("x=B", B_WINS)[:1])
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(mixed)])
    assert "2 policy assignments" in capsys.readouterr().err


def test_compare_notes_runs_made_on_other_software(tmp_path, capsys):
    from eval.provenance import SOFTWARE, software_record

    here = software_record()
    other = {**here, "packages": {**here["packages"], "torch": "0.0-other"}}
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    b = _run(tmp_path, "b", _records("drone_0=B", B_WINS))
    (a / SOFTWARE).write_text(json.dumps([here]))
    (b / SOFTWARE).write_text(json.dumps([here]))
    assert main(["compare", str(a), str(b)]) == 0
    assert "different software" not in capsys.readouterr().out
    (b / SOFTWARE).write_text(json.dumps([other]))
    assert main(["compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "different software or machines" in out and "torch 0.0-other" in out


def _seeded(policies: str, wins, seed: int) -> list[dict]:
    """``_records`` of another run seed: the same indices, other episode seeds and keys."""
    out = []
    for rec in _records(policies, wins):
        s = seed * 1000 + rec["index"]
        out.append(rec | {"seed": s, "key": f"failure|{rec['index']}|crossing|{s}|{policies}"})
    return out


def test_compare_pools_pairs_of_runs_over_seeds(tmp_path, capsys):
    """Two run seeds: the first pair is A_WINS / B_WINS (differences 1, 1, 1, -1, six 0), the
    second all-success for both (ten 0). Pooled: 20 pairs, mean 0.1, sd sqrt(3.8 / 19),
    se 0.1; t(0.975, 19) = 2.093 -> [-0.109, +0.309], "+10.0 [-10.9, +30.9]"."""
    a1 = _run(tmp_path, "a1", _seeded("drone_0=A", A_WINS, 1))
    b1 = _run(tmp_path, "b1", _seeded("drone_0=B", B_WINS, 1))
    a2 = _run(tmp_path, "a2", _seeded("drone_0=A", range(10), 2))
    b2 = _run(tmp_path, "b2", _seeded("drone_0=B", range(10), 2))
    assert main(["compare", str(a1), str(b1), "--pair", str(a2), str(b2)]) == 0
    out = capsys.readouterr().out
    assert "| failure | all | 20 | 18/20 | 16/20 | +10.0 [-10.9, +30.9] | 3 | 1 |" in out
    assert f"{a1} + {a2}" in out and f"{b1} + {b2}" in out
    # one pair alone is the unpooled comparison
    assert main(["compare", str(a1), str(b1)]) == 0
    assert "| failure | all | 10 | 8/10 | 6/10 | +20.0 [-25.2, +65.2] |" in capsys.readouterr().out


def test_compare_refuses_pools_of_other_policies_or_repeated_episodes(tmp_path, capsys):
    a1 = _run(tmp_path, "a1", _seeded("drone_0=A", A_WINS, 1))
    b1 = _run(tmp_path, "b1", _seeded("drone_0=B", B_WINS, 1))
    other = _run(tmp_path, "c2", _seeded("drone_0=C", A_WINS, 2))
    b2 = _run(tmp_path, "b2", _seeded("drone_0=B", B_WINS, 2))
    with pytest.raises(SystemExit):
        main(["compare", str(a1), str(b1), "--pair", str(other), str(b2)])
    err = capsys.readouterr().err
    assert "c2: policies 'drone_0=C'" in err and "one policy assignment" in err
    with pytest.raises(SystemExit):
        main(["compare", str(a1), str(b1), "--pair", str(a1), str(b1)])
    assert "also in another run of this side" in capsys.readouterr().err
    # a pair that shares nothing would silently leave the pool as the first pair alone
    with pytest.raises(SystemExit):
        main(["compare", str(a1), str(b1), "--pair", str(a1), str(b2)])
    assert f"{a1} and {b2} share no episodes" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("field", "value", "named"),
    [
        ("completion_time_s", "fast", "'completion_time_s' is not a finite number"),
        ("completion_time_s", [1.0], "'completion_time_s' is not a finite number"),
        ("completion_time_s", True, "'completion_time_s' is not a finite number"),
        ("speed_ratio", "2", "'speed_ratio' is not a finite number"),
    ],
)
def test_compare_refuses_a_record_whose_numbers_are_not_numbers(
    tmp_path, capsys, field, value, named
):
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    bad = _records("drone_0=B", B_WINS)
    bad[3][field] = value
    b = _run(tmp_path, "b", bad)
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(b)])
    err = capsys.readouterr().err
    assert "line 4" in err and named in err and "Traceback" not in err


def test_compare_refuses_a_deeply_nested_line_as_damage(tmp_path, capsys):
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    b = _run(tmp_path, "b", _records("drone_0=B", B_WINS))
    b.joinpath("episodes.jsonl").write_text(
        "[" * 100_000 + "\n" + b.joinpath("episodes.jsonl").read_text()
    )
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(b)])
    assert "line 1 is not JSON; the file is damaged" in capsys.readouterr().err


def test_compare_refuses_a_huge_line_before_it_is_parsed(tmp_path, capsys):
    a = _run(tmp_path, "a", _records("drone_0=A", A_WINS))
    huge = _records("drone_0=B", B_WINS)
    huge[3]["pad"] = "x" * (2 << 20)  # a record, but no run writes 2 MB lines
    b = _run(tmp_path, "b", huge)
    with pytest.raises(SystemExit):
        main(["compare", str(a), str(b)])
    err = capsys.readouterr().err
    assert "episodes.jsonl: line 4 is longer than 1048576 bytes" in err
    assert "Traceback" not in err
