"""agents.sb3.load_policy: a trained run (or model zip) is a Policy; bad files fail at load;
loading never unpickles (rigged folders run nothing) unless the pickle opt-in is given."""

from __future__ import annotations

import base64
import io
import json
import logging
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

import hetswarm_marl
from agents.base import Policy
from agents.expert import make_expert_team
from agents.residual import ResidualPolicy
from agents.sb3 import (
    SB3Policy,
    algo_class,
    latest_checkpoint,
    load_policy,
    stats_for,
)
from tests.agents.model_folders import spaces_venv, write_model_folder

REPO = Path(__file__).resolve().parents[2]


def _train(out: Path, mode: str, learner: str) -> Path:
    """A tiny run through the CLI (``train`` is a program of the repo, not installed)."""
    cmd = [
        sys.executable,
        "-m",
        "train",
        "--config",
        "train/configs/smoke.yaml",
        "--mode",
        mode,
        "--learner",
        learner,
        "--out",
        str(out),
    ]
    subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, timeout=120)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {
        "residual": _train(root / "res", "residual", "drone_0"),
        "replace": _train(root / "rep", "replace", "rover_0"),
    }


@pytest.fixture()
def env():
    e = hetswarm_marl.parallel_env(scenario="dynamic")
    yield e
    e.close()


def test_residual_run_is_a_policy_composing_the_expert(runs, env):
    policy = load_policy(runs["residual"], env, "drone_0")
    assert isinstance(policy, Policy) and isinstance(policy, ResidualPolicy)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs["drone_0"])
    assert env.action_space("drone_0").contains(action)


def test_replace_run_and_checkpoint_zip_load(runs, env):
    policy = load_policy(runs["replace"], env, "rover_0")
    assert isinstance(policy, SB3Policy)
    ckpt = latest_checkpoint(runs["replace"])
    from_zip = load_policy(ckpt, env, "rover_0")
    obs, _ = env.reset(seed=0)
    a, _ = from_zip.predict(obs["rover_0"])
    assert a.shape == (2,) and a.dtype == np.float32


def test_policy_holds_its_decision_for_the_action_repeat(runs, env):
    policy = load_policy(runs["replace"], env, "rover_0")
    assert policy.repeat == 2
    obs, _ = env.reset(seed=0)
    first, _ = policy.predict(obs["rover_0"])
    held, _ = policy.predict(obs["rover_0"] * 0.5)
    np.testing.assert_array_equal(first, held)


def test_wrong_agent_is_a_clear_error(runs, env):
    with pytest.raises(ValueError, match="trained for 'drone_0', not 'rover_0'"):
        load_policy(runs["residual"], env, "rover_0")


def test_mismatched_spaces_are_a_clear_error(runs):
    other = hetswarm_marl.parallel_env(scenario="dynamic", obs={"k_obstacles": 4})
    with pytest.raises(ValueError, match="do not match 'drone_0'"):
        load_policy(runs["residual"], other, "drone_0")


def test_corrupt_model_file_is_a_clear_error(runs, env, tmp_path):
    bad = tmp_path / "run"
    shutil.copytree(runs["replace"], bad)
    (bad / "best" / "model.zip").write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="cannot load ppo model from .*model.zip"):
        load_policy(bad, env, "rover_0")


def test_missing_path_and_missing_config_are_clear_errors(env, tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_policy(tmp_path / "nope", env, "drone_0")
    (tmp_path / "model.zip").write_bytes(b"x")
    with pytest.raises(ValueError, match="no config.yaml"):
        load_policy(tmp_path, env, "drone_0")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            "".join(
                [f"a0: &a0 [{', '.join(['x'] * 10)}]\n"]
                + [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 9)]
            )
            + "notes: *a8\n",
            "config.yaml",
        ),
        ("# " + "x" * (2 << 20) + "\n", "bytes"),
    ],
    ids=["alias bomb", "2 MB"],
)
def test_a_hostile_model_config_fails_fast_naming_it(runs, env, tmp_path, extra, message):
    """A downloaded model folder's config.yaml is read within size and alias limits."""
    bad = tmp_path / "run"
    shutil.copytree(runs["replace"], bad)
    with (bad / "config.yaml").open("a") as f:
        f.write(extra)
    with pytest.raises(ValueError, match=message) as info:
        load_policy(bad, env, "rover_0")
    assert "config.yaml" in str(info.value) and len(str(info.value)) < 1000


