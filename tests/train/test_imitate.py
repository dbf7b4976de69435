"""``python -m train.imitate`` (BC + DAgger into a model folder) and ``init_from`` (an RL run
that starts from the clone): tiny budgets on smoke layouts."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

import hetswarm_marl
from agents.expert import make_expert_team
from agents.imitation.bc import predict_actions
from agents.imitation.history import FrameHistory, stack_episode
from agents.imitation.trail import LeaderTrail, trail_episode, trail_size
from agents.sb3 import algo_class, config_history_stride, load_policy, read_stats, read_weights
from hetswarm_marl.scenarios.suites import get_suite
from hetswarm_marl.wrappers import SingleAgentEnv
from train.callbacks import save_model
from train.cli import main as train_main
from train.collect import main as collect_main
from train.config import TrainConfig, load_yaml, merge
from train.envs import make_parallel_env, make_single_env, make_vec_env
from train.imitate import main as imitate_main
from train.rundir import RunPlan, write_config
from train.runner import build_model, train

DATASET = "test/rover-smoke-v0"


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("datasets")
    argv = ["--learner", "rover_0", "--suite", "smoke", "--episodes", "2"]
    argv += ["--dataset-id", DATASET, "--out", str(root), "--time-limit", "2", "--history", "2"]
    assert collect_main(argv + ["--history-stride", "2"]) == 0
    return root


def imitate(datasets, out, *extra: str) -> int:
    argv = ["--dataset", DATASET, "--data-root", str(datasets), "--out", str(out)]
    argv += ["--epochs", "5", "--dagger-epochs", "2", "--episodes-per-round", "1"]
    return imitate_main(argv + list(extra))


@pytest.fixture(scope="module")
def clone(datasets, tmp_path_factory):
    """BC + one DAgger round, 2-frame history 2 decisions apart (the dataset's suggestion),
    action repeat 2."""
    out = tmp_path_factory.mktemp("clone") / "bc-rover"
    assert imitate(datasets, out, "--rounds", "1", "--action-repeat", "2") == 0
    return out


def _short_episode_env():
    env = hetswarm_marl.parallel_env(scenario="failure")
    spec = dataclasses.replace(get_suite("smoke", 1, seed=3)[0], time_limit_s=1.0)
    return env, spec


def test_imitate_writes_loadable_stage_folders(clone):
    summary = json.loads((clone / "imitation.json").read_text())
    bc, round1 = summary["stages"]
    assert bc["stage"] == "bc" and round1["stage"] == "dagger-1"
    assert bc["mse_after"] < bc["mse_untrained"]
    assert round1["relabelled"] > 0
    assert round1["aggregated"] == bc["samples"] + round1["relabelled"]
    cfg = yaml.safe_load((clone / "config.yaml").read_text())
    assert (cfg["mode"], cfg["learner"], cfg["env"]["history"]) == ("replace", "rover_0", 2)
    assert cfg["env"]["history_stride"] == 2
    assert json.loads((clone / "imitation.json").read_text())["plan"]["history_stride"] == 2
    final = read_weights("ppo", clone / "model.zip")
    last = read_weights("ppo", clone / "dagger-1" / "model.zip")
    first = read_weights("ppo", clone / "bc" / "model.zip")
    assert all(torch.equal(final[k], last[k]) for k in final)
    assert not all(torch.equal(final[k], first[k]) for k in final)
    env, _ = _short_episode_env()
    for folder in (clone, clone / "bc", clone / "dagger-1"):
        policy = load_policy(folder, env, "rover_0")
        assert (policy.history.k, policy.history.stride, policy.repeat) == (2, 2, 2)


def test_loaded_clone_acts_in_the_env_on_its_frame_stack(clone):
    """The loaded policy decides every 2 steps on 2 decision observations 2 decisions apart:
    the same actions as the network on frames stacked by hand."""
    env, spec = _short_episode_env()
    policy = load_policy(clone, env, "rover_0")
    team = make_expert_team(env)
    stats = read_stats(clone / "vecnormalize.npz")
    history, held = FrameHistory(2, 2), None
    obs, _ = env.reset(seed=0, options={"scenario": spec})
    policy.reset()
    steps = 0
    while env.agents:
        action = policy.predict(obs["rover_0"])[0]
        if steps % 2 == 0:
            stacked = stats.normalize_obs(history.push(obs["rover_0"]))
            held = predict_actions(policy.model, stacked[None])[0]
        np.testing.assert_allclose(action, held, atol=1e-6)
        assert env.action_space("rover_0").contains(action)
        actions = {a: team[a].predict(obs[a])[0] for a in env.agents if a != "rover_0"}
        obs, *_ = env.step(actions | {"rover_0": action})
        steps += 1
    assert steps > 4


def test_a_recurrent_clone_trains_on_sequences_and_acts_with_its_state(datasets, tmp_path):
    """``--algo recurrent_ppo``: BC on the episodes as sequences and a DAgger round into a
    folder that loads without pickle; the loaded policy's actions over an episode are the
    network's on the whole sequence of its decisions, and start over after a reset."""
    from agents.imitation.sequences import sequence_actions
    from agents.sb3 import RECURRENT

    out = tmp_path / "lstm"
    extra = ["--algo", RECURRENT, "--lstm-hidden", "16", "--seq-len", "8", "--history", "1"]
    assert imitate(datasets, out, "--rounds", "1", "--action-repeat", "2", *extra) == 0
    stages = json.loads((out / "imitation.json").read_text())["stages"]
    assert stages[0]["mse_after"] < stages[0]["mse_untrained"]
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["algo"] == RECURRENT
    assert cfg["hyper"]["policy_kwargs"]["lstm_hidden_size"] == 16
    env, spec = _short_episode_env()
    policy = load_policy(out, env, "rover_0")
    team = make_expert_team(env)
    for _ in range(2):
        obs, _ = env.reset(seed=0, options={"scenario": spec})
        policy.reset()
        decisions, actions, steps = [], [], 0
        while env.agents:
            action = policy.predict(obs["rover_0"])[0]
            if steps % 2 == 0:
                decisions.append(policy.normalize(obs["rover_0"]))
                actions.append(action)
            others = {a: team[a].predict(obs[a])[0] for a in env.agents if a != "rover_0"}
            obs, *_ = env.step(others | {"rover_0": action})
            steps += 1
        starts = np.zeros(len(decisions), bool)
        starts[0] = True
        whole = sequence_actions(policy.model, np.stack(decisions), starts)
        np.testing.assert_allclose(np.stack(actions), np.clip(whole, -1, 1), atol=1e-5)
    assert len(decisions) > 4


def test_imitate_refuses_an_existing_folder_and_a_wrong_learner(datasets, clone, capsys):
    assert imitate(datasets, clone, "--rounds", "0") == 2
    assert "already exists" in capsys.readouterr().err
    other = clone.parent / "other"
    assert imitate(datasets, other, "--learner", "drone_0") == 2
    assert "records rover_0" in capsys.readouterr().err
    assert imitate(datasets, other, "--dataset", "test/none-v0") == 2
    assert "no Minari dataset" in capsys.readouterr().err
    assert imitate(datasets, other, "--history-stride", "0") == 2
    assert "--history-stride must be an integer in [1, 4096]" in capsys.readouterr().err
    assert not other.exists()


@pytest.mark.parametrize(
    "extra,named",
    [
        (["--seed", str(2**32)], "--seed must be an integer in [0, 2**32 - 1]"),
        (["--dagger-seed", str(2**128 - 1), "--rounds", "2"], "dagger.seed + rounds"),
    ],
)
def test_seeds_that_would_fail_after_cloning_are_refused_before(
    datasets, tmp_path, capsys, extra, named
):
    """An SB3 seed past 2**32 (NumPy's global generator) or a rollout seed past 2**128 failed
    once BC had run and written bc/, with a message naming no flag (and a rerun was refused)."""
    out = tmp_path / "clone"
    assert imitate(datasets, out, *extra) == 2
    assert named in capsys.readouterr().err
    assert not out.exists()


def test_a_leader_trail_clone_records_it_and_loads_with_it(datasets, tmp_path):
    """``--leader-trail``: the folder's config says so, the network sees each frame with the
    trail appended, and the loaded policy pushes the trail every env step: its decisions are
    the network's on frames built by hand that way."""
    out = tmp_path / "trail"
    assert imitate(datasets, out, "--rounds", "1", "--action-repeat", "2", "--leader-trail") == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["env"]["leader_trail"] is True
    env, spec = _short_episode_env()
    policy = load_policy(out, env, "rover_0")
    n = env.observation_space("rover_0").shape[0]
    assert policy.model.observation_space.shape == (2 * (n + trail_size()),)
    trail, history = LeaderTrail(env.obs_layout("rover_0")), FrameHistory(2, 2)
    stats = read_stats(out / "vecnormalize.npz")
    team = make_expert_team(env)
    obs, _ = env.reset(seed=0, options={"scenario": spec})
    policy.reset()
    steps, held = 0, None
    while env.agents:
        action = policy.predict(obs["rover_0"])[0]
        frame = trail.push(obs["rover_0"])
        if steps % 2 == 0:
            held = predict_actions(policy.model, stats.normalize_obs(history.push(frame))[None])[0]
        np.testing.assert_allclose(action, held, atol=1e-6)
        actions = {a: team[a].predict(obs[a])[0] for a in env.agents if a != "rover_0"}
        obs, *_ = env.step(actions | {"rover_0": action})
        steps += 1
    assert steps > 4


@pytest.mark.parametrize(
    "over, message",
    [
        ({"learner": "drone_0"}, "replace-mode rover learner"),
        ({"mode": "residual"}, "replace-mode rover learner"),
        ({"env": {"leader_trail": "yes"}}, "env.leader_trail must be true or false"),
        ({"num_envs": 4}, "does not support env.leader_trail"),
    ],
)
def test_a_leader_trail_where_it_cannot_work_is_refused(tmp_path, over, message):
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(tmp_path / "x")})
    raw = merge(raw, {"mode": "replace", "learner": "rover_0", "env": {"leader_trail": True}})
    with pytest.raises(ValueError, match=message):
        TrainConfig.from_dict(merge(raw, over))


