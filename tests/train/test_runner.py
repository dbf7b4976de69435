"""Tiny-budget training runs: save, load, predict; determinism; resume; refusal to overwrite."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch

import hetswarm_marl
from agents.sb3 import algo_class, latest_checkpoint, load_policy
from train.cli import main
from train.config import TrainConfig, load_yaml, merge
from train.rundir import RunDirError
from train.runner import log_dir, train

SAC_TINY = {"learning_starts": 16, "buffer_size": 1000, "batch_size": 16}


def tiny(out, **over) -> TrainConfig:
    """The smoke config; off-policy algorithms get their own tiny budget (the smoke file's
    ``hyper`` holds PPO arguments, which SAC and TD3 refuse)."""
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(out), **over})
    if raw.get("algo") in ("sac", "td3") and "hyper" not in over:
        raw["hyper"] = SAC_TINY
    return TrainConfig.from_dict(raw)


def _params(path, algo: str = "ppo"):
    model = algo_class(algo).load(str(path), device="cpu")
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


def _stats(run):
    """The saved normalisation statistics (``vecnormalize.npz``) as plain arrays."""
    with np.load(run / "vecnormalize.npz", allow_pickle=False) as f:
        return {k: f[k].copy() for k in f.files}


@pytest.mark.parametrize("algo", ["ppo", "sac", "recurrent_ppo"])
@pytest.mark.parametrize("mode,learner", [("replace", "rover_0"), ("residual", "drone_0")])
def test_smoke_run_saves_loads_and_predicts(tmp_path, algo, mode, learner):
    cfg = tiny(tmp_path / "run", algo=algo, mode=mode, learner=learner)
    out = train(cfg)
    for name in ("config.yaml", "model.zip", "vecnormalize.pkl", "eval.csv", "best/model.zip"):
        assert (out / name).is_file(), name
    assert any((out / "logs").glob("events.out.tfevents*"))
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    obs, _ = env.reset(seed=0)
    for folder in (out, out / "best"):  # the best model is a folder that loads on its own
        policy = load_policy(folder, env, learner)
        action, _ = policy.predict(obs[learner])
        assert env.action_space(learner).contains(action), folder
    env.close()


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_same_seed_gives_the_same_parameters_and_statistics(tmp_path, algo):
    """A short run with a fixed seed reproduces its weights and its saved observation
    statistics exactly; another seed changes both."""
    a = train(tiny(tmp_path / "a", algo=algo, seed=3))
    b = train(tiny(tmp_path / "b", algo=algo, seed=3))
    pa, pb = _params(a / "model.zip", algo), _params(b / "model.zip", algo)
    assert pa.keys() == pb.keys()
    assert all(torch.equal(pa[k], pb[k]) for k in pa)
    sa, sb = _stats(a), _stats(b)
    assert sa["obs_count"] > 1  # updated during the run, not the initial statistics
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)
    c = train(tiny(tmp_path / "c", algo=algo, seed=4))
    pc, sc = _params(c / "model.zip", algo), _stats(c)
    assert not all(torch.equal(pa[k], pc[k]) for k in pa)
    assert not np.array_equal(sa["obs_mean"], sc["obs_mean"])


def test_resume_continues_the_step_count(tmp_path):
    out = train(tiny(tmp_path / "r", steps=64))
    assert latest_checkpoint(out).name == "ckpt_64_steps.zip"
    with pytest.raises(RunDirError, match="--resume"):
        train(tiny(tmp_path / "r", steps=128))
    train(tiny(tmp_path / "r", steps=128), resume=True)
    model = algo_class("ppo").load(str(out / "model.zip"), device="cpu")
    assert model.num_timesteps == 128
    assert latest_checkpoint(out).name == "ckpt_128_steps.zip"


def test_resume_with_other_settings_is_refused(tmp_path):
    train(tiny(tmp_path / "r"))
    with pytest.raises(RunDirError, match=r"differs .*'residual.scale'"):
        train(tiny(tmp_path / "r", residual={"scale": 0.9}), resume=True)


def test_cli_refuses_to_overwrite_and_resumes(tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["--config", "train/configs/smoke.yaml", "--out", str(out)]
    assert main(args) == 0
    stamp = (out / "model.zip").stat().st_mtime_ns
    assert main(args) == 2
    assert "--resume" in capsys.readouterr().err
    assert (out / "model.zip").stat().st_mtime_ns == stamp
    assert main(["--out", str(out), "--resume", "--steps", "96"]) == 0
    assert np.isclose(algo_class("ppo").load(str(out / "model.zip")).num_timesteps, 96)


def test_wall_clock_budget_stops_early_and_the_run_still_finishes(tmp_path):
    out = train(tiny(tmp_path / "w", steps=100_000, max_minutes=1e-6))
    model = algo_class("ppo").load(str(out / "model.zip"), device="cpu")
    assert 0 < model.num_timesteps < 100_000
    assert (out / "eval.csv").is_file() and latest_checkpoint(out) is not None


def test_a_run_stopped_abruptly_is_finished_on_resume(tmp_path):
    out = train(tiny(tmp_path / "k", steps=64))
    (out / "model.zip").unlink()  # as if killed after its last checkpoint
    train(tiny(tmp_path / "k", steps=64), resume=True)
    assert algo_class("ppo").load(str(out / "model.zip")).num_timesteps == 64


def _files(run):
    """Every file of a run directory and its bytes."""
    return {str(f.relative_to(run)): f.read_bytes() for f in sorted(run.rglob("*")) if f.is_file()}


def test_resume_without_checkpoints_is_refused_and_the_run_is_kept(tmp_path, capsys):
    """A finished run whose checkpoints/ was deleted: --resume would start again from step 0
    and overwrite model.zip, best/ and add a second run's rows to eval.csv; it is refused and
    nothing is touched."""
    out = train(tiny(tmp_path / "r", steps=64))
    shutil.rmtree(out / "checkpoints")
    before = _files(out)
    assert main(["--out", str(out), "--resume", "--steps", "128"]) == 2
    err = capsys.readouterr().err
    assert f"no checkpoint to resume in {out / 'checkpoints'}" in err
    assert "model.zip" in err and "eval.csv" in err and "nothing was changed" in err.lower()
    assert _files(out) == before
    assert not (out / "checkpoints").exists()


def test_resume_without_checkpoint_starts_only_where_nothing_was_written(tmp_path):
    """Without a checkpoint, a run directory holding only its config starts from step 0 (nothing
    to lose); logs of a start stopped before its first checkpoint are not overwritten."""
    from train.rundir import plan_run, write_config

    cfg = tiny(tmp_path / "r")
    write_config(tmp_path / "r", cfg, {})
    (tmp_path / "r" / "checkpoints").mkdir()  # empty: nothing to lose
    assert plan_run(cfg, resume=True).checkpoint is None
    (tmp_path / "r" / "logs").mkdir()
    (tmp_path / "r" / "logs" / "progress.csv").write_text("time/fps\n12\n")
    with pytest.raises(RunDirError, match=r"no checkpoint to resume .*\(logs/\).*delete .*logs"):
        plan_run(cfg, resume=True)
    assert (tmp_path / "r" / "logs" / "progress.csv").read_text() == "time/fps\n12\n"


@pytest.mark.parametrize("missing", [".pkl", ".npz"])
def test_resume_keeps_the_statistics_when_one_of_their_files_is_missing(tmp_path, missing):
    """Either statistics file restores the checkpoint's normalisation: the resumed run ends
    with the same statistics and weights as one resumed with both files."""
    ref = train(tiny(tmp_path / "ref", steps=64, seed=5))
    run = train(tiny(tmp_path / "run", steps=64, seed=5))
    (run / "checkpoints" / f"ckpt_vecnormalize_64_steps{missing}").unlink()
    train(tiny(ref, steps=128, seed=5), resume=True)
    train(tiny(run, steps=128, seed=5), resume=True)
    got, want = _stats(run), _stats(ref)
    assert want["obs_count"] > 128  # continued from the checkpoint's 64 steps, not reset
    for k in want:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)
    pr, pw = _params(run / "model.zip"), _params(ref / "model.zip")
    assert all(torch.equal(pr[k], pw[k]) for k in pw)


def test_resume_without_usable_statistics_is_refused_before_anything_is_written(tmp_path):
    out = train(tiny(tmp_path / "r", steps=64))
    ckpt = out / "checkpoints"
    (ckpt / "ckpt_vecnormalize_64_steps.pkl").unlink()
    (ckpt / "ckpt_vecnormalize_64_steps.npz").write_bytes(b"not a zip")
    before = _files(out)
    with pytest.raises(ValueError, match="ckpt_vecnormalize_64_steps.npz"):
        train(tiny(out, steps=128), resume=True)
    (ckpt / "ckpt_vecnormalize_64_steps.npz").unlink()
    del before["checkpoints/ckpt_vecnormalize_64_steps.npz"]
    with pytest.raises(ValueError, match="normalisation statistics are missing"):
        train(tiny(out, steps=128), resume=True)
    assert _files(out) == before


@pytest.mark.parametrize("reward", [False, True])
def test_a_run_without_observation_normalisation_trains_and_resumes(tmp_path, reward):
    """``normalize.obs: false`` trains (no observation statistics to write) and loads; with
    its pickled statistics gone it resumes only if it normalises nothing else."""
    cfg = {"steps": 64, "normalize": {"obs": False, "reward": reward}}
    out = train(tiny(tmp_path / "r", **cfg))
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    obs, _ = env.reset(seed=0)
    assert env.action_space("drone_0").contains(
        load_policy(out, env, "drone_0").predict(obs["drone_0"])[0]
    )
    env.close()
    (out / "checkpoints" / "ckpt_vecnormalize_64_steps.pkl").unlink()
    if reward:
        with pytest.raises(ValueError, match="normalisation statistics are missing"):
            train(tiny(out, **(cfg | {"steps": 128})), resume=True)
        return
    train(tiny(out, **(cfg | {"steps": 128})), resume=True)
    assert algo_class("ppo").load(str(out / "model.zip")).num_timesteps == 128


ALWAYS_OPEN = {"gate": True, "gate_min_speed": 0.0, "gate_max_distance": 50.0}


@pytest.mark.parametrize("features", ["full", "threat"])
def test_gated_zero_init_residual_loads_as_the_expert(tmp_path, features):
    """Before its first update a zero-initialised (gated) residual executes the expert's
    actions exactly; the loaded policy carries the gate recorded in the run's config."""
    hyper = SAC_TINY | {"learning_starts": 1000}  # no gradient step within 64 decisions
    residual = {"zero_init": True, "features": features, **ALWAYS_OPEN}
    cfg = tiny(tmp_path / "g", algo="sac", residual=residual, hyper=hyper)
    out = train(cfg)
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    policy = load_policy(out, env, "drone_0")
    assert policy.gate is not None and policy.gate.params.max_distance == 50.0
    assert (policy.view is not None) == (features == "threat")
    from agents.expert import make_expert_team

    team = make_expert_team(env)
    expert = team["drone_0"]
    obs, _ = env.reset(seed=0)
    for _ in range(60):
        mine = policy.predict(obs["drone_0"])[0]
        np.testing.assert_array_equal(mine, expert.predict(obs["drone_0"])[0])
        obs, *_ = env.step({"drone_0": mine, "rover_0": team["rover_0"].predict(obs["rover_0"])[0]})
    env.close()


