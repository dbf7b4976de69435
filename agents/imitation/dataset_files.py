"""The files of a downloaded demonstrations dataset, checked before Minari reads them.

A Minari dataset (``agents.imitation.data``) is untrusted input. ``read_metadata`` reads its
``metadata.json`` as plain, size-capped JSON; ``check_metadata`` refuses it unless both spaces
are serialized 1-D float32 Boxes (``box_space``) and no env spec is set (Minari ``gym.make``-s
an env spec, importing its entry point, to recover a missing space); ``check_info`` checks the
``hetswarm`` record; ``check_episodes`` checks the episode file's structure from shapes alone
(hard-linked groups, plain numeric arrays of the spaces' widths, bounded sizes, as many
episodes and steps as the metadata says) before any array is read. Every refusal is a
ValueError naming the file and the field.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.imitation.history import check_history

INFO_KEY = "hetswarm"
"""The dataset metadata key holding ``agents.imitation.data.dataset_info``."""
DATA_FORMAT = 1
METADATA_NAME = "metadata.json"
MAIN_DATA_NAME = "main_data.hdf5"
MAX_METADATA_BYTES = 1 << 20
"""``metadata.json`` is read as plain JSON up to this size (train.collect's: a few KiB)."""
MAX_WIDTH = 4096
"""Upper bound of an observation or action vector's length."""
MAX_EPISODES = 1_000_000
MAX_EPISODE_STEPS = 100_000
MAX_EPISODE_BYTES = 1 << 30
"""Upper bound of one recorded episode's arrays (Minari reads an episode whole)."""
MAX_INFO_ARRAYS = 256
EPISODE_ARRAYS = ("observations", "actions", "rewards", "terminations", "truncations")
FORBIDDEN_SPECS = ("env_spec", "eval_env_spec")
"""Metadata naming code to import (``gym.make`` entry points): train.collect writes neither."""
_LEARNER_RE = re.compile(r"[a-z]+_\d{1,3}", re.ASCII)
_SUITE_RE = re.compile(r"[a-z0-9][a-z0-9_-]{0,63}", re.ASCII)


def read_metadata(data: Path, name: str) -> dict[str, Any]:
    """The dataset's ``data/metadata.json`` as plain JSON (at most ``MAX_METADATA_BYTES``);
    ValueError naming the dataset and the file if it is missing, too large or not a JSON
    object."""
    path = data / METADATA_NAME
    where = f"dataset {name!r}: {path}"
    if not path.is_file():
        raise ValueError(f"{where} is missing: not a Minari dataset")
    try:
        with path.open("rb") as file:
            raw = file.read(MAX_METADATA_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"{where} cannot be read ({exc.strerror})") from None
    if len(raw) > MAX_METADATA_BYTES:
        raise ValueError(f"{where} is larger than {MAX_METADATA_BYTES} bytes")
    try:
        meta = json.loads(raw)
    except (ValueError, RecursionError) as exc:
        raise ValueError(f"{where} is not valid JSON ({str(exc):.80})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{where} is not a JSON object")
    return meta


def _count(value: Any, low: int, high: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


def _bounds(values: Any, n: int) -> np.ndarray | None:
    """``values`` as ``n`` float32 bounds if it is a list of ``n`` numbers (no NaN), else None."""
    if not isinstance(values, list) or len(values) != n:
        return None
    if any(isinstance(v, bool) or not isinstance(v, int | float) for v in values):
        return None
    try:
        array = np.array(values, dtype=np.float64)
    except OverflowError:
        return None
    if np.isnan(array).any():
        return None
    with np.errstate(over="ignore"):
        return array.astype(np.float32)


def box_space(meta: dict[str, Any], key: str, where: str) -> gym.spaces.Box:
    """The 1-D float32 Box serialized (as Minari does) in ``meta[key]``; anything else (a
    missing space, which Minari would recover by ``gym.make``-ing the file's ``env_spec``;
    another space type) is a ValueError naming ``where`` and ``key``."""
    raw = meta.get(key)
    if not isinstance(raw, str):
        raise ValueError(f"{where}: {key} is missing or not a serialized space (refused)")
    try:
        spec = json.loads(raw)
    except (ValueError, RecursionError):
        spec = None
    if not isinstance(spec, dict) or spec.get("type") != "Box":
        kind = spec.get("type") if isinstance(spec, dict) else None
        raise ValueError(f"{where}: {key} must be a serialized Box, got type {kind!r:.40}")
    shape = spec.get("shape")
    if not (isinstance(shape, list) and len(shape) == 1 and _count(shape[0], 1, MAX_WIDTH)):
        raise ValueError(
            f"{where}: {key} must be 1-D with 1 to {MAX_WIDTH} values, got shape {shape!r:.40}"
        )
    if spec.get("dtype") != "float32":
        raise ValueError(f"{where}: {key} dtype must be float32, got {spec.get('dtype')!r:.40}")
    low, high = (_bounds(spec.get(b), shape[0]) for b in ("low", "high"))
    if low is None or high is None:
        raise ValueError(f"{where}: {key} low/high must be {shape[0]} numbers each")
    if np.any(low > high):
        raise ValueError(f"{where}: {key} has low above high")
    return gym.spaces.Box(low, high, dtype=np.float32)


def check_metadata(meta: dict[str, Any], where: str) -> None:
    """Refuse what train.collect does not write and what would make Minari run code: an
    ``env_spec`` (its entry point is imported by ``gym.make``), a format other than HDF5,
    counts of the wrong type."""
    for key in FORBIDDEN_SPECS:
        if meta.get(key) is not None:
            raise ValueError(
                f"{where}: {key} is set; train.collect writes none, and an env spec names code "
                "to import (refused, nothing of it was run)"
            )
    if meta.get("data_format") != "hdf5":
        raise ValueError(
            f"{where}: data_format must be 'hdf5', got {meta.get('data_format')!r:.40}"
        )
    from minari import supported_dataset_versions

    if meta.get("minari_version") not in supported_dataset_versions:
        raise ValueError(
            f"{where}: minari_version {meta.get('minari_version')!r:.40} is not one this Minari "
            "reads"
        )
    if not isinstance(meta.get("dataset_id"), str):
        raise ValueError(f"{where}: dataset_id must be a string")
    if not _count(meta.get("total_episodes"), 1, MAX_EPISODES):
        raise ValueError(
            f"{where}: total_episodes must be an integer in [1, {MAX_EPISODES}], got "
            f"{meta.get('total_episodes')!r:.40}"
        )
    if not _count(meta.get("total_steps"), 0, MAX_EPISODES * MAX_EPISODE_STEPS):
        raise ValueError(f"{where}: total_steps must be an integer >= 0")


def check_info(info: Any, where: str) -> dict[str, Any]:
    """The ``hetswarm`` metadata with its required keys present and typed; ValueError naming
    ``where`` and the field otherwise."""
    if not isinstance(info, dict) or info.get("format") != DATA_FORMAT:
        raise ValueError(
            f"{where} has no {INFO_KEY!r} metadata of format {DATA_FORMAT}: "
            "not written by python -m train.collect"
        )
    for key, pattern in (("learner", _LEARNER_RE), ("suite", _SUITE_RE)):
        value = info.get(key)
        if not isinstance(value, str) or not pattern.fullmatch(value):
            raise ValueError(f"{where}: {INFO_KEY}.{key} is missing or malformed: {value!r:.40}")
    check_history(info.get("history"), f"{where}: {INFO_KEY}.history")
    if "history_stride" in info:
        check_history(info["history_stride"], f"{where}: {INFO_KEY}.history_stride")
    limit = info.get("time_limit_s")
    if limit is not None and not (
        isinstance(limit, int | float) and not isinstance(limit, bool) and 0 < limit < math.inf
    ):
        raise ValueError(
            f"{where}: {INFO_KEY}.time_limit_s must be null or a positive number, got {limit!r:.40}"
        )
    return info


# --- untrusted episode file: structure and sizes checked before anything is read ------------


def _member(group: Any, key: str, where: str, kind: type | None = None) -> Any:
    """``group[key]`` if it is a hard link (no soft or external link) to a ``kind`` (an
    h5py ``Group`` or ``Dataset``; None: either)."""
    import h5py

    link = group.get(key, getlink=True)
    if not isinstance(link, h5py.HardLink):
        what = (
            "missing" if link is None else f"a link ({type(link).__name__}), not data in the file"
        )
        raise ValueError(f"{where}/{key} is {what} (refused)")
    member = group[key]
    if not isinstance(member, kind or (h5py.Group, h5py.Dataset)):
        raise ValueError(f"{where}/{key} is not an HDF5 {(kind or h5py.Dataset).__name__}")
    return member


def _array(array: Any, where: str, kinds: str, shape: tuple) -> int:
    """Check one stored array (plain numbers of dtype kinds ``kinds``, in the file, of
    ``shape``; a None entry: any length); its bytes."""
    if array.external or array.is_virtual:
        raise ValueError(f"{where} refers to data outside the file (refused)")
    dtype = array.dtype
    if dtype.kind not in kinds or dtype.fields is not None or dtype.subdtype is not None:
        raise ValueError(f"{where} has dtype {dtype}, expected kind {kinds!r}")
    if len(array.shape) != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        raise ValueError(f"{where} has shape {array.shape}, expected {shape}")
    return int(np.prod(array.shape, dtype=np.int64)) * dtype.itemsize


def _info_bytes(group: Any, where: str, rows: int, depth: int = 0) -> tuple[int, int]:
    """(bytes, arrays) of an episode's ``infos`` group: numbers only, ``rows`` rows each."""
    import h5py

    total, count = 0, 0
    for key in group:
        member, name = _member(group, key, where), f"{where}/{key}"
        if isinstance(member, h5py.Group):
            if depth >= 2:
                raise ValueError(f"{name} nests too deep")
            more, n = _info_bytes(member, name, rows, depth + 1)
        else:
            more, n = _array(member, name, "biuf", (rows, *member.shape[1:])), 1
        total, count = total + more, count + n
        if count > MAX_INFO_ARRAYS:
            raise ValueError(f"{where} holds more than {MAX_INFO_ARRAYS} arrays")
    return total, count


def _check_episode(group: Any, where: str, obs_n: int, act_n: int) -> int:
    """One stored episode's structure and size; its step count."""
    import h5py

    def array(key: str, kinds: str, shape: tuple) -> int:
        return _array(_member(group, key, where, h5py.Dataset), f"{where}/{key}", kinds, shape)

    obs = _member(group, "observations", where, h5py.Dataset)
    steps = obs.shape[0] - 1 if obs.ndim == 2 else -1
    if not 1 <= steps <= MAX_EPISODE_STEPS:
        raise ValueError(
            f"{where}/observations has shape {obs.shape}: expected T+1 rows of {obs_n} values "
            f"for T in [1, {MAX_EPISODE_STEPS}] steps"
        )
    size = array("observations", "f", (steps + 1, obs_n)) + array("actions", "f", (steps, act_n))
    size += sum(array(key, "biuf", (steps,)) for key in EPISODE_ARRAYS[2:])
    if "infos" in group:
        infos = _member(group, "infos", where, h5py.Group)
        size += _info_bytes(infos, f"{where}/infos", steps + 1)[0]
    if size > MAX_EPISODE_BYTES:
        raise ValueError(f"{where} holds {size} bytes, above the {MAX_EPISODE_BYTES} limit")
    return steps


def check_episodes(path: Path, name: str, meta: dict[str, Any], obs_n: int, act_n: int) -> int:
    """Check every stored episode of ``main_data.hdf5`` against the metadata (``episode_0`` ..
    ``episode_{total_episodes - 1}``, ``total_steps`` in all) and the spaces' widths, reading
    shapes only; the total step count. ValueError naming the dataset, file and field."""
    import h5py

    where = f"dataset {name!r}: {path}"
    if not path.is_file():
        raise ValueError(f"{where} is missing")
    try:
        file = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{where} is not a readable HDF5 file ({str(exc):.80})") from None
    with file:
        episodes = meta["total_episodes"]
        if len(file) != episodes:
            raise ValueError(
                f"{where} holds {len(file)} episodes but {METADATA_NAME} total_episodes is "
                f"{episodes}"
            )
        steps = sum(
            _check_episode(
                _member(file, f"episode_{i}", f"{where}:", h5py.Group),
                f"{where}:/episode_{i}",
                obs_n,
                act_n,
            )
            for i in range(episodes)
        )
    if steps != meta["total_steps"]:
        raise ValueError(
            f"{where} holds {steps} steps but {METADATA_NAME} total_steps is {meta['total_steps']}"
        )
    return steps
