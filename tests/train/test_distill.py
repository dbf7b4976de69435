"""``python -m train.distill``: the teacher's corrections as residual labels, the rollouts, the
fit, and a run whose folders load through ``python -m eval``'s loader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import hetswarm_marl
from agents.expert import make_expert_team
from agents.residual import ResidualPolicy, ThreatGate, ThreatView, compose
from agents.residual.distill import FitConfig, fit, rollout, teacher_delta
from agents.residual.threat_check import ThreatCheckDrone
from agents.sb3 import load_policy, policy_class
from hetswarm_marl.envs.layout import OBSTACLE_FEATURES
from tests.train.conftest import failure_env_fixture, short_distill_config
from train import distill

CONFIG = "train/configs/distill_drone_check.yaml"


def _crossing_obs(env, obs, layout):
    """``obs`` with one fast obstacle timed to cross the expert's course 1 s ahead."""
    expert = make_expert_team(env)["drone_0"]
    v = expert.predict(obs)[0][:2].astype(np.float64) * float(env.config.drone.max_speed_xy)
    u = v / np.linalg.norm(v)
    side = np.array([-u[1], u[0]])
    centre, vel, radius = v * 1.0 + side * 1.2, -side * 1.2, 0.25
    k, f = layout.shapes["obstacles"]
    rows = np.zeros((k, f))
    d = float(np.linalg.norm(centre))
    row = dict.fromkeys(OBSTACLE_FEATURES, 0.0) | {
        "near_dx": centre[0] * (d - radius) / d,
        "near_dy": centre[1] * (d - radius) / d,
        "dist": d - radius,
        "vx": vel[0],
        "vy": vel[1],
        "radius": radius,
        "valid": 1.0,
    }
    rows[0] = [row[name] for name in OBSTACLE_FEATURES]
    out = np.array(obs, np.float32)
    start = layout.slices["obstacles"].start
    out[start : start + k * f] = rows.ravel()
    return out


drone_env = pytest.fixture(scope="module")(failure_env_fixture)


def test_the_label_composes_to_the_teachers_action(drone_env):
    env, obs = drone_env
    layout = env.obs_layout("drone_0")
    view, vmax = ThreatView(layout), float(env.config.drone.max_speed_xy)
    case = _crossing_obs(env, obs["drone_0"], layout)
    for o in (np.asarray(obs["drone_0"], np.float32), case):
        base = make_expert_team(env)["drone_0"].predict(o)[0]
        teacher = ThreatCheckDrone(make_expert_team(env)["drone_0"], layout, vmax)
        want = teacher.predict(o)[0]
        for scale in (1.0, 0.7):
            delta = teacher_delta(teacher, view, o, base, scale)
            got = compose(base, view.to_world(delta, o), scale)
            np.testing.assert_allclose(got, want, atol=1e-6)
    assert teacher.corrections == 1, "the crossing case is corrected, the plain one is not"


def test_fit_learns_the_labels():
    import gymnasium as gym
    import torch

    rng = np.random.default_rng(0)
    x = rng.normal(size=(256, 6)).astype(np.float32)
    y = np.zeros((256, 3), np.float32)
    y[:, 0] = np.tanh(x[:, 0]) * 0.8
    obs_space = gym.spaces.Box(-100, 100, (6,), np.float32)
    act_space = gym.spaces.Box(-1, 1, (3,), np.float32)
    policy = policy_class("sac")(obs_space, act_space, lambda _: 1e-3, net_arch=[32])
    with torch.no_grad():
        before = float(
            torch.mean(
                (policy.actor(torch.as_tensor(x), deterministic=True) - torch.as_tensor(y)) ** 2
            )
        )
    after = fit(policy, x, y, FitConfig(epochs=40, batch_size=64), seed=0)
    assert after < before / 5