def test_zero_residual_policy_is_the_expert(env):
    class Zero:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(3, np.float32), state

        def reset(self):
            return None

    expert = make_expert_team(env)["drone_0"]
    twin = make_expert_team(env)["drone_0"]
    policy = ResidualPolicy(twin, Zero(), 0.5, include_base_action=True, repeat=3)
    policy.reset()
    expert.reset()
    obs, _ = env.reset(seed=2)
    for _ in range(10):
        a, _ = policy.predict(obs["drone_0"])
        b, _ = expert.predict(obs["drone_0"])
        np.testing.assert_array_equal(a, b)
        obs, *_ = env.step({"drone_0": a, "rover_0": np.zeros(2, np.float32)})


# --- loading never unpickles (issue 11, item 4) ---------------------------------------------


class TouchOnUnpickle:
    """Unpickling this runs ``Path.touch(marker)``: a stand-in for any code a file may carry."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


CASES = {  # algo -> (mode, learner, net_arch)
    "ppo": ("replace", "rover_0", {"pi": [32, 16], "vf": [24]}),
    "sac": ("residual", "drone_0", [32, 32]),
    "td3": ("replace", "drone_0", [16, 8]),
}


def _model_dir(root: Path, algo: str, env) -> Path:
    """A model folder as training writes it: config.yaml, model.zip, .pkl and .npz statistics
    (non-trivial: random means and variances, clipping at 5)."""
    mode, learner, net_arch = CASES[algo]
    cfg = {
        "algo": algo,
        "mode": mode,
        "learner": learner,
        "env": {"action_repeat": 1},
        "residual": {"scale": 0.5, "include_base_action": True},
        "normalize": {"obs": True, "reward": False, "clip_obs": 5.0},
        "hyper": {"policy_kwargs": {"net_arch": net_arch}},
    }
    return write_model_folder(root / algo, env, cfg)


@pytest.fixture(scope="module")
def model_dirs(tmp_path_factory):
    env = hetswarm_marl.parallel_env(scenario="dynamic")
    root = tmp_path_factory.mktemp("models")
    dirs = {algo: _model_dir(root, algo, env) for algo in CASES}
    env.close()
    return dirs


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _rewrite_zip(zip_path: Path, change) -> None:
    """Rewrite a zip with ``change(entries)`` applied to its {name: bytes}."""
    with zipfile.ZipFile(zip_path) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    change(entries)
    with zipfile.ZipFile(zip_path, "w") as z:
        for name, raw in entries.items():
            z.writestr(name, raw)


def _rig_data_entry(zip_path: Path, marker: Path) -> None:
    """Add a cloudpickled payload to the zip's ``data`` entry, as SB3 stores objects."""

    def rig(entries: dict) -> None:
        data = json.loads(entries["data"])
        payload = base64.b64encode(pickle.dumps(TouchOnUnpickle(marker))).decode()
        data["rigged"] = {":type:": "<class 'object'>", ":serialized:": payload}
        entries["data"] = json.dumps(data).encode()

    _rewrite_zip(zip_path, rig)


def _rig_folder(folder: Path, marker: Path) -> None:
    _rig_data_entry(folder / "model.zip", marker)
    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(TouchOnUnpickle(marker)))


def _net(policy):
    return policy.residual if isinstance(policy, ResidualPolicy) else policy


def test_the_rig_runs_code_through_sb3s_own_load(model_dirs, tmp_path):
    """The rigged files below really carry code: SB3's ``load`` runs it."""
    folder = _copy(model_dirs["ppo"], tmp_path / "rigged")
    marker = tmp_path / "ran"
    _rig_folder(folder, marker)
    algo_class("ppo").load(str(folder / "model.zip"), device="cpu")
    assert marker.exists()


def test_rigged_model_folder_loads_without_running_its_code(model_dirs, env, tmp_path):
    folder = _copy(model_dirs["ppo"], tmp_path / "rigged")
    marker = tmp_path / "ran"
    _rig_folder(folder, marker)
    policy = load_policy(folder, env, "rover_0")
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs["rover_0"])
    assert env.action_space("rover_0").contains(action)
    assert not marker.exists(), "loading the model folder ran code from its files"


