"""A downloaded dataset is untrusted input: ``train.imitate`` (``agents.imitation.data``) runs
nothing from it and refuses a malformed one with an error naming the dataset and the field,
before any model folder is written."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec

import agents.imitation.data
import train.imitate
from agents.imitation.data import load_demonstrations, open_dataset
from train.collect import main as collect_main
from train.imitate import main as imitate_main

DATASET = "test/rover-tiny-v0"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """The data folder of one 1 s rover episode (48 steps) written by train.collect."""
    root = tmp_path_factory.mktemp("tiny")
    argv = ["--learner", "rover_0", "--suite", "smoke", "--episodes", "1", "--time-limit", "1"]
    assert collect_main(argv + ["--dataset-id", DATASET, "--out", str(root)]) == 0
    return root / DATASET / "data"


def hostile(
    tiny: Path,
    tmp_path: Path,
    meta: Callable[[dict], None] | None = None,
    h5: Callable[[h5py.File], None] | None = None,
) -> Path:
    """A datasets root holding a copy of ``tiny`` as ``DATASET``, its ``metadata.json``
    edited by ``meta`` and its episode file by ``h5``."""
    root = tmp_path / "downloaded"
    data = root / DATASET / "data"
    shutil.copytree(tiny, data)
    if meta is not None:
        path = data / "metadata.json"
        raw = json.loads(path.read_text())
        meta(raw)
        path.write_text(json.dumps(raw))
    if h5 is not None:
        with h5py.File(data / "main_data.hdf5", "r+") as file:
            h5(file)
    return root


def imitate(root: Path, out: Path, *extra: str) -> int:
    argv = ["--dataset", DATASET, "--data-root", str(root), "--out", str(out)]
    return imitate_main(argv + ["--epochs", "1", "--rounds", "0", *extra])


def refused(root: Path, tmp_path: Path, capsys, *extra: str) -> str:
    """train.imitate's error on ``root``'s dataset (exit 2, no model folder written)."""
    out = tmp_path / "clone"
    assert imitate(root, out, *extra) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "error: " in err and "Traceback" not in err
    return err


def _code_spec(marker: Path) -> str:
    args = {"args": ["touch", str(marker)]}
    return EnvSpec(id="Pwn-v0", entry_point="subprocess:run", kwargs=args).to_json()


@pytest.mark.parametrize("drop_space", ["observation_space", "action_space", None])
@pytest.mark.parametrize("key", ["env_spec", "eval_env_spec"])
def test_an_env_spec_in_a_dataset_is_never_run(tiny, tmp_path, capsys, drop_space, key):
    """Minari makes a missing space by ``gym.make``-ing the file's env spec, which imports and
    calls its entry point: the dataset is refused before that, naming metadata.json."""
    marker = tmp_path / "PWNED"

    def edit(meta: dict) -> None:
        meta.pop(drop_space, None)
        meta[key] = _code_spec(marker)

    root = hostile(tiny, tmp_path, meta=edit)
    with pytest.raises(ValueError, match=rf"metadata\.json: {key} is set"):
        open_dataset(DATASET, root)
    err = refused(root, tmp_path, capsys)
    assert "metadata.json" in err and DATASET in err
    assert not marker.exists()


@pytest.mark.parametrize(
    "space,message",
    [
        (None, "observation_space is missing"),
        (
            {"type": "Discrete", "dtype": "int64", "start": 0, "n": 3},
            "observation_space must be a serialized Box",
        ),
        (
            {"type": "Box", "dtype": "uint8", "shape": [86], "low": [0] * 86, "high": [255] * 86},
            "observation_space dtype must be float32",
        ),
        (
            {"type": "Box", "dtype": "float32", "shape": [10**9], "low": 0.0, "high": 1.0},
            "observation_space must be 1-D with 1 to 4096 values",
        ),
        (
            {"type": "Box", "dtype": "float32", "shape": [2], "low": [0, 0], "high": [1, "x"]},
            "observation_space low/high must be 2 numbers",
        ),
    ],
)
def test_only_a_float_box_observation_space_is_read(tiny, tmp_path, space, message):
    def edit(meta: dict) -> None:
        meta.pop("observation_space")
        if space is not None:
            meta["observation_space"] = json.dumps(space)

    root = hostile(tiny, tmp_path, meta=edit)
    with pytest.raises(ValueError, match=rf"{DATASET}.*metadata\.json: {message}"):
        load_demonstrations(DATASET, root, history=1)


def test_an_oversized_metadata_file_is_refused_unparsed(tiny, tmp_path):
    root = hostile(tiny, tmp_path, meta=lambda m: m.update(padding="x" * (2 << 20)))
    with pytest.raises(ValueError, match=r"metadata\.json is larger than"):
        open_dataset(DATASET, root)


def _set_info(**values) -> Callable[[dict], None]:
    return lambda meta: meta["hetswarm"].update(values)


def _drop_info(key: str) -> Callable[[dict], None]:
    return lambda meta: meta["hetswarm"].pop(key)


def _replace(key: str, values: Callable[[np.ndarray], np.ndarray]) -> Callable[[h5py.File], None]:
    def edit(file: h5py.File) -> None:
        old = file[f"episode_0/{key}"][()]
        del file[f"episode_0/{key}"]
        file[f"episode_0/{key}"] = values(old)

    return edit


def _inflate(key: str) -> Callable[[h5py.File], None]:
    """``key`` of episode 0 as a ~4 GB array that takes no room on disk (unwritten chunks)."""

    def edit(file: h5py.File) -> None:
        rows = file[f"episode_0/{key}"].shape[0]
        del file[f"episode_0/{key}"]
        shape, chunks = (rows, 10**7), (1, 1 << 16)
        file.create_dataset(f"episode_0/{key}", shape, "f8", chunks=chunks, compression="gzip")

    return edit


def _poison(row: int, value: float) -> Callable[[np.ndarray], np.ndarray]:
    def edit(values: np.ndarray) -> np.ndarray:
        values = values.copy()
        values[row, 1] = value
        return values

    return edit


@pytest.mark.parametrize(
    "meta,h5,field",
    [
        (_drop_info("learner"), None, "hetswarm.learner"),
        (_drop_info("suite"), None, "hetswarm.suite"),
        (_set_info(suite="../../etc"), None, "hetswarm.suite"),
        (_set_info(learner="ship_0"), None, "hetswarm.learner"),
        (_set_info(history="2"), None, "hetswarm.history"),
        (_set_info(history_stride=[2]), None, "hetswarm.history_stride"),
        (_set_info(time_limit_s=-5), None, "hetswarm.time_limit_s"),
        (_set_info(learner="drone_0"), None, "observation_space has shape (86,)"),
        (lambda m: m.update(total_episodes=10**9), None, "total_episodes"),
        (lambda m: m.update(total_episodes=2), None, "total_episodes"),
        (lambda m: m.update(total_steps=10**6), None, "total_steps"),
        (None, _replace("observations", lambda o: o[:, :50]), "episode_0/observations"),
        (None, _replace("observations", lambda o: o[:1]), "episode_0/observations"),
        (None, _replace("observations", lambda o: o.astype("S8")), "episode_0/observations"),
        (None, _replace("actions", lambda a: np.c_[a, a[:, :1]]), "episode_0/actions"),
        (None, _replace("observations", _poison(7, np.inf)), "observations row 7 is not finite"),
        (None, _replace("actions", _poison(5, np.nan)), "actions row 5 is not finite"),
        (None, _replace("rewards", lambda r: r[:3]), "episode_0/rewards"),
        (None, _inflate("infos/t"), "episode_0 holds"),
    ],
)
def test_a_malformed_dataset_is_named_with_its_field(tiny, tmp_path, capsys, meta, h5, field):
    root = hostile(tiny, tmp_path, meta=meta, h5=h5)
    err = refused(root, tmp_path, capsys)
    assert DATASET in err and field in err


def test_an_episode_stored_outside_the_file_is_refused(tiny, tmp_path, capsys):
    """An external link (data another file holds, anywhere on disk) is not followed."""
    elsewhere = tmp_path / "elsewhere.hdf5"
    shutil.copy(tiny / "main_data.hdf5", elsewhere)

    def link(file: h5py.File) -> None:
        del file["episode_0"]
        file["episode_0"] = h5py.ExternalLink(str(elsewhere), "episode_0")

    root = hostile(tiny, tmp_path, h5=link)
    err = refused(root, tmp_path, capsys)
    assert "main_data.hdf5:/episode_0 is a link (ExternalLink), not data in the file" in err


def test_a_history_whose_stack_exceeds_the_memory_limit_is_refused(tiny, tmp_path, monkeypatch):
    """The stacked observations' size is estimated before they are built: the dataset's
    ``history`` of 4096 needs 48 x 4096 x 86 x 4 bytes (64 MiB; the limit lowered to 32 MiB
    here stands for 2 GiB of a larger dataset), refused naming the history."""
    monkeypatch.setattr(agents.imitation.data, "MAX_DEMO_BYTES", 32 << 20)
    root = hostile(tiny, tmp_path, meta=_set_info(history=4096))
    with pytest.raises(ValueError, match=rf"{DATASET}.*history 4096.*above the 0.0312 GiB limit"):
        load_demonstrations(DATASET, root, history=4096)
    demos, _ = load_demonstrations(DATASET, root, history=4)
    assert demos.observations.shape == (48, 4 * 86)


def test_running_out_of_memory_is_a_clear_error(tiny, tmp_path, capsys, monkeypatch):
    def too_big(*args, **kwargs):
        raise MemoryError("Unable to allocate 4.00 GiB for an array")

    monkeypatch.setattr(train.imitate, "load_demonstrations", too_big)
    root = hostile(tiny, tmp_path)
    assert "out of memory" in refused(root, tmp_path, capsys)


@pytest.mark.parametrize(
    "flags,message",
    [
        (["--net-arch", "100000000"], "--net-arch"),
        (["--net-arch", ",".join(["8"] * 17)], "--net-arch"),
        (["--lr", "1e308"], "--lr"),
        (["--lr", "inf"], "--lr"),
        (["--lr", "nan"], "--lr"),
        (["--lr", "0"], "--lr"),
    ],
)
def test_oversized_networks_and_learning_rates_are_refused(tiny, tmp_path, capsys, flags, message):
    root = hostile(tiny, tmp_path)
    assert message in refused(root, tmp_path, capsys, *flags)


def test_the_untouched_copy_trains(tiny, tmp_path):
    root = hostile(tiny, tmp_path)
    assert imitate(root, tmp_path / "clone", "--net-arch", "16") == 0
    assert (tmp_path / "clone" / "model.zip").is_file()