def test_teacher_rollout_labels_every_gated_step(drone_env):
    env, _ = drone_env
    from hetswarm_marl.scenarios.suites import get_suite

    scenario = get_suite("failure", 5, 0)[4]  # speed ratio 3: the crossing is fast
    obs, _ = env.reset(seed=1, options={"scenario": scenario})
    team = make_expert_team(env)
    layout = env.obs_layout("drone_0")
    teacher = ThreatCheckDrone(team["drone_0"], layout, float(env.config.drone.max_speed_xy))
    gate, view = ThreatGate(layout), ThreatView(layout)
    out = rollout(env, obs, "drone_0", team, teacher, gate, view, 1.0, None, 1.0, None)
    assert out.env_steps > 0 and len(out.views) == len(out.labels) == out.teacher_steps > 0
    assert out.views.shape[1] == view.size and out.labels.shape[1] == 3
    assert np.all(np.abs(out.labels) <= 1.0) and np.any(out.labels != 0)


@pytest.fixture
def short_config(tmp_path):
    return short_distill_config(tmp_path, CONFIG, 10.0, 2)  # long enough to meet the crosser


def test_a_short_run_writes_loadable_stages_and_its_curve(tmp_path, short_config, capsys):
    out = tmp_path / "run"
    args = ["--config", str(short_config), "--out", str(out), "--episodes", "2"]
    args += ["--rounds", "1", "--episodes-per-round", "1", "--epochs", "2"]
    assert distill.main(args) == 0
    summary = json.loads((out / "distill.json").read_text())
    assert [s["stage"] for s in summary["stages"]] == ["bc", "dagger-1"]
    assert summary["stages"][1]["pairs"] > summary["stages"][0]["pairs"] > 0
    rows = (out / "eval.csv").read_text().splitlines()
    assert rows[0].startswith("stage,") and len(rows) == 3
    env = hetswarm_marl.parallel_env(scenario="failure")
    env.reset(seed=0)
    for folder in (out, out / "best", out / "stages" / "bc"):
        policy = load_policy(folder, env, "drone_0")
        assert isinstance(policy, ResidualPolicy) and policy.repeat == 1
        assert policy.gate is not None and policy.view is not None
    with pytest.raises(SystemExit):
        distill.main(args)  # the run exists: nothing is overwritten
    assert "exists" in capsys.readouterr().err
    env.close()


@pytest.mark.parametrize(
    ("flag", "value", "words"),
    [
        ("--epochs", "1000000000", "distill.epochs"),
        ("--batch-size", "0", "distill.batch_size"),
        ("--lr", "nan", "distill.learning_rate"),
        ("--lr", "1e308", "distill.learning_rate must be a finite number in (0, 1], got 1e+308"),
        ("--lr", "0", "distill.learning_rate must be a finite number in (0, 1]"),
        ("--correction-weight", "1e308", "distill.correction_weight must be a finite number"),
        ("--dagger-seed", "-1", "--dagger-seed must be an integer >= 0, got -1"),
        ("--beta", "nan", "--beta"),
        ("--episodes-per-round", "100000", "--episodes-per-round"),
    ],
)
def test_bad_flags_are_named_before_anything_is_written(tmp_path, flag, value, words, capsys):
    out = tmp_path / "x"
    with pytest.raises(SystemExit):
        distill.main(["--config", CONFIG, "--out", str(out), flag, value])
    assert words in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"normalize": {"obs": True}}, "normalize.obs"),
        ({"env": {"action_repeat": 4}}, "env.action_repeat"),
        ({"algo": "ppo", "hyper": {}}, "algo"),
    ],
)
def test_configs_the_teacher_cannot_label_are_refused(tmp_path, change, field, capsys):
    raw = yaml.safe_load(Path(CONFIG).read_text())
    for key, value in change.items():
        raw[key] = {**raw[key], **value} if isinstance(value, dict) and value else value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(SystemExit):
        distill.main(["--config", str(path), "--out", str(tmp_path / "x")])
    assert field in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_fixed_seed_reproduces_the_weights(tmp_path, short_config):
    from agents.sb3 import read_weights

    def run(name):
        out = tmp_path / name
        args = ["--config", str(short_config), "--out", str(out), "--episodes", "2"]
        assert distill.main([*args, "--rounds", "1", "--episodes-per-round", "1", "--no-val"]) == 0
        return read_weights("sac", out / "model.zip")

    a, b = run("a"), run("b")
    assert a.keys() == b.keys()
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)