def test_rigged_statistics_without_npz_are_refused_unread(model_dirs, env, tmp_path):
    folder = _copy(model_dirs["sac"], tmp_path / "rigged")
    marker = tmp_path / "ran"
    _rig_folder(folder, marker)
    (folder / "vecnormalize.npz").unlink()
    with pytest.raises(ValueError, match=r"rigged: config.yaml says observations are normal"):
        load_policy(folder, env, "drone_0")
    assert not marker.exists()


def test_rigged_weights_and_object_arrays_are_refused(model_dirs, env, tmp_path):
    import torch

    marker = tmp_path / "ran"
    folder = _copy(model_dirs["ppo"], tmp_path / "weights")
    buf = io.BytesIO()
    torch.save({"log_std": TouchOnUnpickle(marker)}, buf)
    _rewrite_zip(
        folder / "model.zip", lambda entries: entries.update({"policy.pth": buf.getvalue()})
    )
    with pytest.raises(ValueError, match="cannot load ppo model from .*model.zip"):
        load_policy(folder, env, "rover_0")
    folder = _copy(model_dirs["ppo"], tmp_path / "stats")
    arrays = dict(np.load(folder / "vecnormalize.npz"))
    arrays["obs_mean"] = np.array([TouchOnUnpickle(marker)], dtype=object)
    np.savez(folder / "vecnormalize.npz", **arrays)
    with pytest.raises(ValueError, match="cannot read normalisation statistics"):
        load_policy(folder, env, "rover_0")
    assert not marker.exists()


@pytest.mark.parametrize("algo", list(CASES))
def test_safe_load_acts_as_sb3s_own_load(model_dirs, env, algo):
    from stable_baselines3.common.vec_env import VecNormalize

    folder = model_dirs[algo]
    mode, learner, _ = CASES[algo]
    net = _net(load_policy(folder, env, learner))
    model = algo_class(algo).load(str(folder / "model.zip"), device="cpu")
    obs_space, act_space = model.observation_space, model.action_space
    stats = VecNormalize.load(str(folder / "vecnormalize.pkl"), spaces_venv(obs_space, act_space))
    stats.training = False
    rng = np.random.default_rng(7)
    scale = 3.0 * np.sqrt(stats.obs_rms.var)
    observations = rng.normal(stats.obs_rms.mean, scale, (20, *obs_space.shape)).astype(np.float32)
    want = np.stack(
        [model.predict(stats.normalize_obs(o), deterministic=True)[0] for o in observations]
    )
    got = np.stack([net.decide(o) for o in observations])
    np.testing.assert_allclose(got, np.clip(want, -1, 1), rtol=0, atol=1e-6)
    assert np.ptp(got, axis=0).max() > 1e-3, "the observations should give different actions"


def test_normalised_model_without_statistics_is_refused(model_dirs, env, tmp_path):
    folder = _copy(model_dirs["ppo"], tmp_path / "nostats")
    (folder / "vecnormalize.npz").unlink()
    (folder / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match=r"nostats: .*normalize.obs: true.*no vecnormalize.npz"):
        load_policy(folder, env, "rover_0")
    with pytest.raises(ValueError, match=r"nostats: .*no vecnormalize.pkl.*convert_models"):
        load_policy(folder, env, "rover_0", allow_pickle=True)


def test_pickle_opt_in_on_a_folder_without_the_pickle_says_to_drop_it(model_dirs, env, tmp_path):
    """Imitation runs (and models/replace-drone, replace-rover) write only vecnormalize.npz:
    the pickle path cannot load them, and the error says to load without the opt-in rather
    than pointing at tools/convert_models.py, which converts the other way."""
    folder = _copy(model_dirs["ppo"], tmp_path / "npzonly")
    (folder / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match=r"npzonly: .*no vecnormalize.pkl") as err:
        load_policy(folder, env, "rover_0", allow_pickle=True)
    assert "without allow_pickle / HETSWARM_ALLOW_PICKLE=1" in str(err.value)
    assert "convert_models" not in str(err.value)
    load_policy(folder, env, "rover_0")  # the pickle-free loader reads the .npz


