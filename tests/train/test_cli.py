"""Bad input to ``python -m train`` is an error that lists the valid choices."""

from __future__ import annotations

import pytest

from train.cli import main, parser
from train.config import TrainConfig


@pytest.mark.parametrize(
    "flag,value,listed",
    [
        ("--algo", "dqn", ("ppo", "sac", "td3")),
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
        ("algo", "dqn", "['ppo', 'sac', 'td3']"),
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


def test_hyperparameters_merge_over_the_algorithm_defaults():
    cfg = TrainConfig.from_dict(
        {"algo": "ppo", "hyper": {"n_steps": 64, "policy_kwargs": {"net_arch": [32]}}}
    )
    h = cfg.hyperparameters()
    assert h["n_steps"] == 64 and h["batch_size"] == 256
    assert h["policy_kwargs"] == {"net_arch": [32], "log_std_init": -1.0}
