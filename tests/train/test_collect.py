"""``python -m train.collect``: expert rollouts as Minari datasets that replay in the env."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import minari
import numpy as np
import pytest
from minari.dataset.minari_dataset import parse_dataset_id

import train.collect
from agents.imitation.data import check_dataset_id, load_demonstrations
from train.collect import main, make_view
from train.envs import SuiteSampler

TIME_LIMIT = 2.0
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module", params=["rover_0", "drone_0"])
def collected(request, tmp_path_factory):
    """Two short smoke episodes of one learner: (datasets root, dataset id, learner)."""
    learner = request.param
    root = tmp_path_factory.mktemp("datasets")
    dataset_id = f"test/{learner.replace('_', '')}-smoke-v0"
    argv = ["--learner", learner, "--suite", "smoke", "--episodes", "2", "--seed", "5"]
    argv += ["--dataset-id", dataset_id, "--out", str(root), "--time-limit", str(TIME_LIMIT)]
    assert main(argv + ["--history", "3", "--history-stride", "5"]) == 0
    return root, dataset_id, learner


def _load(root, dataset_id, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return minari.load_dataset(dataset_id)


def test_dataset_loads_with_minari(collected, monkeypatch):
    root, dataset_id, learner = collected
    dataset = _load(root, dataset_id, monkeypatch)
    assert dataset.total_episodes == 2
    view, _ = make_view(learner, "smoke", TIME_LIMIT)
    assert dataset.observation_space.shape == view.observation_space.shape
    assert dataset.action_space.shape == view.action_space.shape
    view.close()
    info = dataset.storage.metadata["hetswarm"]
    assert (info["learner"], info["suite"], info["history"]) == (learner, "smoke", 3)
    assert info["history_stride"] == 5
    assert info["layouts"] == SuiteSampler.VERSION  # which training layouts the seeds replay
    for ep in dataset.iterate_episodes():
        assert len(ep.observations) == len(ep.actions) + 1 == len(ep.infos["t"])
        assert np.all(np.abs(ep.actions) <= 1.0)
    seeds = [m["seed"] for m in dataset.storage.get_episode_metadata([0, 1])]
    assert seeds == [5, 6]


def test_recorded_actions_replay_to_the_recorded_observations(collected, monkeypatch):
    """Reset a fresh view with each episode's seed, step its actions: same observations and
    rewards, and the episode ends where the recording ends."""
    root, dataset_id, learner = collected
    dataset = _load(root, dataset_id, monkeypatch)
    metas = list(dataset.storage.get_episode_metadata([1, 0]))
    view, _ = make_view(learner, "smoke", TIME_LIMIT)
    for meta in metas:  # episode 1 first: independent of what the env ran before
        ep = dataset[int(meta["id"])]
        obs, _ = view.reset(seed=meta["seed"])
        replayed, rewards, done = [obs], [], False
        for action in ep.actions:
            assert not done
            obs, reward, terminated, truncated, _ = view.step(action)
            replayed.append(obs)
            rewards.append(reward)
            done = terminated or truncated
        assert done
        np.testing.assert_array_equal(np.stack(replayed), ep.observations)
        np.testing.assert_allclose(rewards, ep.rewards, rtol=1e-6)
    view.close()


def test_loader_stacks_frames_a_stride_apart(collected):
    root, dataset_id, _ = collected
    demos, info = load_demonstrations(dataset_id, root, history=3, stride=2)
    assert info["episodes"] == 2
    dataset = minari.MinariDataset(root / dataset_id / "data")
    first = dataset[0]
    n = first.observations.shape[1]
    assert len(demos) == dataset.total_steps
    assert demos.observations.shape[1] == 3 * n
    t = 5  # frames 1, 3, 5 of episode 0, oldest first
    want = np.concatenate([first.observations[i] for i in (1, 3, 5)])
    np.testing.assert_array_equal(demos.observations[t], want)
    np.testing.assert_array_equal(demos.observations[0], np.tile(first.observations[0], 3))
    np.testing.assert_array_equal(demos.actions[: len(first.actions)], first.actions)


def test_loader_spaces_frames_by_the_action_repeat_times_the_history_stride(collected):
    root, dataset_id, _ = collected
    demos, _ = load_demonstrations(dataset_id, root, history=3, stride=2, history_stride=3)
    first = minari.MinariDataset(root / dataset_id / "data")[0]
    t = 14  # frames 2, 8, 14 (6 env steps apart); row 7: 0 (clamped), 1, 7
    want = np.concatenate([first.observations[i] for i in (2, 8, 14)])
    np.testing.assert_array_equal(demos.observations[t], want)
    want = np.concatenate([first.observations[i] for i in (0, 1, 7)])
    np.testing.assert_array_equal(demos.observations[7], want)
    with pytest.raises(ValueError, match="history_stride"):
        load_demonstrations(dataset_id, root, history=3, history_stride=0)


def test_an_existing_dataset_is_not_overwritten(collected, capsys):
    root, dataset_id, learner = collected
    before = sorted(p.stat().st_mtime_ns for p in (root / dataset_id).rglob("*") if p.is_file())
    argv = ["--learner", learner, "--suite", "smoke", "--episodes", "1"]
    assert main(argv + ["--dataset-id", dataset_id, "--out", str(root)]) == 2
    assert "already exists" in capsys.readouterr().err
    after = sorted(p.stat().st_mtime_ns for p in (root / dataset_id).rglob("*") if p.is_file())
    assert before == after


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--dataset-id", "no-namespace-v0"], "namespace/name-v<N>"),
        (["--dataset-id", "ns/name"], "namespace/name-v<N>"),
        (["--dataset-id", "hetswarm/rover-1.5-v0"], "namespace/name-v<N>"),  # Minari: no '.'
        (["--dataset-id", "t/x-v0"], "namespace/name-v<N>"),  # Minari: namespace of 2+
        (["--dataset-id", "../../escape-v0"], "namespace/name-v<N>"),
        (["--dataset-id", "/tmp/abs/x-v0"], "namespace/name-v<N>"),
        (["--dataset-id", "ns/x-v0", "--history", "0"], "--history"),
        (["--dataset-id", "ns/x-v0", "--history-stride", "0"], "--history-stride"),
        (["--dataset-id", "ns/x-v0", "--episodes", "0"], "--episodes"),
        (["--dataset-id", "ns/x-v0", "--episodes", "10000000"], "--episodes must be an integer"),
        (["--dataset-id", "ns/x-v0", "--seed", str(2**63 - 2), "--episodes", "3"], "< 2**63"),
        (["--dataset-id", "ns/x-v0", "--seed", str(10**20)], "< 2**63"),
    ],
)
def test_bad_arguments_are_refused_before_collecting(tmp_path, capsys, monkeypatch, extra, message):
    def no_episodes(*args, **kwargs):
        raise AssertionError("an episode was collected")

    monkeypatch.setattr(train.collect, "expert_episode", no_episodes)
    out = tmp_path / "d" / "a" / "b"
    argv = ["--learner", "rover_0", "--suite", "smoke", "--out", str(out)] + extra
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing under --out, nothing escaped it


@pytest.mark.parametrize(
    "dataset_id", ["hetswarm/rover-smoke-v0", "ab/cd/x_y-v12", "hetswarm/rover-pd-v4"]
)
def test_accepted_ids_are_minari_ids(dataset_id):
    assert check_dataset_id(dataset_id) == dataset_id
    assert parse_dataset_id(dataset_id)[2] == int(dataset_id.rsplit("-v", 1)[1])


@pytest.mark.parametrize("dataset_id", ["ns//x-v0", "ns/x-v0\n", "ns/x-v", "ns/x.y-v0", 7])
def test_ids_outside_minaris_grammar_are_refused(dataset_id):
    with pytest.raises(ValueError, match="namespace/name-v<N>"):
        check_dataset_id(dataset_id)


def test_a_failed_write_leaves_no_stub_and_keeps_other_datasets(collected, monkeypatch, capsys):
    """A dataset whose writing fails after the episodes ran leaves nothing under its id (a
    rerun is not refused as 'already exists'), and the datasets already there are untouched."""
    root, dataset_id, _ = collected
    before = {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}

    def disk_full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(train.collect, "dataset_record", disk_full)
    argv = ["--learner", "rover_0", "--suite", "smoke", "--episodes", "1", "--time-limit", "1"]
    argv += ["--dataset-id", "test/failed-v0", "--out", str(root)]
    assert main(argv) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert not (root / "test" / "failed-v0").exists()
    assert {p: p.read_bytes() for p in root.rglob("*") if p.is_file()} == before
    assert sorted(p.name for p in root.iterdir()) == ["test"]  # no staging folder left
    monkeypatch.undo()
    assert main(argv) == 0
    assert load_demonstrations("test/failed-v0", root, history=1)[1]["episodes"] == 1


def test_a_missing_dataset_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="no Minari dataset 'ns/none-v0'"):
        load_demonstrations("ns/none-v0", tmp_path, history=1)


def _kill_inside_staged(out):
    """A subprocess that stages a partial dataset in ``out`` and is SIGKILLed there."""
    code = (
        "import os, pathlib\n"
        "from train.collect import staged\n"
        f"with staged(pathlib.Path({str(out)!r}), 'ns/x-v0') as stage:\n"
        "    (stage / 'ns').mkdir()\n"
        "    (stage / 'ns' / 'partial.hdf5').write_text('half')\n"
        "    os.kill(os.getpid(), 9)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, timeout=60)
    assert proc.returncode == -signal.SIGKILL


def test_a_killed_collection_s_staging_folder_is_removed_by_the_next_one(tmp_path, caplog):
    """A SIGKILLed collect leaves its staging folder (nothing can run at SIGKILL); the next
    collection into the same --out removes it, and only it: a live run's staging folder, a
    look-alike without the lock file and a symlink named like one stay."""
    out = tmp_path / "datasets"
    _kill_inside_staged(out)
    (left,) = out.iterdir()
    assert left.name.startswith(train.collect.STAGING_PREFIX)
    alike = out / ".collect-mine"
    alike.mkdir()
    (alike / "notes.txt").write_text("keep")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / train.collect.STAGING_LOCK).write_text("")
    (out / ".collect-link").symlink_to(elsewhere)
    with train.collect.staged(out, "ns/live-v0") as live:
        assert train.collect.remove_stale_stages(out) == []  # the live one is held
        assert live.is_dir() and not left.exists()
        (live / "ns" / "live-v0").mkdir(parents=True)
    assert sorted(p.name for p in out.iterdir()) == [".collect-link", ".collect-mine", "ns"]
    assert (alike / "notes.txt").read_text() == "keep"
    assert (elsewhere / train.collect.STAGING_LOCK).exists()
    assert ".collect-mine" in caplog.text
