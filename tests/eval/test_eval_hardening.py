"""Issue 11 (eval): figures never cost a run its summary, Wilson bounds hold the rate, records
are keyed and locked, model contents are part of a run's identity, and bad arguments are refused
before anything is created."""

from __future__ import annotations

import fcntl
import json
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import eval.policies as policies
from agents.base import ZeroPolicy
from eval.app import execute_run
from eval.cli import build_parser, main
from eval.config import RunConfig
from eval.figures import success_vs_speed_figure
from eval.fingerprint import model_digest
from eval.stats import wilson
from eval.store import (
    EPISODES,
    LOCK,
    RunLock,
    RunLocked,
    RunMismatch,
    check_fresh_or_run,
    read_records,
)
from eval.summary import summary_rows

ROOT = Path(__file__).resolve().parents[2]
QUIET = ["--no-progress"]


def record(i: int, success: bool = True, ratio: float | None = None) -> dict:
    return {
        "key": f"s|{i}",
        "suite": "s",
        "index": i,
        "scenario": f"x-{i}",
        "seed": 100 + i,
        "policies": "p",
        "success": success,
        "speed_ratio": ratio,
        "termination_reason": "goal" if success else "collision",
    }


def lines_of(recs: list[dict]) -> str:
    return "".join(json.dumps(r) + "\n" for r in recs)


def short_run(out: Path, scenarios: list[str], *extra: str) -> list[str]:
    return [
        "--scenario",
        *scenarios,
        "--workers",
        "1",
        "--out",
        str(out),
        "--policy",
        "drone_0=random",
        "--policy",
        "rover_0=zero",
        *extra,
        *QUIET,
    ]


