"""agents.ensemble: a folder with ensemble.yaml loads as the mean of its member models, through
``load_policy`` and ``python -m eval``; a bad or hostile ensemble.yaml is refused by name."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import hetswarm_marl
from agents.ensemble import ENSEMBLE_NAME, EnsemblePolicy, combine_actions, read_ensemble
from agents.sb3 import load_policy
from tests.agents.model_folders import write_model_folder

REPO = Path(__file__).resolve().parents[2]
LEARNER = "drone_0"


def _member(folder: Path, env, seed: int) -> Path:
    """A replace-mode PPO drone model folder (random weights and statistics of ``seed``)."""
    cfg = {
        "algo": "ppo",
        "mode": "replace",
        "learner": LEARNER,
        "env": {"action_repeat": 1},
        "normalize": {"obs": True, "reward": False, "clip_obs": 5.0},
        "hyper": {"policy_kwargs": {"net_arch": [16]}},
    }
    return write_model_folder(folder, env, cfg, seed=seed, stats_seed=seed)


def _write(folder: Path, spec) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ENSEMBLE_NAME).write_text(spec if isinstance(spec, str) else yaml.safe_dump(spec))
    return folder


@pytest.fixture(scope="module")
def env():
    e = hetswarm_marl.parallel_env(scenario="dynamic")
    yield e
    e.close()


@pytest.fixture(scope="module")
def ensemble(tmp_path_factory, env) -> Path:
    root = tmp_path_factory.mktemp("ensemble") / "team"
    for k, seed in enumerate((1, 2, 3)):
        _member(root / f"member-{k + 1}", env, seed)
    spec = {"learner": LEARNER, "combine": "mean", "members": ["member-1", "member-2", "member-3"]}
    return _write(root, spec)


def _observations(env, n: int) -> list[np.ndarray]:
    obs, _ = env.reset(seed=5)
    out = [obs[LEARNER]]
    expert = {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.agents}
    for _ in range(n - 1):
        expert[LEARNER] = np.float32([0.6, -0.3, 0.1])
        obs, *_ = env.step(expert)
        out.append(obs[LEARNER])
    return out


def test_ensemble_acts_as_the_mean_of_its_members(ensemble, env):
    policy = load_policy(ensemble, env, LEARNER)
    members = [load_policy(ensemble / f"member-{k}", env, LEARNER) for k in (1, 2, 3)]
    assert isinstance(policy, EnsemblePolicy) and len(policy.members) == 3
    for obs in _observations(env, 5):
        got, _ = policy.predict(obs)
        each = np.stack([m.predict(obs)[0] for m in members])
        assert got.dtype == np.float32 and got.shape == (3,)
        np.testing.assert_allclose(got, each.mean(axis=0), atol=1e-6)
        assert np.ptp(each, axis=0).max() > 1e-3  # the members disagree


@pytest.mark.parametrize("combine", ["medoid", "median"])
def test_a_medoid_or_median_ensemble_combines_its_members_so(ensemble, env, tmp_path, combine):
    folder = tmp_path / combine
    shutil.copytree(ensemble, folder)
    spec = {"learner": LEARNER, "combine": combine, "members": ["member-1", "member-2", "member-3"]}
    policy = load_policy(_write(folder, spec), env, LEARNER)
    members = [load_policy(folder / f"member-{k}", env, LEARNER) for k in (1, 2, 3)]
    for obs in _observations(env, 5):
        got, _ = policy.predict(obs)
        each = [m.predict(obs)[0].astype(np.float64) for m in members]
        if combine == "median":
            np.testing.assert_allclose(got, np.median(each, axis=0), atol=1e-6)
            continue
        spread = [sum(float(np.linalg.norm(a - b)) for b in each) for a in each]
        np.testing.assert_array_equal(got, each[spread.index(min(spread))].astype(np.float32))


def test_a_medoid_never_averages_two_dodges_into_going_straight():
    left, right, near_left = [0.8, 0.0, 0.0], [-0.8, 0.0, 0.0], [0.7, 0.1, 0.0]
    acts = np.array([left, right, near_left], np.float32)
    np.testing.assert_allclose(combine_actions(acts, "medoid"), near_left, atol=1e-7)
    assert abs(combine_actions(acts, "mean")[0]) < 0.3  # the mean nearly cancels the dodge
    np.testing.assert_allclose(combine_actions(acts, "median"), [0.7, 0.0, 0.0], atol=1e-7)
    with pytest.raises(ValueError, match="combine"):
        EnsemblePolicy([object()], combine="vote")


def test_one_member_ensemble_is_that_member(ensemble, env, tmp_path):
    solo = tmp_path / "solo"
    shutil.copytree(ensemble / "member-2", solo / "only")
    _write(solo, {"learner": LEARNER, "members": ["only"]})
    policy, member = load_policy(solo, env, LEARNER), load_policy(solo / "only", env, LEARNER)
    for obs in _observations(env, 3):
        np.testing.assert_array_equal(policy.predict(obs)[0], member.predict(obs)[0])


BAD = {
    "not a mapping": ("- member-1\n", "expected a mapping"),
    "unknown key": ({"learner": LEARNER, "members": ["member-1"], "weights": [1]}, "weights"),
    "bad combine": ({"learner": LEARNER, "members": ["member-1"], "combine": "vote"}, "combine"),
    "no learner": ({"members": ["member-1"]}, "learner"),
    "empty members": ({"learner": LEARNER, "members": []}, "members"),
    "members not a list": ({"learner": LEARNER, "members": "member-1"}, "members"),
    "outside the folder": ({"learner": LEARNER, "members": ["../elsewhere"]}, "outside"),
    "absolute path": ({"learner": LEARNER, "members": ["/etc"]}, "relative"),
    "itself": ({"learner": LEARNER, "members": ["."]}, "outside"),
    "missing member": ({"learner": LEARNER, "members": ["member-9"]}, "not a folder"),
    "listed twice": ({"learner": LEARNER, "members": ["member-1", "./member-1"]}, "twice"),
    "too many": ({"learner": LEARNER, "members": ["member-1"] * 17}, "1 to 16"),
    "bad yaml": ("learner: [drone_0\n", "not valid YAML"),
    "a 40 kB name": ({"learner": LEARNER, "members": ["m" * 40_000]}, "cannot be read"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_ensemble_files_are_refused_by_field(ensemble, env, tmp_path, case):
    spec, words = BAD[case]
    folder = tmp_path / "bad"
    shutil.copytree(ensemble / "member-1", folder / "member-1")
    (tmp_path / "elsewhere").mkdir()
    _write(folder, spec)
    with pytest.raises(ValueError, match=words) as err:
        load_policy(folder, env, LEARNER)
    assert ENSEMBLE_NAME in str(err.value)
    assert len(str(err.value)) < 1000  # the file's values are quoted cut short


def test_nested_ensemble_and_wrong_agent_are_refused(ensemble, env, tmp_path):
    outer = tmp_path / "outer"
    shutil.copytree(ensemble, outer / "inner")
    _write(outer, {"learner": LEARNER, "members": ["inner"]})
    with pytest.raises(ValueError, match="itself an ensemble"):
        read_ensemble(outer)
    with pytest.raises(ValueError, match="is for 'drone_0', not 'rover_0'"):
        load_policy(ensemble, env, "rover_0")


def test_a_member_symlinked_out_of_the_folder_is_refused(ensemble, env, tmp_path):
    folder = tmp_path / "linked"
    folder.mkdir()
    (folder / "member-1").symlink_to(ensemble / "member-1", target_is_directory=True)
    _write(folder, {"learner": LEARNER, "members": ["member-1"]})
    with pytest.raises(ValueError, match="outside the ensemble folder"):
        load_policy(folder, env, LEARNER)


def test_eval_runs_an_ensemble_folder(ensemble, tmp_path):
    out = tmp_path / "eval"
    cmd = [sys.executable, "-m", "eval", "--suite", "smoke", "--episodes", "1", "--workers", "1"]
    cmd += ["--policy", f"{LEARNER}={ensemble}", "--out", str(out), "--no-progress"]
    cmd += ["--no-figures"]
    subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, timeout=300)
    rows = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(rows) == 1 and rows[0]["steps"] > 0


def test_train_compare_takes_an_ensemble_folder_for_its_learner(ensemble):
    from train.compare import assignment_of

    assert assignment_of(str(ensemble)) == {LEARNER: str(ensemble), "rover_0": "expert"}


ALIAS_BOMB = (
    "["
    + ", ".join(
        [f"&a0 [{', '.join(['x'] * 10)}]"]
        + [f"&a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    )
    + "]"
)
"""A flow list whose last entry expands to 10**9 strings."""


def test_an_alias_bomb_in_ensemble_yaml_fails_fast(env, tmp_path):
    """Without the alias limit, the error message's repr of ``learner`` never finished."""
    folder = _write(tmp_path / "bomb", f"learner: {ALIAS_BOMB}\nmembers: [member-1]\n")
    with pytest.raises(ValueError, match="ensemble.yaml.*aliases") as info:
        load_policy(folder, env, LEARNER)
    assert len(str(info.value)) < 1000


def test_members_acting_in_different_shapes_are_named():
    """np.stack's 'all input arrays must have the same shape' named no member."""
    from agents.base import ZeroPolicy

    ensemble = EnsemblePolicy([ZeroPolicy(3), ZeroPolicy(2)])
    with pytest.raises(ValueError, match=r"member 0: \(3,\), member 1: \(2,\)"):
        ensemble.predict(np.zeros(5, np.float32))
