"""Bad input to ``python -m train`` is an error that lists the valid choices."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from train.cli import main, parser
from train.config import TrainConfig


@pytest.mark.parametrize(
    "flag,value,listed",
    [
        ("--algo", "dqn", ("ppo", "sac", "td3", "recurrent_ppo")),
        ("--mode", "mix", ("replace", "residual")),
        ("--learner", "drone_3", ("drone_0", "rover_0")),
    ],
)
def test_unknown_choice_lists_the_valid_ones(flag, value, listed, capsys):
    with pytest.raises(SystemExit):
        parser().parse_args([flag, value])
    err = capsys.readouterr().err
    assert "invalid choice" in err and all(v in err for v in listed)


@pytest.mark.parametrize(
    "key,value,listed",
    [
        ("algo", "dqn", "['ppo', 'sac', 'td3', 'recurrent_ppo']"),
        ("mode", "mix", "['replace', 'residual']"),
        ("learner", "drone_3", "['drone_0', 'rover_0']"),
    ],
)
def test_unknown_value_in_a_config_file_lists_the_valid_ones(key, value, listed, tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"{key}: {value}\n")
    assert main(["--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert value in err and listed in err
    assert not (tmp_path / "o").exists()


def test_unknown_config_key_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['stepz'\]"):
        TrainConfig.from_dict({"stepz": 3})
    with pytest.raises(ValueError, match=r"env: unknown key\(s\) \['repeat'\]"):
        TrainConfig.from_dict({"env": {"repeat": 3}})


def test_the_history_stride_defaults_to_consecutive_decisions():
    """Absent: 1 (every config written before the key). With a single frame a stride changes
    nothing and is allowed, in residual mode too; a residual frame stack stays refused."""
    assert TrainConfig.from_dict({}).env.history_stride == 1
    cfg = TrainConfig.from_dict({"mode": "residual", "env": {"history_stride": 3}})
    assert (cfg.env.history, cfg.env.history_stride) == (1, 3)
    with pytest.raises(ValueError, match="env.history > 1 is for replace mode"):
        TrainConfig.from_dict({"mode": "residual", "env": {"history": 2, "history_stride": 3}})


def test_hyperparameters_merge_over_the_algorithm_defaults():
    cfg = TrainConfig.from_dict(
        {"algo": "ppo", "hyper": {"n_steps": 64, "policy_kwargs": {"net_arch": [32]}}}
    )
    h = cfg.hyperparameters()
    assert h["n_steps"] == 64 and h["batch_size"] == 256
    assert h["policy_kwargs"] == {"net_arch": [32], "log_std_init": -1.0}


@pytest.fixture
def no_training(monkeypatch):
    """Make any training start fail loudly: these inputs must be refused before it."""
    import train.runner

    def refuse(*_args, **_kwargs):
        raise AssertionError("training started on input that should have been refused")

    monkeypatch.setattr(train.runner, "train", refuse)


def _run(argv: list[str], capsys) -> tuple[int, str]:
    code = main(argv)
    return code, capsys.readouterr().err


def test_resume_without_out_is_refused(tmp_path, monkeypatch, no_training, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = _run(["--resume"], capsys)
    assert code == 2 and "--resume needs --out" in err
    assert list(tmp_path.iterdir()) == []  # no runs/default


@pytest.mark.parametrize("make", [None, "empty"])
def test_resume_of_a_missing_run_is_refused(make, tmp_path, no_training, capsys):
    out = tmp_path / "nothing-here"
    if make == "empty":
        out.mkdir()
    code, err = _run(["--resume", "--out", str(out)], capsys)
    assert code == 2 and f"cannot resume {out}" in err
    assert out.exists() == (make == "empty")


@pytest.mark.parametrize(
    "text,named",
    [
        ("algo: [ppo\n", "not a readable YAML file"),
        ("hyper: {learning_rate: fast}\n", "hyper.learning_rate"),
        ("hyper: {n_steps: 64.5}\n", "hyper.n_steps"),
        ("hyper: {gamma: .nan}\n", "hyper.gamma"),
        ("hyper: {learning_rat: 0.1}\n", "'learning_rat' is not an argument of ppo"),
        ("hyper: {policy_kwargs: {net_arch: [64, wide]}}\n", "net_arch"),
        ("steps: '100'\n", "steps"),
        ("steps: true\n", "steps"),
        ("seed: -1\n", "seed"),
        ("seed: 4294967296\n", "seed must be an integer in [0, 2**32 - 1]"),  # SB3's limit
        ("max_minutes: .inf\n", "max_minutes"),
        ("env: {time_limit_s: '60'}\n", "env.time_limit_s"),
        ("env: {history: 0}\n", "env.history must be"),
        ("env: {history_stride: 0}\n", "env.history_stride must be"),
        ("env: {history_stride: '2'}\n", "env.history_stride must be"),
        ("env: {history_stride: 1.5}\n", "env.history_stride must be"),
        ("env: {reward_weights: {goal: .nan}}\n", "env.reward_weights.goal"),
        ("env: [1, 2]\n", "env: expected a mapping"),
        ("residual: {scale: '0.5'}\n", "residual.scale"),
        ("residual: {gate: 1}\n", "residual.gate"),
        ("residual: {scale: 1.0e+300}\n", "residual.scale"),  # inf in float32: NaN actions
        ("residual: {gate_min_speed: 1.0e+300}\n", "residual.gate_min_speed"),
        ("residual: {gate_max_distance: .inf}\n", "residual.gate_max_distance"),
        ("normalize: {clip_obs: -1}\n", "normalize.clip_obs"),
        ("eval: {episodes: 0}\n", "eval.episodes"),
        ("algo: {a: 1}\n", "unknown algorithm"),
        ("num_envs: 100000\n", "num_envs must be <= 1024"),
        ("env: {action_repeat: 1000000000000000000}\n", "env.action_repeat must be <= 4096"),
    ],
)
def test_a_bad_config_is_refused_before_anything_is_created(
    text, named, tmp_path, no_training, capsys
):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    out = tmp_path / "run"
    code, err = _run(["--config", str(cfg), "--out", str(out)], capsys)
    assert code == 2 and named in err, err
    assert not out.exists()


def test_a_config_that_is_not_utf8_names_the_file(tmp_path, no_training, capsys):
    cfg = tmp_path / "latin1.yaml"
    cfg.write_bytes("algo: pp\xf6\n".encode("latin-1"))
    code, err = _run(["--config", str(cfg), "--out", str(tmp_path / "run")], capsys)
    assert code == 2 and str(cfg) in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["file", "proc"])
def test_an_out_that_cannot_be_a_run_directory_is_refused(kind, tmp_path, no_training, capsys):
    out = tmp_path / "a-file" if kind == "file" else Path("/proc/hetswarm-run")
    if kind == "file":
        out.write_text("results")
    code, err = _run(["--out", str(out), "--steps", "10"], capsys)
    assert code == 2 and str(out) in err
    if kind == "file":
        assert out.read_text() == "results"


def test_sac_entropy_coefficient_may_be_auto_or_a_number():
    for value in ("auto", "auto_0.1", 0.05):
        TrainConfig.from_dict({"algo": "sac", "hyper": {"ent_coef": value}})
    with pytest.raises(ValueError, match="hyper.ent_coef"):
        TrainConfig.from_dict({"algo": "sac", "hyper": {"ent_coef": [1]}})


def test_every_shipped_training_config_still_validates():
    from train.config import load_yaml

    configs = sorted((Path(__file__).resolve().parents[2] / "train" / "configs").glob("*.yaml"))
    assert len(configs) >= 5
    for path in configs:
        TrainConfig.from_dict(load_yaml(path), where=str(path))


def test_a_start_that_fails_building_the_model_leaves_no_run_behind(tmp_path, monkeypatch):
    """A failure while building (here: SB3 refusing a batch size) must not leave a folder with
    only config.yaml that blocks the rerun."""
    import train.runner

    def broken(*_args, **_kwargs):
        raise ValueError("the model could not be built")

    monkeypatch.setattr(train.runner, "build_model", broken)
    out = tmp_path / "run"
    cfg = TrainConfig.from_dict(
        {"out": str(out), "suite": "smoke", "steps": 8, "progress_bar": False}
    )
    with pytest.raises(ValueError, match="could not be built"):
        train.runner.train(cfg)
    assert not (out / "config.yaml").exists()
    monkeypatch.undo()
    from train.rundir import plan_run

    assert plan_run(cfg, resume=False).checkpoint is None  # the rerun may start


def test_resuming_a_missing_run_through_the_api_is_refused(tmp_path):
    from train.rundir import RunDirError, plan_run

    cfg = TrainConfig.from_dict({"out": str(tmp_path / "none")})
    with pytest.raises(RunDirError, match="no run there"):
        plan_run(cfg, resume=True)


def test_an_alias_bomb_config_is_refused_fast_with_bounded_memory(tmp_path, no_training, capsys):
    import tracemalloc

    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 9)]
    cfg = tmp_path / "bomb.yaml"
    cfg.write_text("\n".join(lines) + "\nhyper: *a8\n")
    assert cfg.stat().st_size < 1000
    tracemalloc.start()
    code, err = _run(["--config", str(cfg), "--out", str(tmp_path / "run")], capsys)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert code == 2 and str(cfg) in err
    assert peak < 50e6


@pytest.mark.parametrize("existed", [False, True])
def test_a_start_refused_at_build_time_leaves_out_as_it_was(existed, tmp_path, monkeypatch, capsys):
    """A run directory the command made is removed again when training refuses to start; one
    the user made (empty) is kept."""
    import train.runner

    def refuse_at_build(*_args, **_kwargs):
        raise ValueError("model folder x/vecnormalize.npz: obs_count is missing")

    monkeypatch.setattr(train.runner, "train", refuse_at_build)
    out = tmp_path / "run"
    if existed:
        out.mkdir()
    code, err = _run(["--out", str(out)], capsys)
    assert code == 2 and "obs_count is missing" in err
    assert out.exists() == existed


@pytest.mark.parametrize("kind", ["missing", "directory", "fifo"])
def test_a_config_path_that_is_no_file_is_named_for_what_it_is(kind, tmp_path, no_training, capsys):
    """A directory was reported as "does not exist"; a FIFO is refused without blocking."""
    cfg = tmp_path / "c.yaml"
    if kind == "directory":
        cfg.mkdir()
    elif kind == "fifo":
        os.mkfifo(cfg)
    code, err = _run(["--config", str(cfg), "--out", str(tmp_path / "run")], capsys)
    expected = {"missing": "does not exist", "directory": "a directory", "fifo": "regular file"}
    assert code == 2 and str(cfg) in err and expected[kind] in err, err
    assert not (tmp_path / "run").exists()