def test_gate_that_never_opens_is_a_clear_error(tmp_path):
    cfg = tiny(tmp_path / "n", residual={"gate": True})  # smoke suite: no fast obstacle
    with pytest.raises(RuntimeError, match="gate never opened"):
        train(cfg)


def test_bad_gate_setting_names_the_field(tmp_path):
    with pytest.raises(ValueError, match="residual.gate_max_distance"):
        tiny(tmp_path / "b", residual={"gate": True, "gate_max_distance": -1.0})


def test_a_trained_partner_drives_the_other_agent_in_training_and_compare(tmp_path, capsys):
    from agents.residual import ResidualPolicy
    from train import compare
    from train.envs import make_parallel_env, make_team

    drone = train(tiny(tmp_path / "drone"))  # residual drone_0 (smoke config)
    cfg = tiny(
        tmp_path / "rover", mode="replace", learner="rover_0", partners={"drone_0": str(drone)}
    )
    team = make_team(cfg, make_parallel_env())
    assert isinstance(team["drone_0"], ResidualPolicy)
    rover = train(cfg)
    assert load_yaml(rover / "config.yaml")["partners"] == {"drone_0": str(drone)}
    args = ["--suite", "smoke", "--episodes", "1", "--no-expert"]
    assert compare.main([*args, "--policy", f"both={drone}+{rover}"]) == 0
    assert "| both |" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        compare.main([*args, "--policy", f"twice={drone}+{drone}"])


