"""TorchRL example: PettingZooWrapper specs with heterogeneous groups, a tiny MAPPO run."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("torchrl")
pytest.importorskip("tensordict")

import torch  # noqa: E402
import torchrl_mappo  # noqa: E402
from torchrl.envs.libs.pettingzoo import PettingZooWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import hetswarm_marl  # noqa: E402
from hetswarm_marl.scenarios import family_config  # noqa: E402


@pytest.mark.parametrize("mode", ["velocity", "low_level"])
def test_raw_env_passes_check_env_specs_without_an_adapter(mode):
    """The env itself, no wrapper of ours: its infos are numbers with fixed keys (strings and
    None once gave "Could not infer dtype of NoneType")."""
    raw = hetswarm_marl.parallel_env(
        scenario=family_config("dynamic", time_limit_s=0.5), action_mode=mode, n_rovers=2
    )
    env = PettingZooWrapper(env=raw, return_state=True, seed=0)
    check_env_specs(env)
    for group in ("drone", "rover"):
        assert set(env.observation_spec[group, "info"].keys()) == set(hetswarm_marl.INFO_KEYS)
    td = env.rollout(40, break_when_any_done=False)  # 24 steps per episode: crosses a reset
    info = td["next", "rover", "info"]
    for key in hetswarm_marl.INFO_KEYS:
        assert torch.isfinite(info[key]).all(), key
    assert set(td["next", "drone", "info", "link_valid"].unique().tolist()) == {0.0}
    assert set(info["link_valid"].unique().tolist()) == {1.0}
    done = td["next", "done"].squeeze(-1)
    codes = info["termination_reason"][done].flatten()  # 0-d float32 tensors
    reasons = {hetswarm_marl.termination_reason_name(c) for c in codes}
    assert reasons and None not in reasons  # every finished episode says why it ended
    env.close()


@pytest.mark.parametrize(("n_drones", "n_rovers"), [(1, 1), (2, 3)])
def test_check_env_specs_with_heterogeneous_groups(n_drones, n_rovers):
    env = torchrl_mappo.make_env(time_limit_s=0.5, n_drones=n_drones, n_rovers=n_rovers)
    assert env.group_map == {
        "drone": [f"drone_{i}" for i in range(n_drones)],
        "rover": [f"rover_{i}" for i in range(n_rovers)],
    }
    check_env_specs(env)
    assert env.observation_spec["drone", "observation"].shape[0] == n_drones
    assert env.full_action_spec["drone", "action"].shape == (n_drones, 3)
    assert env.full_action_spec["rover", "action"].shape == (n_rovers, 2)
    n_state = env.observation_spec["state"].shape[-1]
    assert n_state == n_drones * env.observation_spec["drone", "observation"].shape[-1] + (
        n_rovers * env.observation_spec["rover", "observation"].shape[-1]
    )
    # 0.5 s = 24 steps: a 40-step rollout crosses a reset
    td = env.rollout(40, break_when_any_done=False)
    assert td["next", "done"].any()
    assert td["next", "rover", "info", "termination_reason"].max() > 0
    env.close()


@pytest.mark.parametrize("ippo", [False, True])
def test_tiny_mappo_collects_and_updates(ippo):
    args = ["--frames", "256", "--frames-per-batch", "128", "--minibatch", "64"]
    stats = torchrl_mappo.main(args + (["--ippo"] if ippo else []))
    assert stats["frames"] == 256
    assert stats["updates"] == 2 * 2 * 2 * 2  # batches x groups x epochs x minibatches
    for g in ("drone", "rover"):
        assert math.isfinite(stats[f"{g}_loss"])