def refused(argv: list[str], capsys) -> str:
    """stderr of a run that must be refused as a usage error (exit 2, no traceback)."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


# ---------------------------------------------------------------------- 1. statistics, figures
def test_wilson_interval_holds_the_rate_exactly_for_every_count():
    for n in range(1, 201):
        assert wilson(0, n)[0] == 0.0, n
        assert wilson(n, n)[1] == 1.0, n
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n, lo, hi)
    with pytest.raises(ValueError, match="successes"):
        wilson(11, 10)


def test_success_vs_speed_figure_draws_all_and_none_groups():
    recs = [record(i, success=True, ratio=1.0) for i in range(10)]  # 10/10: the crash
    recs += [record(10 + i, success=False, ratio=2.0) for i in range(10)]  # 0/10
    rows = [r for r in summary_rows(recs) if "speed_ratio" in r]
    assert [(r["successes"], r["episodes"]) for r in rows] == [(10, 10), (0, 10)]
    fig = success_vs_speed_figure(rows)
    assert len(fig.axes[0].lines) >= 1


def test_a_failing_figure_is_logged_by_name_and_the_run_keeps_its_summary(
    tmp_path, short_scenarios, monkeypatch, caplog, capsys
):
    import eval.plots as plots
    import eval.video as video

    out = tmp_path / "figs"
    seen_summary = []

    def broken_trajectory_figure(*args, **kwargs):
        seen_summary.append((out / "summary.json").exists())
        raise ValueError("'yerr' must not contain negative values")

    def broken_gif(*args, **kwargs):
        raise RuntimeError("no renderer")

    monkeypatch.setattr(plots, "trajectory_figure", broken_trajectory_figure)
    monkeypatch.setattr(video, "write_gif", broken_gif)
    with caplog.at_level(logging.WARNING):
        assert main(short_run(out, short_scenarios[:1], "--video")) == 0
    assert seen_summary == [True]  # the summary was on disk before any figure was drawn
    rows = json.loads((out / "summary.json").read_text())
    assert rows[0]["episodes"] == 1
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(pngs) == 1 and pngs[0].endswith("_speed.png")  # the other figure still drawn
    assert "_trajectory.png not written" in caplog.text and "negative values" in caplog.text
    assert "episode.gif not written" in caplog.text
    assert "1 episodes in" in capsys.readouterr().out


# ---------------------------------------------------------------------- 5. records and lock
def test_a_second_run_into_a_locked_folder_is_refused(tmp_path, short_scenarios, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    with open(out / LOCK, "w") as held:  # another run holds the folder
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        err = refused(short_run(out, short_scenarios[:1], "--no-figures"), capsys)
    assert str(out) in err and "another run" in err
    assert not (out / EPISODES).exists()
    assert main(short_run(out, short_scenarios[:1], "--no-figures")) == 0  # free again
    assert len(read_records(out)) == 1


def test_the_lock_is_held_while_episodes_run_and_released_after_a_crash(
    tmp_path, short_scenarios, monkeypatch
):
    import eval.app as app

    out = tmp_path / "crash"
    cfg = RunConfig(
        suites=(),
        scenario_files=(short_scenarios[0],),
        policies=(("drone_0", "zero"), ("rover_0", "zero")),
        out=out,
        workers=1,
        progress=False,
        figures=False,
    )

    def run_while_probing(cfg, tasks, out_dir):
        with pytest.raises(RunLocked, match=str(out_dir)):
            RunLock(out_dir).acquire()
        raise KeyboardInterrupt  # the run dies mid-way

    monkeypatch.setattr(app, "run", run_while_probing)
    with pytest.raises(KeyboardInterrupt):
        execute_run(cfg)
    with RunLock(out):  # released by the crash
        pass


def test_a_killed_process_leaves_the_folder_free(tmp_path):
    code = (
        "import os, signal, sys; from eval.store import RunLock; "
        "RunLock(sys.argv[1]).acquire(); os.kill(os.getpid(), signal.SIGKILL)"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path)], cwd=ROOT, timeout=120)
    assert proc.returncode == -signal.SIGKILL
    with RunLock(tmp_path):
        pass


def test_a_repeated_record_line_is_counted_once(tmp_path, short_scenarios, capsys):
    out = tmp_path / "dup"
    argv = short_run(out, short_scenarios, "--episodes", "2", "--no-figures")
    assert main(argv) == 0
    lines = (out / EPISODES).read_text().splitlines(keepends=True)
    (out / EPISODES).write_text(lines[0] + lines[1] + lines[0])  # a line appended twice
    capsys.readouterr()
    assert main(argv) == 0
    assert "(0 run now" in capsys.readouterr().out
    assert json.loads((out / "summary.json").read_text())[0]["episodes"] == 2
    assert (out / EPISODES).read_text() == lines[0] + lines[1]


def test_two_different_records_under_one_key_are_refused_with_their_lines(tmp_path):
    other = record(0) | {"success": False}
    (tmp_path / EPISODES).write_text(lines_of([record(0), record(1), other]))
    with pytest.raises(RunMismatch, match="lines 1 and 3 .*damaged"):
        read_records(tmp_path)


@pytest.mark.parametrize("last", ["null", '{"foo": 1}', "[1, 2]", '"text"', "3", "{}"])
def test_a_last_line_that_is_not_a_record_is_dropped_like_a_torn_one(tmp_path, last):
    good = lines_of([record(0), record(1)])
    (tmp_path / EPISODES).write_text(good + last + "\n")
    assert [r["key"] for r in read_records(tmp_path)] == ["s|0", "s|1"]
    assert (tmp_path / EPISODES).read_text() == good  # repaired for appending


@pytest.mark.parametrize("bad", ["null", '{"foo": 1}', '{"key": "s|9", "suite": "s"}'])
def test_a_non_record_line_before_the_last_is_damage_with_its_number(tmp_path, bad):
    (tmp_path / EPISODES).write_text(lines_of([record(0)]) + bad + "\n" + lines_of([record(1)]))
    with pytest.raises(RunMismatch, match="line 2 .*damaged"):
        read_records(tmp_path)


def test_records_of_episodes_outside_the_run_are_not_counted(tmp_path, short_scenarios):
    out = tmp_path / "stray"
    argv = short_run(out, short_scenarios[:1], "--no-figures")
    assert main(argv) == 0
    with open(out / EPISODES, "a") as f:
        f.write(json.dumps(record(7)))  # a valid record of some other episode
    assert main(argv) == 0
    rows = json.loads((out / "summary.json").read_text())
    assert [(r["suite"], r["group"], r["episodes"]) for r in rows] == [("custom", "all", 1)]


@pytest.fixture
def fake_model_loader(monkeypatch):
    """Model-path SPECs load as a zero policy (the run's identity is what is under test)."""
    real = policies._hook

    def hook(kind):
        if kind != "path":
            return real(kind)
        return lambda path, env, agent: ZeroPolicy(int(env.action_space(agent).shape[0]))

    monkeypatch.setattr(policies, "_hook", hook)
    monkeypatch.setattr(policies, "_loaded", {})


def test_swapping_the_model_behind_a_path_is_another_run(
    tmp_path, short_scenarios, fake_model_loader, capsys
):
    model = tmp_path / "model"
    model.mkdir()
    (model / "weights.bin").write_bytes(b"\x00" * 1000)
    out = tmp_path / "run"
    argv = short_run(out, short_scenarios[:1], "--no-figures", "--policy", f"drone_0={model}")
    assert main(argv) == 0
    assert main(argv) == 0  # same model: resumes
    (model / "weights.bin").write_bytes(b"\x01" * 1000)  # same path, other model
    err = refused(argv, capsys)
    assert "different arguments" in err and "models" in err and str(model) in err
    assert len(read_records(out)) == 1


def test_model_digest_covers_every_file_and_skips_the_runs_own_output(tmp_path):
    model = tmp_path / "m"
    (model / "checkpoints").mkdir(parents=True)
    (model / "config.yaml").write_text("algo: sac\n")
    (model / "checkpoints" / "ckpt_10_steps.zip").write_bytes(b"abc")
    ckpt = str(model / "checkpoints" / "ckpt_10_steps.zip")
    first, first_ckpt = model_digest(str(model)), model_digest(ckpt)
    (model / "checkpoints" / "ckpt_10_steps.zip").write_bytes(b"abd")
    assert model_digest(str(model)) != first and model_digest(ckpt) != first_ckpt
    second_ckpt = model_digest(ckpt)
    (model / "config.yaml").write_text("algo: ppo\n")  # the checkpoint's config, one level up
    assert model_digest(ckpt) != second_ckpt
    # a model file hashes the files beside it, not a whole tree below its folder
    (model / "model.zip").write_bytes(b"zip")
    beside = model_digest(str(model / "model.zip"))
    (model / "checkpoints" / "ckpt_20_steps.zip").write_bytes(b"more")
    assert model_digest(str(model / "model.zip")) == beside
    out = model / "eval"
    cfg = RunConfig(policies=(("drone_0", str(model)), ("rover_0", "expert")), out=out)
    before = cfg.identity()
    out.mkdir()
    (out / EPISODES).write_text("anything\n")
    assert cfg.identity() == before
    assert set(before["models"]) == {str(model)}
    assert "models" not in RunConfig().identity()  # named policies: the identity is unchanged


@pytest.mark.timeout(30)
def test_model_digest_of_a_folder_with_a_fifo_and_a_symlink_loop_returns(tmp_path):
    (tmp_path / "config.yaml").write_text("x: 1\n")
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "loop").symlink_to(tmp_path, target_is_directory=True)
    assert len(model_digest(str(tmp_path))) == 16