@pytest.mark.parametrize("how", ["argument", "environment"])
def test_pickle_opt_in_warns_and_loads_the_same_policy(model_dirs, env, how, caplog, monkeypatch):
    folder = model_dirs["ppo"]
    safe = load_policy(folder, env, "rover_0")
    if how == "environment":
        monkeypatch.setenv("HETSWARM_ALLOW_PICKLE", "1")
    with caplog.at_level(logging.WARNING, logger="agents.sb3"):
        pickled = load_policy(folder, env, "rover_0", allow_pickle=how == "argument")
    assert any("pickle" in r.message and r.levelno == logging.WARNING for r in caplog.records)
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(pickled.decide(obs["rover_0"]), safe.decide(obs["rover_0"]))


def test_no_warning_without_the_opt_in(model_dirs, env, caplog, monkeypatch):
    monkeypatch.delenv("HETSWARM_ALLOW_PICKLE", raising=False)
    with caplog.at_level(logging.WARNING, logger="agents.sb3"):
        load_policy(model_dirs["ppo"], env, "rover_0")
    assert not [r for r in caplog.records if "pickle" in r.message]


def test_architecture_in_config_must_match_the_weights(model_dirs, env, tmp_path):
    folder = _copy(model_dirs["td3"], tmp_path / "arch")
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    cfg["hyper"]["policy_kwargs"]["net_arch"] = [64, 64]
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match=r"net_arch \[64, 64\] does not match the weights"):
        load_policy(folder, env, "drone_0")


def test_training_writes_npz_statistics_beside_every_model(runs):
    for run in runs.values():
        assert (run / "vecnormalize.npz").is_file() and (
            run / "best" / "vecnormalize.npz"
        ).is_file()
        ckpts = sorted((run / "checkpoints").glob("ckpt_*_steps.zip"))
        assert len(ckpts) >= 2  # the periodic one and the final one
        for ckpt in ckpts:
            assert stats_for(ckpt) is not None, f"no .npz statistics for {ckpt.name}"
            assert stats_for(ckpt, ".pkl") is not None, "--resume reads the pickle"


def test_a_zip_bomb_in_the_statistics_is_refused_before_unpacking(model_dirs, env, tmp_path):
    """A 64 MB array of zeros packs into a small ``vecnormalize.npz``; the loader reads the
    zip's directory and refuses it without decompressing."""
    folder = _copy(model_dirs["ppo"], tmp_path / "bomb")
    arrays = dict(np.load(folder / "vecnormalize.npz"))
    arrays["obs_var"] = np.zeros(8 << 20)
    np.savez_compressed(folder / "vecnormalize.npz", **arrays)
    assert (folder / "vecnormalize.npz").stat().st_size < 1 << 20
    message = r"vecnormalize.npz: entry 'obs_var.npy' unpacks to 671089\d\d bytes"
    with pytest.raises(ValueError, match=message):
        load_policy(folder, env, "rover_0")


def _pad_directory(zip_path: Path, entries: int) -> None:
    """Add ``entries`` empty entries: the zip's central directory grows ~50 bytes each."""
    with zipfile.ZipFile(zip_path, "a") as z:
        for i in range(entries):
            z.writestr(f"pad/{i}", b"")


@pytest.mark.parametrize("name", ["model.zip", "vecnormalize.npz"])
def test_a_zip_with_a_huge_directory_is_refused_before_it_is_parsed(
    model_dirs, env, tmp_path, name
):
    """zipfile builds one ZipInfo per directory entry before anything can be checked (a 1 GB
    zip of empty entries: millions, gigabytes of memory); the directory's size is read from
    the zip's end record first and a model's zip has a handful of entries."""
    folder = _copy(model_dirs["ppo"], tmp_path / "padded")
    _pad_directory(folder / name, 2000)
    with pytest.raises(ValueError, match=rf"{name}.*zip directory is \d+ bytes, over the limit"):
        load_policy(folder, env, "rover_0")


def test_the_zip_directory_check_reads_zip64_end_records(tmp_path):
    from agents.model_stats import check_zip_directory

    path = tmp_path / "z64.zip"
    with zipfile.ZipFile(path, "w") as z:
        with z.open("big", "w", force_zip64=True) as f:
            f.write(b"x")
        for i in range(70_000):  # past 65535 entries: a zip64 end record
            z.writestr(str(i), b"")
    with pytest.raises(ValueError, match="zip directory is"):
        check_zip_directory(path)
    (tmp_path / "junk.zip").write_bytes(b"\0" * 100)
    with pytest.raises(ValueError, match="not a zip file"):
        check_zip_directory(tmp_path / "junk.zip")


# --- hostile layer sizes, statistics and config fields ----------------------------------------


