"""RLlib example: multi-agent PPO, one module per agent, on a local Ray instance and on a cluster.

RLlib pins gymnasium==1.2.2, so the example runs in ``.venvs/rllib`` (made by
``examples/install_extras.sh rllib``); skipped when neither that venv nor RLlib is there.
"""

from __future__ import annotations

import pytest
import rllib_ppo  # argparse, json and time only at import: no Ray needed for parse_args

CLUSTER_RUN = """
import sys
from ray.cluster_utils import Cluster
import rllib_ppo

cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 2, "include_dashboard": False})
try:
    rllib_ppo.main(["--address", cluster.address] + sys.argv[1:])
finally:
    cluster.shutdown()
"""


@pytest.fixture(scope="module")
def python(interpreter_with):
    return interpreter_with("ray.rllib", "rllib")


def _check(stats: dict, agents=("drone_0", "rover_0")) -> None:
    assert stats["iteration"] == 1
    assert stats["env_steps"] >= 256
    assert stats["modules_trained"] == sorted(agents)
    for a in agents:
        assert stats[f"{a}_total_loss"] is not None


@pytest.mark.timeout(240)
def test_local_ray_one_module_per_agent(python, run_python, last_json):
    proc = run_python(
        python, ["rllib_ppo.py", "--iterations", "1", "--train-batch", "256"], timeout=200
    )
    _check(last_json(proc.stdout))


@pytest.mark.timeout(240)
def test_existing_cluster_with_an_env_runner(python, run_python, last_json):
    """``--address`` joins a running cluster (here a one-node one made by ray.cluster_utils);
    two rovers share the ``rover`` module."""
    proc = run_python(
        python,
        [
            "-c",
            CLUSTER_RUN,
            "--num-env-runners",
            "1",
            "--train-batch",
            "256",
            "--n-rovers",
            "2",
            "--modules",
            "per-type",
        ],
        timeout=200,
    )
    _check(last_json(proc.stdout), agents=("drone", "rover"))


@pytest.mark.parametrize("kind", ["file", "non-empty directory"])
def test_existing_checkpoint_path_is_refused_before_training(kind, tmp_path, capsys):
    """``--checkpoint`` never writes into an existing file or a non-empty folder: refused by
    parse_args, before Ray starts, and the old contents stay."""
    if kind == "file":
        target = tmp_path / "ckpt"
        target.write_text("keep")
        keep = target
    else:
        target = tmp_path / "ckpt"
        target.mkdir()
        keep = target / "old.txt"
        keep.write_text("keep")
    with pytest.raises(SystemExit) as exc:
        rllib_ppo.parse_args(["--checkpoint", str(target)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--checkpoint" in err and "nothing was overwritten" in err
    assert keep.read_text() == "keep"


def test_new_or_empty_checkpoint_path_is_accepted(tmp_path):
    assert rllib_ppo.parse_args(["--checkpoint", str(tmp_path / "new")]).checkpoint
    empty = tmp_path / "empty"
    empty.mkdir()
    assert rllib_ppo.parse_args(["--checkpoint", str(empty)]).checkpoint == str(empty)