@pytest.mark.parametrize(
    "partners,match",
    [
        ({"drone_0": "runs/does-not-exist"}, "partners.drone_0: no run or model"),
        ({"rover_0": "."}, "unknown partners agent 'rover_0'"),  # the learner itself
        ({"tank_0": "."}, "unknown partners agent 'tank_0'"),
        ({"drone_0": "expert+chek"}, "partners.drone_0: no run or model.*expert\\+check"),
    ],
)
def test_bad_partners_are_named(tmp_path, partners, match):
    with pytest.raises(ValueError, match=match):
        tiny(tmp_path / "p", learner="rover_0", partners=partners)


def test_the_checked_expert_drone_can_partner_a_rover_learner(tmp_path):
    from agents.residual.threat_check import ThreatCheckDrone
    from train.envs import make_parallel_env, make_team

    cfg = tiny(tmp_path / "r", learner="rover_0", partners={"drone_0": "expert+check"})
    team = make_team(cfg, make_parallel_env())
    assert isinstance(team["drone_0"], ThreatCheckDrone)
    with pytest.raises(ValueError, match="partners.rover_0: .*drone agents"):
        tiny(tmp_path / "d", learner="drone_0", partners={"rover_0": "expert+check"})


def test_training_reward_weights_reach_the_env_and_bad_keys_are_named(tmp_path):
    from train.envs import make_single_env

    cfg = tiny(tmp_path / "w", env={"reward_weights": {"link": 0.0, "time": 0.0}})
    view = make_single_env(cfg, monitor=False)
    reward = view.unwrapped.env.config.reward  # SingleAgentEnv -> its HetSwarmParallelEnv
    assert reward.link == 0.0 and reward.time == 0.0
    assert reward.collision == -10.0  # the rest keep the env's defaults
    with pytest.raises(ValueError, match="env.reward_weights key 'speed'"):
        tiny(tmp_path / "b", env={"reward_weights": {"speed": 1.0}})
    with pytest.raises(ValueError, match="env.reward_weights.goal must be a number"):
        tiny(tmp_path / "c", env={"reward_weights": {"goal": "lots"}})


def test_resume_keeps_the_earlier_sessions_log(tmp_path):
    """SB3 rewrites ``progress.csv`` from the start: a resumed session logs beside it."""
    out = train(tiny(tmp_path / "r", steps=64))
    first = (out / "logs" / "progress.csv").read_bytes()
    train(tiny(tmp_path / "r", steps=128), resume=True)
    assert (out / "logs" / "progress.csv").read_bytes() == first
    assert (out / "logs" / "resumed-at-64" / "progress.csv").stat().st_size > 0
    assert log_dir(out, 64, resumed=True) == out / "logs" / "resumed-at-64-2"
    assert log_dir(out, 64, resumed=False) == out / "logs"


def test_a_run_moved_elsewhere_resumes_where_it_now_is(tmp_path):
    out = train(tiny(tmp_path / "r", steps=64))
    moved = tmp_path / "elsewhere" / "r"
    moved.parent.mkdir()
    out.rename(moved)
    train(tiny(moved, steps=128), resume=True)
    assert algo_class("ppo").load(str(moved / "model.zip"), device="cpu").num_timesteps == 128
    assert latest_checkpoint(moved).name == "ckpt_128_steps.zip" and not out.exists()
