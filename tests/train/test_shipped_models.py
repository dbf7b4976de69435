"""Every model shipped under ``models/`` loads as a Policy, without unpickling anything, and acts
as SB3's own loader of the original files does, with the threat gate open and closed.

The reference (``tests/data/shipped_models.npz``, written by ``python tools/convert_models.py
--reference tests/data/shipped_models.npz``) holds, per model, observations recorded along
expert-team failure episodes (four where no fast obstacle is within 4 m, the widest model
gate, eight while one is within the default gate's 2 m), the expert's action at each, and what
SB3's ``load`` + ``VecNormalize.load`` of the original pickles make of them.
"""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import cloudpickle
import numpy as np
import pytest

import hetswarm_marl
from agents.residual import ResidualPolicy
from agents.sb3 import load_policy, read_config

ROOT = Path(__file__).parents[2]
MODELS = sorted(c.parent for c in (ROOT / "models").rglob("config.yaml"))
"""Every model folder, nested ones too (``models/team-residual/drone_0``)."""
IDS = [".".join(p.relative_to(ROOT / "models").parts) for p in MODELS]
REFERENCE = ROOT / "tests" / "data" / "shipped_models.npz"
ENSEMBLES = sorted(e.parent for e in (ROOT / "models").rglob("ensemble.yaml"))
"""Ensemble folders (``agents.ensemble``): their members are in ``MODELS``."""


def key(path: Path) -> str:
    """The model's name in the reference (``tools/convert_models.py``'s ``model_key``)."""
    return ".".join(path.relative_to(ROOT / "models").parts)


def test_models_are_shipped():
    assert MODELS, "models/ holds no model directory"
    names = set(IDS)
    assert {
        "team-residual.drone_0",
        "team-residual.rover_0",
        "replace-rover",
        "distill-drone",
    } <= names
    assert ROOT / "models" / "replace-drone" in ENSEMBLES
    assert {f"replace-drone.member-{i}" for i in (1, 2, 3)} <= names


@pytest.mark.parametrize("folder", ENSEMBLES, ids=[p.name for p in ENSEMBLES])
def test_shipped_ensemble_acts_as_the_mean_of_its_members(folder):
    from agents.ensemble import read_ensemble

    spec = read_ensemble(folder)
    refs = [reference(key(m)) for m in spec.members]
    env = hetswarm_marl.parallel_env(scenario="failure")
    ensemble = load_policy(folder, env, spec.learner)
    env.close()
    got = []
    for raw in refs[0]["raw_obs"]:
        ensemble.reset()
        got.append(ensemble.predict(raw)[0])
    expected = np.clip(np.mean([r["action"] for r in refs], axis=0), -1, 1)
    np.testing.assert_allclose(np.stack(got), expected, rtol=0, atol=1e-6)
    spread = np.ptp([r["action"] for r in refs], axis=0).max()
    assert spread > 1e-3, "the members act alike: the ensemble adds nothing"


def reference(name: str) -> dict[str, np.ndarray]:
    with np.load(REFERENCE, allow_pickle=False) as z:
        ref = {k.split("__", 1)[1]: z[k] for k in z.files if k.startswith(f"{name}__")}
    assert ref, f"{REFERENCE.name} has no reference for {name}; see the module docstring"
    return ref


def load(path: Path):
    agent = read_config(path / "config.yaml")["learner"]
    env = hetswarm_marl.parallel_env(scenario="failure")
    policy = load_policy(path, env, agent)
    env.close()
    return policy


class RecordedAction:
    """A base policy that returns the expert's recorded action (the expert may evolve)."""

    def __init__(self, action: np.ndarray):
        self.action = np.asarray(action, np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action.copy(), state

    def reset(self) -> None:
        return None


@pytest.mark.parametrize("path", MODELS, ids=IDS)
def test_shipped_model_loads_and_acts(path):
    documented = path / "README.md"
    if not documented.is_file():  # a part of a team model: the team's README documents it
        documented = path.parent / "README.md"
    assert documented.is_file(), "each model documents the command that made it"
    agent = read_config(path / "config.yaml")["learner"]
    env = hetswarm_marl.parallel_env(scenario="failure")
    policy = load_policy(path, env, agent)
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        action, _ = policy.predict(obs[agent])
        assert env.action_space(agent).contains(action) and np.all(np.isfinite(action))
        obs, *_ = env.step(
            {
                a: np.zeros(env.action_space(a).shape, np.float32) if a != agent else action
                for a in env.agents
            }
        )
        if not env.agents:
            break
    env.close()


@pytest.mark.parametrize("path", MODELS, ids=IDS)
def test_shipped_model_loads_without_unpickling(path, monkeypatch):
    class Unpickled(Exception):
        pass

    def refuse(*args, **kwargs):
        raise Unpickled("the loader unpickled a file")

    for module, name in ((pickle, "load"), (pickle, "loads"), (cloudpickle, "loads")):
        monkeypatch.setattr(module, name, refuse)
    policy = load(path)
    obs = reference(key(path))["raw_obs"][0]
    assert np.all(np.isfinite(policy.predict(obs)[0]))


@pytest.mark.parametrize("path", MODELS, ids=IDS)
def test_shipped_network_acts_as_sb3s_own_loader(path):
    ref = reference(key(path))
    policy = load(path)
    net = policy.residual if isinstance(policy, ResidualPolicy) else policy
    got = np.stack([net.decide(obs) for obs in ref["learner_obs"]])
    np.testing.assert_allclose(got, ref["net_action"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("path", MODELS, ids=IDS)
def test_shipped_policy_acts_as_recorded_with_the_gate_open_and_closed(path):
    ref = reference(key(path))
    is_open = ref["gate_open"]
    assert is_open.sum() >= 4 and (~is_open).sum() >= 2, "the reference must cover both"
    policy = load(path)
    residual = isinstance(policy, ResidualPolicy)
    got = []
    for raw, base in zip(ref["raw_obs"], ref["base_action"], strict=True):
        if residual:
            policy.base = RecordedAction(base)
        policy.reset()
        got.append(policy.predict(raw)[0])
    got = np.stack(got)
    np.testing.assert_allclose(got, ref["action"], rtol=0, atol=1e-6)
    if residual and policy.gate is not None:
        assert [policy.gate(o) for o in ref["raw_obs"]] == list(is_open)
        correction = np.abs(got - ref["base_action"]).max(axis=1)
        # a residual distilled from a teacher that rarely corrects acts little where it
        # would not, but never exactly nothing; a closed gate gives exactly the expert
        assert np.all(correction[is_open] > 1e-4), "the residual must act while the gate is open"
        assert np.all(correction[~is_open] == 0), "a closed gate leaves the expert's action"


@pytest.mark.parametrize("path", MODELS, ids=IDS)
def test_shipped_model_without_its_statistics_is_refused(path, tmp_path):
    folder = tmp_path / path.name
    shutil.copytree(path, folder)
    for stats in folder.glob("vecnormalize.*"):
        stats.unlink()
    if not read_config(folder / "config.yaml")["normalize"]["obs"]:
        # trained on raw observations (train.distill): it needs no statistics and has none
        assert not list(path.glob("vecnormalize.*"))
        assert np.all(np.isfinite(load(folder).predict(reference(key(path))["raw_obs"][0])[0]))
        return
    with pytest.raises(ValueError, match=f"{path.name}: config.yaml says observations are norm"):
        load(folder)