def test_a_folder_with_a_bad_leader_trail_is_refused(clone, tmp_path):
    folder = tmp_path / "edited"
    shutil.copytree(clone, folder)
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    env, _ = _short_episode_env()
    for value, message in ((1, "env.leader_trail must be true or false"), (True, "do not match")):
        cfg["env"]["leader_trail"] = value
        (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
        with pytest.raises(ValueError, match=message):
            load_policy(folder, env, "rover_0")


# --- RL fine-tuning from the clone ----------------------------------------------------------


@pytest.fixture(scope="module")
def flat_clone(datasets, tmp_path_factory):
    """A BC-only clone without a frame stack (history 1; the dataset's stride 2 is recorded
    and changes nothing), action repeat 2 as smoke.yaml."""
    out = tmp_path_factory.mktemp("flat") / "bc-flat"
    assert imitate(datasets, out, "--rounds", "0", "--history", "1", "--action-repeat", "2") == 0
    return out


def finetune_config(out, init_from, **over) -> TrainConfig:
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(out), "mode": "replace"})
    raw = merge(raw, {"learner": "rover_0", "init_from": str(init_from), **over})
    return TrainConfig.from_dict(raw)


def test_finetune_starts_at_the_clones_behaviour(flat_clone, tmp_path):
    """The fresh run's policy and normalisation are the clone's: its first predictions are
    the clone's; then VecNormalize updates its statistics as usual, so they stay close."""
    cfg = finetune_config(tmp_path / "ft", flat_clone)
    venv = make_vec_env(cfg)
    model = build_model(RunPlan(tmp_path / "ft", cfg, None), venv)
    fresh_cfg = dataclasses.replace(cfg, init_from=None)
    fresh = build_model(RunPlan(tmp_path / "fresh", fresh_cfg, None), make_vec_env(fresh_cfg))
    env, spec = _short_episode_env()
    clone = load_policy(flat_clone, env, "rover_0")
    obs, _ = env.reset(seed=0, options={"scenario": spec})
    raw = obs["rover_0"]
    first = model.predict(venv.normalize_obs(raw[None]), deterministic=True)[0][0]
    np.testing.assert_allclose(np.clip(first, -1, 1), clone.decide(raw), atol=1e-6)
    untrained = fresh.predict(venv.normalize_obs(raw[None]), deterministic=True)[0][0]
    assert not np.allclose(untrained, clone.decide(raw), atol=1e-3)
    obs = venv.reset()
    for _ in range(5):
        mine = np.clip(model.predict(obs, deterministic=True)[0][0], -1, 1)
        np.testing.assert_allclose(mine, clone.decide(venv.get_original_obs()[0]), atol=0.01)
        obs, *_ = venv.step(mine[None])
    venv.close()


