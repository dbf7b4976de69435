"""The fps benchmark, the comparison tool, and training-time validation on eval's path: the
same episodes, outcomes and residual composition as ``python -m eval`` on the saved run."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from stable_baselines3.common.logger import Logger

import eval.cli
from agents.expert import make_expert_team
from agents.sb3 import ENV_DEFAULTS, RESIDUAL_DEFAULTS, algo_class, load_policy
from eval.stats import wilson
from train import bench, compare
from train.callbacks import HeldOutEval, learned_policy, save_model
from train.config import EnvSection, ResidualSection, TrainConfig, load_yaml, merge
from train.envs import make_parallel_env, make_vec_env
from train.evaluate import summarize
from train.rundir import write_config


def test_validation_summary_is_evals_wilson_interval_and_means():
    records = [
        {"success": i < 60, "team_return": float(i), "steps": 10 + i % 2} for i in range(100)
    ]
    s = summarize(records)
    assert (s["n"], s["successes"], s["success_rate"]) == (100, 60, 0.6)
    assert (s["ci_low"], s["ci_high"]) == wilson(60, 100)
    assert s["mean_return"] == pytest.approx(49.5) and s["mean_steps"] == pytest.approx(10.5)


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
    assert rows[0]["policies"] == "drone_0=expert,rover_0=expert"  # eval's record


def test_compare_rejects_a_bad_policy_argument(tmp_path):
    with pytest.raises(SystemExit):
        compare.main(["--policy", f"x={tmp_path}", "--episodes", "1"])


# ------------------------------------------------------------------ one evaluation path
def _config(out, **over) -> TrainConfig:
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(out), **over})
    return TrainConfig.from_dict(raw)


def _saved_run(cfg: TrainConfig, raw: dict | None = None):
    """A PPO model of ``cfg`` (untrained: random, non-zero corrections) saved as a run whose
    ``config.yaml`` is ``raw`` (default: what training writes)."""
    venv = make_vec_env(cfg)
    model = algo_class("ppo")("MlpPolicy", venv, seed=1, device="cpu", **cfg.hyperparameters())
    out = Path(cfg.out)
    write_config(out, cfg, {})
    if raw is not None:
        (out / "config.yaml").write_text(yaml.safe_dump(raw))
    save_model(model, out / "model.zip", venv, out / "vecnormalize.npz")
    return model, venv


def test_defaults_of_a_deployed_policy_are_trainings():
    """A key a run's config leaves out means at load what it meant in training."""
    section = dataclasses.asdict(ResidualSection())
    assert {k: section[k] for k in RESIDUAL_DEFAULTS} == RESIDUAL_DEFAULTS
    env = dataclasses.asdict(EnvSection())
    assert {k: env[k] for k in ENV_DEFAULTS} == ENV_DEFAULTS


@pytest.mark.parametrize("include", [True, False, None])
def test_training_and_loaded_residuals_execute_the_same_actions(tmp_path, include):
    """The composition validated during training and the one ``load_policy`` builds from the
    saved run act alike, with the expert's action in the observation or not. ``None``: a
    config without ``include_base_action`` and ``env.action_repeat`` (hand-written, or older
    than the keys): training's defaults hold for both (the loader used to read False and 1)."""
    res = {} if include is None else {"include_base_action": include}
    raw = _config(tmp_path / "run", mode="residual", learner="drone_0", residual=res).to_dict()
    if include is None:
        del raw["residual"]["include_base_action"], raw["env"]["action_repeat"]
    cfg = TrainConfig.from_dict(raw)  # how training reads that file
    model, venv = _saved_run(cfg, raw)
    env = make_parallel_env(cfg)
    trained = learned_policy(cfg, model, venv, env)
    loaded = load_policy(cfg.out, env, "drone_0")
    assert (trained.repeat, trained.include_base_action) == (
        cfg.env.action_repeat,
        cfg.residual.include_base_action,
    )
    rover = make_expert_team(env)["rover_0"]
    obs, _ = env.reset(seed=3, options={"scenario": "failure"})
    for policy in (trained, loaded, rover):
        policy.reset()
    moved = []
    for _ in range(40):
        a = trained.predict(obs["drone_0"])[0]
        np.testing.assert_array_equal(a, loaded.predict(obs["drone_0"])[0])
        moved.append(a)
        obs, *_ = env.step({"drone_0": a, "rover_0": rover.predict(obs["rover_0"])[0]})
        if not env.agents:
            break
    assert len(moved) > 8 and np.ptp(np.array(moved), axis=0).max() > 0  # not a constant
    env.close()
    venv.close()


def test_validation_records_are_python_m_evals_episode_for_episode(tmp_path, capsys):
    """Training-time validation (``HeldOutEval``) and ``python -m eval`` on the saved run, for
    the same suite, episodes and seed: the same episodes with the same outcomes and metrics."""
    cfg = _config(
        tmp_path / "run",
        mode="residual",
        learner="drone_0",
        eval={"every": 64, "episodes": 2, "seed": 7, "time_limit_s": None},
    )
    model, venv = _saved_run(cfg)
    model.set_logger(Logger(None, []))
    validation = HeldOutEval(cfg, tmp_path / "run")
    validation.init_callback(model)
    row = validation.run_eval()
    assert (tmp_path / "run" / "eval.csv").is_file() and row["n"] == 2
    out = tmp_path / "eval"
    argv = ["--suite", "smoke", "--episodes", "2", "--seed", "7", "--policy"]
    argv += [f"drone_0={cfg.out}", "--out", str(out), "--workers", "1"]
    assert eval.cli.main([*argv, "--no-progress", "--no-figures"]) == 0
    capsys.readouterr()
    evaluated = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    ignore = {"key", "policies", "trajectory"}
    got = [{k: v for k, v in r.items() if k not in ignore} for r in validation.records]
    want = [{k: v for k, v in r.items() if k not in ignore} for r in evaluated]
    assert [r["scenario"] for r in got] == ["smoke-0", "smoke-1"]
    assert got == sorted(want, key=lambda r: r["index"])
    validation.env.close()
    venv.close()