def test_the_identity_of_a_run_without_model_paths_is_the_old_one():
    """Run folders made before model digests existed keep resuming."""
    assert RunConfig(suites=("smoke",), episodes=2).identity() == {
        "format": 1,
        "suites": ["smoke"],
        "scenario_files": [],
        "policies": ["drone_0=expert", "rover_0=expert"],
        "episodes": 2,
        "seed": 0,
        "n_drones": 1,
        "n_rovers": 1,
    }


# ---------------------------------------------------------------------- 7. command line
@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--drones", "9"], ["--drones", "n_drones", "[1, 8]"]),
        (["--rovers", "0"], ["--rovers", "n_rovers"]),
        (["--trajectory-figures", "-1"], ["--trajectory-figures", ">= 0"]),
        (["--address", "127.0.0.1:6379"], ["--address", "--backend ray"]),
        (["--seed", "-1"], ["--seed", ">= 0"]),
        (["--episodes", "0"], ["--episodes"]),
        (["--workers", "0"], ["--workers"]),
    ],
)
def test_bad_arguments_are_refused_before_the_output_folder_exists(
    extra, words, tmp_path, short_scenarios, capsys
):
    out = tmp_path / "never"
    err = refused(short_run(out, short_scenarios[:1], *extra), capsys)
    for word in words:
        assert word in err, (word, err)
    assert not out.exists()


def test_a_team_that_does_not_fit_a_scenario_is_refused_before_any_episode(tmp_path, capsys):
    out = tmp_path / "never"
    argv = ["--scenario", "paper-static-d", "--drones", "6", "--episodes", "1"]
    err = refused([*argv, "--out", str(out)], capsys)
    assert "custom episode 0: 6 drones and 1 rovers do not fit" in err
    assert "cannot place drone_5" in err and "Traceback" not in err
    assert not out.exists()


def test_an_output_that_is_a_file_or_cannot_be_made_is_a_clear_error(
    tmp_path, short_scenarios, capsys
):
    afile = tmp_path / "notes.txt"
    afile.write_text("keep me\n")
    for out, words in (
        (afile, ["--out", str(afile), "not a directory"]),
        (afile / "sub", ["--out", str(afile), "not a directory"]),
        (Path("/proc/hetswarm-eval"), ["/proc/hetswarm-eval", "cannot create"]),
    ):
        err = refused(short_run(out, short_scenarios[:1]), capsys)
        for word in words:
            assert word in err, (word, err)
    assert afile.read_text() == "keep me\n"