def test_a_config_with_init_from_trains_and_records_it(flat_clone, tmp_path):
    path = tmp_path / "ft.yaml"
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"mode": "replace", "learner": "rover_0"})
    path.write_text(yaml.safe_dump(raw | {"init_from": str(flat_clone)}))
    out = tmp_path / "ft"
    assert train_main(["--config", str(path), "--out", str(out)]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["init_from"] == str(flat_clone)


def _actor_and_critic(model) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    policy = model.policy
    actor = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
    critic = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
    return [p.detach().clone() for p in actor + [policy.log_std]], [
        p.detach().clone() for p in critic
    ]


@pytest.mark.parametrize("warmup,actor_moves", [(1000, False), (40, True)])
def test_critic_warmup_freezes_the_clone_until_its_step_count(
    flat_clone, tmp_path, warmup, actor_moves
):
    """With ``critic_warmup`` longer than the run (64 decisions, rollouts of 32) the saved
    actor is the clone's to the bit while the value network learned; with 40 the first
    update (after 32 decisions) fits the critic alone and the second (after 64) the actor."""
    cfg = finetune_config(tmp_path / "ft", flat_clone, critic_warmup=warmup)
    venv = make_vec_env(cfg)
    start_actor, start_critic = _actor_and_critic(
        build_model(RunPlan(tmp_path / "x", cfg, None), venv)
    )
    venv.close()
    out = train(cfg)
    actor, critic = _actor_and_critic(algo_class("ppo").load(str(out / "model.zip"), device="cpu"))
    same = [torch.equal(a, b) for a, b in zip(actor, start_actor, strict=True)]
    assert all(same) != actor_moves
    assert not all(torch.equal(a, b) for a, b in zip(critic, start_critic, strict=True))


@pytest.mark.parametrize(
    "over,message",
    [
        ({"critic_warmup": -1}, "critic_warmup must be"),
        ({"critic_warmup": 8, "algo": "sac"}, "for ppo"),
    ],
)
def test_a_bad_critic_warmup_is_named(tmp_path, over, message):
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(tmp_path / "r"), **over})
    with pytest.raises(ValueError, match=message):
        TrainConfig.from_dict(raw)


