"""``python -m eval`` end to end: outputs, resume, worker-count independence, errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eval.cli import main
from eval.store import EPISODES, sort_records

QUIET = ["--no-progress"]


def zero_random() -> list[str]:
    return ["--policy", "drone_0=random", "--policy", "rover_0=zero"]


def records(out: Path) -> list[dict]:
    lines = (out / EPISODES).read_text().splitlines()
    return sort_records([json.loads(line) for line in lines])


def run(argv: list[str]) -> None:
    assert main(argv + QUIET) == 0


def test_smoke_suite_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    run(
        [
            "--suite",
            "smoke",
            "--episodes",
            "2",
            "--workers",
            "1",
            "--out",
            str(out),
            "--policy",
            "drone_0=zero",
            "--policy",
            "rover_0=random",
        ]
    )
    recs = records(out)
    assert [r["index"] for r in recs] == [0, 1]
    assert all(r["policies"] == "drone_0=zero,rover_0=random" for r in recs)
    rows = json.loads((out / "summary.json").read_text())
    top = rows[0]
    assert (top["suite"], top["group"], top["episodes"]) == ("smoke", "all", 2)
    for key in (
        "policies",
        "success_rate",
        "success_rate.ci95",
        "rover_0.min_clearance_m",
        "rover_0.path_length_m",
        "rover_0.deviation_from_leader_route_m",
        "drone_0.path_length_m",
        "rover_0.link_length_mean_m",
        "rover_0.max_speed_mps",
    ):
        assert key in top, key
    assert top["drone_0.path_length_m"] == pytest.approx(0.0, abs=0.05)  # zero: hovers
    md = (out / "summary.md").read_text()
    assert "95% CI" in md and "rover_0.deviation_from_leader_route_m" in md
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figs) == 4 and any("trajectory" in f for f in figs)
    printed = capsys.readouterr().out
    assert "| smoke | all |" in printed and "figures:" in printed


def test_expert_end_to_end(tmp_path, short_scenarios):
    out = tmp_path / "expert"
    run(["--scenario", short_scenarios[0], "--workers", "1", "--out", str(out), "--no-figures"])
    (rec,) = records(out)
    assert rec["policies"] == "drone_0=expert,rover_0=expert"
    assert rec["suite"] == "custom"
    assert rec["drone_0.path_length_m"] > 0.3  # the expert moves within 3 s


def test_rerun_runs_nothing_and_keeps_records(tmp_path, short_scenarios, capsys):
    out = tmp_path / "resume"
    argv = [
        "--scenario",
        *short_scenarios,
        "--episodes",
        "3",
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-figures",
        *zero_random(),
    ]
    run(argv)
    before = (out / EPISODES).read_bytes()
    capsys.readouterr()
    run(argv)
    assert "(0 run now" in capsys.readouterr().out
    assert (out / EPISODES).read_bytes() == before


def test_interrupted_run_resumes_to_the_same_records(tmp_path, short_scenarios):
    out = tmp_path / "cut"
    argv = [
        "--scenario",
        *short_scenarios,
        "--episodes",
        "3",
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-figures",
        *zero_random(),
    ]
    run(argv)
    full = records(out)
    lines = (out / EPISODES).read_text().splitlines(keepends=True)
    (out / EPISODES).write_text(lines[0] + lines[1][: len(lines[1]) // 2])  # killed mid-write
    run(argv)
    assert records(out) == full
    assert len((out / EPISODES).read_text().splitlines()) == 3


def test_one_and_two_workers_give_identical_records(tmp_path, short_scenarios):
    outs = {}
    for w in (1, 2):
        outs[w] = tmp_path / f"w{w}"
        run(
            [
                "--scenario",
                *short_scenarios,
                "--episodes",
                "4",
                "--workers",
                str(w),
                "--out",
                str(outs[w]),
                "--no-figures",
                *zero_random(),
            ]
        )
    one, two = records(outs[1]), records(outs[2])
    assert len(one) == 4
    assert one == two
    assert len({r["seed"] for r in one}) == 4


def test_different_arguments_into_the_same_dir_are_refused(tmp_path, short_scenarios, capsys):
    out = tmp_path / "mix"
    base = [
        "--scenario",
        short_scenarios[0],
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-figures",
        *zero_random(),
    ]
    run(base)
    with pytest.raises(SystemExit) as exc:
        main(base + ["--seed", "1"] + QUIET)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "different arguments" in err and "seed" in err
    assert len(records(out)) == 1


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--suite", "nope"], ["paper-static", "paper-dynamic", "failure", "smoke"]),
        (["--policy", "rover_9=zero"], ["drone_0", "rover_0"]),
        (["--policy", "rover_0=bogus"], ["expert", "cbs", "zero", "random", "path"]),
        (["--policy", "rover_0"], ["AGENT=SPEC"]),
        (["--scenario", "/no/such/file.yaml"], ["not a builtin", "paper-static-a"]),
    ],
)
def test_bad_arguments_list_the_valid_choices(argv, expected, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path / "x")] + QUIET)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    for word in expected:
        assert word in err, (word, err)
    assert not (tmp_path / "x" / EPISODES).exists()


def test_video_writes_a_short_gif(tmp_path, short_scenarios):
    iio = pytest.importorskip("imageio.v3")
    out = tmp_path / "video"
    run(
        [
            "--scenario",
            short_scenarios[0],
            "--workers",
            "1",
            "--out",
            str(out),
            "--no-figures",
            "--video",
            *zero_random(),
        ]
    )
    frames = iio.imread(out / "episode.gif")
    assert 2 <= len(frames) <= 300