def test_a_non_empty_folder_that_is_no_run_is_refused_and_left_as_it_was(
    tmp_path, short_scenarios, capsys
):
    """A folder of the user's own files (here a summary.md and figures/) is not written into:
    a run's summary.md, summary.json and figures would replace theirs silently."""
    out = tmp_path / "notes"
    (out / "figures").mkdir(parents=True)
    (out / "summary.md").write_text("my own summary\n")
    (out / "figures" / "success_vs_speed.png").write_bytes(b"mine")
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    err = refused(short_run(out, short_scenarios[:1]), capsys)
    assert "--out" in err and str(out) in err and "summary.md" in err and "run.json" in err
    cfg = RunConfig((), (short_scenarios[0],), episodes=1, out=out, workers=1, progress=False)
    with pytest.raises(RunMismatch, match="not empty"):  # the library entry point as well
        execute_run(cfg)
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    assert (out / "summary.md").read_text() == "my own summary\n"


def test_a_folder_left_by_a_run_killed_before_its_manifest_is_still_a_fresh_run(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / LOCK).write_text("123\n")
    (out / "run.tmp").write_text("{")
    check_fresh_or_run(out)  # no error


def test_paper_arguments_are_checked_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "paper"
    for extra, word in (
        (["--address", "x:1"], "--address"),
        (["--dynamic-episodes", "0"], "--dynamic-episodes"),
        (["--workers", "0"], "--workers"),
    ):
        err = refused(["paper", "--out", str(out), *extra, *QUIET], capsys)
        assert word in err
    assert not out.exists()


def test_help_prints_only_the_help_on_stdout_and_no_import_banner(monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    env = dict(os.environ, COLUMNS="100")
    proc = subprocess.run(
        [sys.executable, "-m", "eval", "--help"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == build_parser().format_help()
    # the banner goes to stdout in some PyBullet builds and to stderr in the 3.2.x wheels
    assert "pybullet build time" not in proc.stdout + proc.stderr


# ---------------------------------------------------------------------- damaged or hostile files
def test_a_huge_record_line_is_refused_before_it_is_parsed(tmp_path):
    huge = record(1) | {"pad": "x" * (2 << 20)}  # a record, but no run writes 2 MB lines
    (tmp_path / EPISODES).write_text(lines_of([record(0), huge, record(2)]))
    with pytest.raises(RunMismatch, match=r"episodes.jsonl: line 2 is longer than 1048576"):
        read_records(tmp_path)


def test_a_fifo_in_place_of_the_records_is_refused_not_waited_on(tmp_path):
    os.mkfifo(tmp_path / EPISODES)  # opening it for reading would block for a writer
    with pytest.raises(RunMismatch, match="episodes.jsonl: not a regular file"):
        read_records(tmp_path)


def _trajectory_file(path: Path, **arrays) -> Path:
    """A saved trajectory of a 3-sample smoke episode, ``arrays`` replaced or added (None:
    left out)."""
    from eval.episode import trajectory_bytes
    from hetswarm_marl.metrics import Trajectory
    from hetswarm_marl.scenarios.suites import get_suite

    spec = get_suite("smoke", 1, 0)[0]
    traj = Trajectory(
        times=np.arange(3) / 48.0,
        positions={"drone_0": np.zeros((3, 3)), "rover_0": np.ones((3, 3))},
        collided_with={"drone_0": [None] * 3, "rover_0": [None] * 3},
        termination_reason="time_out",
    )
    path.write_bytes(trajectory_bytes(traj, spec))
    with np.load(path) as z:
        saved = dict(z)
    for name, value in arrays.items():
        saved.pop(name) if value is None else saved.__setitem__(name, value)
    np.savez_compressed(path, **saved)
    return path


def test_a_saved_trajectory_loads_and_its_damage_is_named(tmp_path):
    from eval.episode import load_trajectory

    traj, spec = load_trajectory(_trajectory_file(tmp_path / "ok.npz"))
    assert traj.positions["rover_0"].shape == (3, 3) and spec.name
    for name, change in {
        "objects.npz": {"times": np.array([object()], dtype=object)},  # never unpickled
        "noscenario.npz": {"scenario": None},  # was a bare KeyError
        "badjson.npz": {"scenario": np.array("{")},
    }.items():
        with pytest.raises(ValueError, match=f"cannot read trajectory .*{name}"):
            load_trajectory(_trajectory_file(tmp_path / name, **change))


def test_a_trajectory_that_would_unpack_too_far_or_is_a_fifo_is_refused(tmp_path, monkeypatch):
    import eval.episode as episode

    path = _trajectory_file(tmp_path / "big.npz", pos__drone_0=np.zeros((20_000, 3)))
    monkeypatch.setattr(episode, "MAX_TRAJECTORY_ENTRY_BYTES", 100_000)  # 480 kB entry
    with pytest.raises(ValueError, match="big.npz: .*unpacks to 480128 bytes"):
        episode.load_trajectory(path)
    os.mkfifo(tmp_path / "fifo.npz")
    with pytest.raises(ValueError, match="fifo.npz: not a regular file"):
        episode.load_trajectory(tmp_path / "fifo.npz")
