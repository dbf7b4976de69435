"""Learning curves: every run draws its own; ``python -m train.curve`` draws several together."""

from __future__ import annotations

import logging
import sys

import numpy as np
import pytest

from eval.stats import wilson
from train import curve
from train.config import TrainConfig, load_yaml, merge
from train.runner import train

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
HEADER = "timesteps,env_steps,success_rate,ci_low,ci_high,mean_return,mean_steps,n,wall_s\n"


def _write_run(run, rows: list[tuple[int, float, int]]):
    """A run directory whose eval.csv holds (decisions, success rate, episodes) rows."""
    run.mkdir(parents=True)
    lines = [f"{t},{t * 24},{rate},0,1,-1.0,100,{n},1.0\n" for t, rate, n in rows]
    (run / "eval.csv").write_text(HEADER + "".join(lines))
    return run


def test_the_figure_shows_success_and_its_wilson_band(tmp_path):
    run = _write_run(tmp_path / "a", [(1000, 0.25, 40), (2000, 0.7, 40), (3000, 1.0, 40)])
    c = curve.read_curve(run)
    fig = curve.figure([c])
    ax = fig.axes[0]
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), [1000, 2000, 3000])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [0.25, 0.7, 1.0])
    band = ax.collections[0].get_paths()[0].vertices
    for x, k in ((1000, 10), (2000, 28), (3000, 40)):
        lo, hi = wilson(k, 40)
        ys = band[np.isclose(band[:, 0], x), 1]
        assert ys.min() == pytest.approx(lo) and ys.max() == pytest.approx(hi)
    assert "n=40" in ax.get_legend().get_texts()[0].get_text()


def test_cli_draws_several_runs_on_one_figure(tmp_path):
    a = _write_run(tmp_path / "a", [(1000, 0.5, 10), (2000, 0.6, 10)])
    b = _write_run(tmp_path / "b", [(1000, 0.1, 10), (3000, 0.9, 10)])
    out = tmp_path / "figs" / "both.png"
    args = [str(a), str(b / "eval.csv"), "--out", str(out), "--label", "A", "--label", "B"]
    assert curve.main(args) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    fig = curve.figure([curve.read_curve(a, "A"), curve.read_curve(b, "B")])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["A (n=10 per point)", "B (n=10 per point)"]


def test_cli_names_the_bad_file_row_and_column(tmp_path, capsys):
    out = str(tmp_path / "x.png")
    assert curve.main([str(tmp_path / "nowhere"), "--out", out]) == 2
    assert "nowhere/eval.csv: no such file" in capsys.readouterr().err
    bad = _write_run(tmp_path / "bad", [(1000, 0.5, 10)])
    (bad / "eval.csv").write_text(HEADER + "1000,24000,lots,0,1,-1,100,10,1\n")
    assert curve.main([str(bad), "--out", out]) == 2
    assert "bad/eval.csv line 2: column 'success_rate' is not a number" in capsys.readouterr().err
    (bad / "eval.csv").write_text("timesteps,n\n1000,10\n")
    assert curve.main([str(bad), "--out", out]) == 2
    assert "missing column(s) ['success_rate']" in capsys.readouterr().err
    with (bad / "eval.csv").open("w") as f:  # a hostile shipped eval.csv: refused unread
        f.write(HEADER)
        f.truncate(curve.MAX_CSV_BYTES + 1)
    assert curve.main([str(bad), "--out", out]) == 2
    assert "larger than" in capsys.readouterr().err
    assert curve.main([str(bad), "--out", str(tmp_path / "x.nope")]) == 2
    with pytest.raises(SystemExit):
        curve.main([str(bad), "--out", out, "--label", "one", "--label", "two"])
    assert not (tmp_path / "x.png").exists()


def test_without_matplotlib_a_run_warns_and_goes_on(tmp_path, monkeypatch, caplog):
    run = _write_run(tmp_path / "r", [(1000, 0.5, 10)])
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with caplog.at_level(logging.WARNING, logger="train.curve"):
        assert curve.write_run_curve(run) is None
    assert "matplotlib is needed" in caplog.text
    assert not (run / curve.CURVE_NAME).exists()
    assert curve.main([str(run), "--out", str(tmp_path / "c.png")]) == 2


def test_a_training_run_writes_its_learning_curve(tmp_path):
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(tmp_path / "run")})
    out = train(TrainConfig.from_dict(raw | {"steps": 64, "eval": raw["eval"] | {"every": 32}}))
    rows = (out / "eval.csv").read_text().splitlines()
    assert len(rows) == 3  # header, the evaluation at 32 decisions and the final one
    assert (out / curve.CURVE_NAME).read_bytes()[:8] == PNG_MAGIC
    assert curve.read_curve(out).decisions == (32, 64)


def test_out_that_is_not_a_regular_file_is_refused_and_leaves_no_temp_file(tmp_path, capsys):
    run = _write_run(tmp_path / "a", [(1000, 0.25, 40), (2000, 0.7, 40)])
    folder = tmp_path / "figs"
    folder.mkdir()
    assert curve.main([str(run), "--out", str(folder)]) == 2
    assert "exists and is not a regular file" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "figs"] and folder.is_dir()


def test_a_field_too_long_for_the_csv_reader_names_the_file(tmp_path, capsys):
    path = tmp_path / "eval.csv"
    path.write_text("timesteps,success_rate,n\n1," + "9" * 200_000 + ",40\n")
    with pytest.raises(ValueError, match=r"eval\.csv line \d+: not a run's eval\.csv"):
        curve.read_curve(path)