def _write_weights(folder: Path, state: dict) -> None:
    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    _rewrite_zip(
        folder / "model.zip", lambda entries: entries.update({"policy.pth": buf.getvalue()})
    )


def _wide(shape: tuple[int, int]):
    """A weight of ``shape`` that the file stores as one number (a stride-0 view)."""
    import torch

    return torch.zeros(1).expand(*shape)


def _zeros(shape: tuple[int, int]):
    import torch

    return torch.zeros(shape)


def _no_network_built(monkeypatch) -> None:
    import agents.sb3

    def refuse(*args, **kwargs):
        raise AssertionError("a network was built from hostile weights")

    monkeypatch.setattr(agents.sb3, "build_network", refuse)


def _ppo_layers(obs: int, widths: list[int], act: int = 2, make=None) -> dict:
    """The weights of a PPO policy (``widths``: hidden layers of both MLPs), shapes only."""
    make = make or _wide
    state, inputs = {}, obs
    for i, width in enumerate(widths):
        state[f"mlp_extractor.policy_net.{2 * i}.weight"] = make((width, inputs))
        state[f"mlp_extractor.value_net.{2 * i}.weight"] = make((width, inputs))
        inputs = width
    state["action_net.weight"] = make((act, inputs))
    state["value_net.weight"] = make((1, inputs))
    return state


def _rover_obs(env) -> int:
    return env.observation_space("rover_0").shape[0]


HOSTILE_WEIGHTS = {
    # the tester's 24 KB zip: a (4e6, 0) layer made the loader allocate 1.4 GB
    "zero-size layer": (
        lambda obs: {
            "mlp_extractor.policy_net.0.weight": _zeros((64, obs)),
            "mlp_extractor.policy_net.2.weight": _zeros((4_000_000, 0)),
            "action_net.weight": _zeros((2, 0)),
        },
        r"policy_net.2.weight has shape \(4000000, 0\): it takes 0 inputs",
    ),
    "too wide": (
        lambda obs: _ppo_layers(obs, [64, 5000], make=_wide),
        r"policy_net.2.weight has 5000 outputs, outside \[1, 4096\]",
    ),
    "too deep": (lambda obs: _ppo_layers(obs, [8] * 17), "17 hidden layers, over the limit of 16"),
    "layers that do not chain": (
        lambda obs: _ppo_layers(obs, [64, 64]) | {"action_net.weight": _wide((2, 32))},
        r"action_net.weight has shape \(2, 32\): it takes 32 inputs where the layer before",
    ),
    "no output": (
        lambda obs: _ppo_layers(obs, [64]) | {"value_net.weight": _wide((0, 64))},
        r"value_net.weight has 0 outputs",
    ),
    "claims 100 M weights": (
        lambda obs: _ppo_layers(obs, [4096] * 4, make=_wide),
        r"policy.pth claims \d+ weights, over the limit of 67108864",
    ),
}


@pytest.mark.parametrize("case", list(HOSTILE_WEIGHTS))
def test_hostile_layer_sizes_are_refused_before_a_network_is_built(
    model_dirs, env, tmp_path, monkeypatch, case
):
    """A small model.zip whose tensors claim huge, empty or mismatched layers is refused from
    their shapes, naming the file and the tensor, before a network of those sizes exists."""
    make, message = HOSTILE_WEIGHTS[case]
    folder = _copy(model_dirs["ppo"], tmp_path / "hostile")
    _write_weights(folder, make(_rover_obs(env)))
    assert (folder / "model.zip").stat().st_size < 64 << 10
    _no_network_built(monkeypatch)
    with pytest.raises(ValueError, match=message) as info:
        load_policy(folder, env, "rover_0")
    assert "hostile/model.zip" in str(info.value)


def test_critics_that_are_not_copies_of_the_first_are_refused(
    model_dirs, env, tmp_path, monkeypatch
):
    """SAC's critic count comes from the ``critic.qf<k>`` keys: 99 extra keys of one number
    each must not make the loader build 100 full critics."""
    import torch

    from agents.sb3 import read_weights

    folder = _copy(model_dirs["sac"], tmp_path / "critics")
    state = read_weights("sac", folder / "model.zip")
    _write_weights(folder, state | {"critic.qf99.0.weight": torch.zeros(1, 1)})
    _no_network_built(monkeypatch)
    with pytest.raises(
        ValueError, match=r"critics/model.zip: critic.qf<k>: 3 critics numbered up to 99"
    ):
        load_policy(folder, env, "drone_0")
    state["critic.qf1.0.weight"] = state["critic.qf1.0.weight"][:, :-1]
    _write_weights(folder, state)
    with pytest.raises(ValueError, match=r"critic.qf1 has layers"):
        load_policy(folder, env, "drone_0")