@pytest.mark.parametrize(
    "folder,over,message",
    [
        ("clone", {}, "env.history: 2"),  # the run has no frame stack
        ("clone", {"env": {"history": 2}}, "env.history_stride: 2"),  # consecutive frames
        ("flat_clone", {"algo": "sac", "hyper": {"learning_starts": 8}}, "algo: 'ppo'"),
        ("flat_clone", {"env": {"action_repeat": 3}}, "env.action_repeat: 2"),
        ("flat_clone", {"learner": "drone_0"}, "learner: 'rover_0'"),
        ("flat_clone", {"env": {"leader_trail": True}}, "env.leader_trail: False"),
        ("flat_clone", {"hyper": {"policy_kwargs": {"net_arch": [32]}}}, "net_arch"),
    ],
)
def test_init_from_a_folder_that_does_not_fit_is_refused(request, tmp_path, folder, over, message):
    cfg = finetune_config(tmp_path / "ft", request.getfixturevalue(folder), **over)
    venv = make_vec_env(cfg)
    with pytest.raises(ValueError, match=message):
        build_model(RunPlan(tmp_path / "ft", cfg, None), venv)
    venv.close()


def test_init_from_a_missing_folder_is_a_config_error(tmp_path):
    with pytest.raises(ValueError, match="init_from: no model folder"):
        finetune_config(tmp_path / "ft", tmp_path / "none")


def test_init_from_an_ensemble_folder_names_its_members(tmp_path):
    folder = tmp_path / "ens"
    (folder / "member-1").mkdir(parents=True)
    (folder / "ensemble.yaml").write_text("learner: drone_0\nmembers: [member-1]\n")
    with pytest.raises(ValueError, match="init_from: .*ensemble folder.*member"):
        finetune_config(tmp_path / "ft", folder)


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("history", 0, "env.history must be"),
        ("history", 3, "do not match"),
        ("history_stride", 0, "env.history_stride must be"),
        ("history_stride", "2", "env.hi"),
        ("history", 10**9, r"env.history must be an integer in \[1, 4096\]"),  # not 320 GiB
        ("history_stride", 10**12, r"env.history_stride must be an integer in \[1, 4096\]"),
    ],
)
def test_a_folder_whose_history_does_not_fit_is_refused(clone, tmp_path, key, value, message):
    folder = tmp_path / "edited"
    shutil.copytree(clone, folder)
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    cfg["env"][key] = value
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    env, _ = _short_episode_env()
    with pytest.raises(ValueError, match=message):
        load_policy(folder, env, "rover_0")


