"""TorchRL example: PettingZooWrapper and batched-env specs with heterogeneous groups, tiny
MAPPO runs on both."""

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


def test_batched_env_has_the_wrappers_groups_and_keys():
    """The example's default env (4 batched worlds) offers what the PettingZooWrapper path does,
    with a world axis in front."""
    single = torchrl_mappo.make_env(time_limit_s=0.5, n_drones=2, n_rovers=3)
    batched = torchrl_mappo.make_batched_env(4, time_limit_s=0.5, n_drones=2, n_rovers=3)
    check_env_specs(batched)
    assert batched.group_map == single.group_map
    for key in [("drone", "observation"), ("rover", "observation"), "state"]:
        assert batched.observation_spec[key].shape == (4, *single.observation_spec[key].shape)
    for group in ("drone", "rover"):
        want = single.full_action_spec[group, "action"].shape
        assert batched.full_action_spec[group, "action"].shape == (4, *want)
        assert set(batched.observation_spec[group, "info"].keys()) == set(
            single.observation_spec[group, "info"].keys()
        )
    td = batched.rollout(30, break_when_any_done=False)  # 24 steps per episode
    assert td["next", "done"][:, 23].all() and not td["next", "done"][:, :23].any()
    single.close()
    batched.close()


@pytest.mark.parametrize("extra", [[], ["--ippo"], ["--pettingzoo"], ["--num-envs", "2", "--ippo"]])
def test_tiny_mappo_collects_and_updates(extra):
    args = ["--frames", "256", "--frames-per-batch", "128", "--minibatch", "64"]
    stats = torchrl_mappo.main(args + extra)
    assert stats["frames"] == 256
    assert stats["updates"] == 2 * 2 * 2 * 2  # batches x groups x epochs x minibatches
    for g in ("drone", "rover"):
        assert math.isfinite(stats[f"{g}_loss"])


def test_frames_per_batch_must_split_over_the_worlds(capsys):
    """Refused by parse_args (before any env is made); one world (--pettingzoo) has no such rule."""
    with pytest.raises(SystemExit) as exc:
        torchrl_mappo.main(["--frames", "30", "--frames-per-batch", "30", "--num-envs", "4"])
    assert exc.value.code == 2
    assert "multiple of --num-envs" in capsys.readouterr().err
    assert torchrl_mappo.parse_args(["--frames-per-batch", "30", "--pettingzoo"]).num_envs == 4


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--frames", "0"),
        ("--frames-per-batch", "0"),
        ("--minibatch", "0"),
        ("--minibatch", "-4"),
        ("--epochs", "0"),
        ("--num-envs", "0"),
        ("--num-envs", "100000"),
        ("--frames-per-batch", "1e9"),
        ("--lr", "0"),
        ("--lr", "nan"),
        ("--lr", "2"),
    ],
)
def test_bad_sizes_are_refused_naming_the_flag(flag, value, capsys):
    """Sizes and counts are integers >= 1 (bounded), the learning rate finite in (0, 1]: refused
    by argparse before any work, not a ZeroDivisionError or torch error later."""
    with pytest.raises(SystemExit) as exc:
        torchrl_mappo.parse_args([flag, value])
    assert exc.value.code == 2
    assert flag in capsys.readouterr().err