STATS_EDITS = {
    "clip_obs array": (
        lambda z: z | {"clip_obs": np.array([1.0, 2.0])},
        "clip_obs must be one number",
    ),
    "clip_obs string": (lambda z: z | {"clip_obs": np.array("x")}, "clip_obs must be one number"),
    "clip_obs float32 overflow": (lambda z: z | {"clip_obs": np.float64(1e39)}, "clip_obs must be"),
    "epsilon 0": (lambda z: z | {"epsilon": np.float64(0.0)}, "epsilon must be finite and > 0"),
    "norm_obs array": (
        lambda z: z | {"norm_obs": np.array([True, False])},
        "norm_obs must be one boolean",
    ),
    "norm_obs string": (
        lambda z: z | {"norm_obs": np.array("yes")},
        "norm_obs must be one boolean",
    ),
    "obs_mean strings": (
        lambda z: z | {"obs_mean": np.array(["a"] * len(z["obs_mean"]))},
        "obs_mean must be a vector of real numbers",
    ),
    "obs_mean complex": (
        lambda z: z | {"obs_mean": z["obs_mean"] + 1j},
        "obs_mean must be a vector of real numbers",
    ),
    "obs_mean nan": (
        lambda z: z | {"obs_mean": z["obs_mean"] * np.nan},
        "obs_mean holds non-finite",
    ),
    "obs_var negative": (lambda z: z | {"obs_var": -z["obs_var"]}, "obs_var must be >= 0"),
    "obs_var shape": (
        lambda z: z | {"obs_var": z["obs_var"][:-1]},
        "obs_mean .* and obs_var .* differ",
    ),
    "obs_count nan": (
        lambda z: z | {"obs_count": np.float64(np.nan)},
        "obs_count must be finite and > 0",
    ),
    "obs_count negative": (
        lambda z: z | {"obs_count": np.float64(-5)},
        "obs_count must be finite and > 0",
    ),
    "obs_var missing": (
        lambda z: {k: v for k, v in z.items() if k != "obs_var"},
        "obs_var is missing",
    ),
}


@pytest.mark.parametrize("case", list(STATS_EDITS))
def test_malformed_statistics_are_a_value_error_naming_file_and_field(
    model_dirs, env, tmp_path, case
):
    edit, message = STATS_EDITS[case]
    folder = _copy(model_dirs["ppo"], tmp_path / "stats")
    arrays = edit(dict(np.load(folder / "vecnormalize.npz")))
    np.savez(folder / "vecnormalize.npz", **arrays)
    with pytest.raises(ValueError, match=rf"stats/vecnormalize.npz: {message}"):
        load_policy(folder, env, "rover_0")


def test_statistics_without_a_count_still_load_and_act(model_dirs, env, tmp_path):
    """A deployed policy does not need ``obs_count`` (a warm start does)."""
    folder = _copy(model_dirs["ppo"], tmp_path / "nocount")
    arrays = dict(np.load(folder / "vecnormalize.npz"))
    del arrays["obs_count"]
    np.savez(folder / "vecnormalize.npz", **arrays)
    obs, _ = env.reset(seed=0)
    got = load_policy(folder, env, "rover_0").decide(obs["rover_0"])
    np.testing.assert_array_equal(
        got, load_policy(model_dirs["ppo"], env, "rover_0").decide(obs["rover_0"])
    )