def test_a_frame_stacked_clone_fine_tunes_and_loads_with_its_history(clone, tmp_path):
    """A clone with a 2-frame history (stride 2) fine-tunes in a run with ``env.history: 2``,
    ``env.history_stride: 2``: the training
    env stacks the same frames, the run starts at the clone's behaviour and loads with it."""
    over = {"env": {"action_repeat": 2, "history": 2, "history_stride": 2, "time_limit_s": 1.0}}
    cfg = finetune_config(tmp_path / "ft", clone, **over)
    venv = make_vec_env(cfg)
    env, _ = _short_episode_env()
    assert venv.observation_space.shape == (2 * env.observation_space("rover_0").shape[0],)
    model = build_model(RunPlan(tmp_path / "ft", cfg, None), venv)
    cloned = load_policy(clone, env, "rover_0")
    venv.reset()  # (VecNormalize updates its statistics here: compare on the clone's)
    frames = venv.get_original_obs()[0]
    mine = model.predict(cloned.normalize(frames)[None], deterministic=True)[0][0]
    np.testing.assert_allclose(np.clip(mine, -1, 1), cloned.decide(frames), atol=1e-6)
    venv.close()


def test_a_folder_without_a_history_stride_loads_with_consecutive_frames(clone, tmp_path):
    """Model folders written before ``env.history_stride`` existed: stride 1, as they trained."""
    folder = tmp_path / "older"
    shutil.copytree(clone, folder)
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    del cfg["env"]["history_stride"]
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    assert config_history_stride(cfg) == 1 and config_history_stride({}) == 1
    env, _ = _short_episode_env()
    policy = load_policy(folder, env, "rover_0")
    assert (policy.history.k, policy.history.stride, policy.repeat) == (2, 1, 2)


@pytest.mark.parametrize("trail", [False, True], ids=["frames", "leader-trail"])
def test_training_view_and_deployed_policy_stack_the_same_frames(tmp_path, trail):
    """Action repeat 2, history 3, stride 4: over an episode, the training view (what
    ``train.envs`` builds) shows the learner the stacked vectors that the deployed
    ``SB3Policy`` of the saved run decides on when fed the same raw observations, and both
    are the loader's rows of the raw frames (``stack_episode`` with stride 2 * 4 env steps).
    With ``env.leader_trail`` every frame carries the leader's path, recorded at every env
    step in all three (``episode_pairs``' ``trail_episode`` offline)."""
    limit = 4.0 if trail else 1.0  # the drone's climb over, it flies a path
    env_over = {"action_repeat": 2, "history": 3, "history_stride": 4, "time_limit_s": limit}
    over = {"env": env_over | {"leader_trail": trail}}
    out = tmp_path / "run"
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"out": str(out), "mode": "replace"})
    cfg = TrainConfig.from_dict(merge(raw, {"learner": "rover_0", **over}))
    venv = make_vec_env(cfg)
    model = algo_class("ppo")("MlpPolicy", venv, seed=1, device="cpu", **cfg.hyperparameters())
    write_config(out, cfg, {})
    save_model(model, out / "model.zip", venv, out / "vecnormalize.npz")
    venv.close()
    assert yaml.safe_load((out / "config.yaml").read_text())["env"]["history_stride"] == 4

    view = make_single_env(cfg, monitor=False)
    inner = view.env.env.env if trail else view.env.env
    assert isinstance(inner, SingleAgentEnv)
    frames: list[np.ndarray] = []
    inner_reset, inner_step = inner.reset, inner.step

    def reset(**kwargs):
        obs, info = inner_reset(**kwargs)
        frames.append(obs)
        return obs, info

    def step(action):
        result = inner_step(action)
        frames.append(result[0])
        return result

    inner.reset, inner.step = reset, step
    rng = np.random.default_rng(0)
    obs, _ = view.reset(seed=4)
    trained, done = [], False
    while not done:
        trained.append(obs)
        action = rng.uniform(-1, 1, view.action_space.shape).astype(np.float32)
        obs, _, terminated, truncated, _ = view.step(action)
        done = terminated or truncated
    view.close()
    assert len(trained) > 12  # well past the stack's span of 8 decisions

    policy = load_policy(out, make_parallel_env(cfg), "rover_0")
    deployed = []
    decide = policy.decide

    def seen(observation, deterministic=True):
        deployed.append(np.array(observation))
        return decide(observation, deterministic)

    policy.decide = seen
    policy.reset()
    for frame in frames[:-1]:  # the observations an action was taken on
        policy.predict(frame)
    np.testing.assert_array_equal(np.stack(deployed), np.stack(trained))
    raw = np.stack(frames[:-1])
    n = raw.shape[1]
    assert np.stack(trained).shape[1] == 3 * (n + (trail_size() if trail else 0))
    recorded = trail_episode(inner.env.obs_layout("rover_0"), raw) if trail else raw
    offline = stack_episode(recorded, 3, stride=8)[::2]
    np.testing.assert_array_equal(offline, np.stack(trained))