CONFIG_EDITS = {
    "normalize: true": (
        "ppo",
        lambda c: c | {"normalize": True},
        "normalize must be a mapping, got bool",
    ),
    "normalize: [1]": (
        "ppo",
        lambda c: c | {"normalize": [1]},
        "normalize must be a mapping, got list",
    ),
    "normalize.obs: 'false'": (
        "ppo",
        lambda c: c | {"normalize": {"obs": "false"}},
        "normalize.obs must be true or false, got 'false'",
    ),
    "hyper: [1]": ("ppo", lambda c: c | {"hyper": [1]}, "hyper must be a mapping, got list"),
    "hyper: x": ("ppo", lambda c: c | {"hyper": "x"}, "hyper must be a mapping, got str"),
    "hyper.policy_kwargs: [1]": (
        "ppo",
        lambda c: c | {"hyper": {"policy_kwargs": [1]}},
        "hyper.policy_kwargs must be a mapping, got list",
    ),
    "env: [1]": ("ppo", lambda c: c | {"env": [1]}, "env must be a mapping, got list"),
    "env.history_stride: 1e9": (
        "ppo",
        lambda c: c | {"env": {"history_stride": 10**9}},
        r"env.history_stride must be an integer in \[1, 4096\]",
    ),
    "env.action_repeat: 1e18": (
        "ppo",
        lambda c: c | {"env": {"action_repeat": 10**18}},
        r"env.action_repeat must be an integer in \[1, 4096\]",
    ),
    "env.leader_trail: 1": (
        "ppo",
        lambda c: c | {"env": {"leader_trail": 1}},
        "env.leader_trail must be",
    ),
    "residual: x": ("sac", lambda c: c | {"residual": "x"}, "residual must be a mapping, got str"),
    "residual.scale: x": (
        "sac",
        lambda c: c | {"residual": {"scale": "x"}},
        "residual.scale must be",
    ),
    # out-of-range residual values fail at load naming file and key, not at the first step
    "residual.scale: -1": (
        "sac",
        lambda c: c | {"residual": {"scale": -1.0}},
        r"residual.scale must be > 0",
    ),
    "residual.scale: 1e300 (inf in float32: a closed gate's zero correction became NaN)": (
        "sac",
        lambda c: c | {"residual": {"scale": 1e300, "gate": True}},
        r"residual.scale must be > 0 and at most 3.4e\+38",
    ),
    "residual.gate_min_speed: -1 (a threat view took every obstacle for a threat)": (
        "sac",
        lambda c: c | {"residual": {"features": "threat", "gate_min_speed": -1.0}},
        r"residual.gate_min_speed must be a number in \[0, 1e\+06\]",
    ),
    "residual.gate_min_speed: 1e300 (OverflowError in the gate)": (
        "sac",
        lambda c: c | {"residual": {"gate": True, "gate_min_speed": 1e300}},
        "residual.gate_min_speed must be",
    ),
    "residual.gate_max_distance: 0": (
        "sac",
        lambda c: c | {"residual": {"gate": True, "gate_max_distance": 0}},
        "residual.gate_max_distance must be a finite number > 0",
    ),
    "learner: 100 kB list": ("ppo", lambda c: c | {"learner": ["x" * 100] * 1000}, "trained for"),
}


@pytest.mark.parametrize("case", list(CONFIG_EDITS))
def test_malformed_config_fields_are_a_value_error_naming_file_and_field(
    model_dirs, env, tmp_path, case
):
    algo, edit, message = CONFIG_EDITS[case]
    folder = _copy(model_dirs[algo], tmp_path / "cfg")
    cfg = edit(yaml.safe_load((folder / "config.yaml").read_text()))
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match=message) as info:
        load_policy(folder, env, CASES[algo][1])
    assert "cfg/config.yaml" in str(info.value) and len(str(info.value)) < 300


def test_a_pickle_that_is_not_vecnormalize_statistics_is_named(tmp_path):
    import pickle

    from agents.sb3 import load_pickled_stats

    path = tmp_path / "vecnormalize.pkl"
    path.write_bytes(pickle.dumps({"clip_obs": 10.0}))
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl: not the pickle of an SB3 VecNormal"):
        load_pickled_stats(path)


@pytest.mark.parametrize(
    ("recorded", "warns"),
    [
        (None, False),
        ("e915b7e17a95", False),  # the shipped models' expert: same actions, input checks since
        ("6d1c94913fd4", True),  # an expert before the paper's controller (stale models)
    ],
)
def test_loading_warns_only_when_the_expert_acts_otherwise(recorded, warns, caplog):
    from agents.sb3 import expert_digest, warn_if_expert_changed

    with caplog.at_level(logging.WARNING, logger="agents.sb3"):
        warn_if_expert_changed({"expert_digest": recorded} if recorded else {})
        warn_if_expert_changed({"expert_digest": expert_digest()})
    assert ("the expert's source changed" in caplog.text) is warns