# --- init_from a folder with malformed statistics or config fields ----------------------------


@pytest.fixture(scope="module")
def tiny_folder(tmp_path_factory):
    """A replace model folder that fits ``tiny_run_config`` (PPO, rover_0, action repeat 2,
    SB3's default widths, statistics clipped at 5), with random weights: no imitation run."""
    from tests.agents.model_folders import write_model_folder

    cfg = {
        "algo": "ppo",
        "mode": "replace",
        "learner": "rover_0",
        "env": {"action_repeat": 2},
        "normalize": {"obs": True, "reward": False, "clip_obs": 5.0},
        "hyper": {"policy_kwargs": {"net_arch": [64, 64]}},
    }
    env, _ = _short_episode_env()
    return write_model_folder(tmp_path_factory.mktemp("tiny") / "folder", env, cfg)


def tiny_run_config(tmp_path, folder) -> Path:
    raw = merge(load_yaml("train/configs/smoke.yaml"), {"mode": "replace", "learner": "rover_0"})
    raw = merge(raw, {"normalize": {"clip_obs": 5.0}, "init_from": str(folder)})
    path = tmp_path / "ft.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_init_from_the_tiny_folder_takes_its_statistics(tiny_folder, tmp_path):
    cfg = TrainConfig.from_dict(load_yaml(tiny_run_config(tmp_path, tiny_folder)))
    venv = make_vec_env(cfg)
    build_model(RunPlan(tmp_path / "ft", cfg, None), venv)
    saved = np.load(tiny_folder / "vecnormalize.npz")
    np.testing.assert_array_equal(venv.obs_rms.var, saved["obs_var"])
    assert venv.obs_rms.count == float(saved["obs_count"])
    venv.close()


WARM_START_EDITS = {
    "obs_count nan": ("npz", lambda z: z | {"obs_count": np.float64(np.nan)}, "obs_count must be"),
    "obs_count 0": ("npz", lambda z: z | {"obs_count": np.float64(0.0)}, "obs_count must be"),
    "obs_count missing": (
        "npz",
        lambda z: {k: v for k, v in z.items() if k != "obs_count"},
        "obs_count is missing",
    ),
    "obs_count overflows the update": (
        "npz",
        lambda z: z | {"obs_count": np.float64(1e300), "obs_var": z["obs_var"] + 1e10},
        "overflows",
    ),
    "obs_var inf": ("npz", lambda z: z | {"obs_var": z["obs_var"] + np.inf}, "obs_var holds non"),
    "obs_mean string": (
        "npz",
        lambda z: z | {"obs_mean": z["obs_mean"].astype(str)},
        "obs_mean must be a vector of real numbers",
    ),
    "normalize: true": ("yaml", lambda c: c | {"normalize": True}, "normalize must be a mapping"),
    "normalize.obs: 'no'": (
        "yaml",
        lambda c: c | {"normalize": {"obs": "no"}},
        "normalize.obs must be true or false",
    ),
    "env: x": ("yaml", lambda c: c | {"env": "x"}, "env must be a mapping"),
}


@pytest.mark.parametrize("case", list(WARM_START_EDITS))
def test_init_from_malformed_fields_is_refused_before_the_run_starts(
    tiny_folder, tmp_path, capsys, case
):
    """``python -m train --init-from`` a folder with a bad field: an error naming the file and
    the field, at load time; nothing is left behind (the --out it made is removed again)."""
    kind, edit, message = WARM_START_EDITS[case]
    folder = tmp_path / "folder"
    shutil.copytree(tiny_folder, folder)
    if kind == "npz":
        np.savez(folder / "vecnormalize.npz", **edit(dict(np.load(folder / "vecnormalize.npz"))))
        where = "folder/vecnormalize.npz"
    else:
        cfg = edit(yaml.safe_load((folder / "config.yaml").read_text()))
        (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
        where = "folder/config.yaml"
    out = tmp_path / "ft"
    assert train_main(["--config", str(tiny_run_config(tmp_path, folder)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert where in err and re.search(message, err), err
    assert not out.exists()
