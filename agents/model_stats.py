"""Observation statistics of a trained model on disk: ``vecnormalize.npz``, pickle-free.

``save_stats`` writes a ``VecNormalize``'s statistics as plain arrays; ``read_stats`` reads
them back as ``ObsStats`` (what a deployed policy applies). A model folder may be downloaded, so
the file is untrusted: no entry may unpack to more than ``MAX_STATS_ENTRY_BYTES`` (checked from
the zip's directory), no object arrays, and every field must be present and of its kind
(``_obs_stats``); a bad one is a ValueError naming the file and the field.
"""

from __future__ import annotations

import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

MAX_STATS_ENTRY_BYTES = 16 << 20
"""An observation-statistics array is a few kB; a ``vecnormalize.npz`` entry that unpacks to
more (a zip bomb in a downloaded model) is refused before it is decompressed."""
STATS_FORMAT = 1


@dataclass(frozen=True, eq=False)
class ObsStats:
    """Observation normalisation of a trained model, as ``VecNormalize`` applies it."""

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float
    epsilon: float
    norm_obs: bool
    count: float | None = None
    """How many observations the statistics are of (``obs_count``; None: not recorded)."""

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return obs
        scaled = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)


def save_stats(vecnormalize: Any, path: Path) -> None:
    """Write a ``VecNormalize``'s statistics to ``path`` (.npz of plain arrays), atomically."""
    obs_rms, ret_rms = vecnormalize.obs_rms, vecnormalize.ret_rms
    if isinstance(obs_rms, dict):
        raise ValueError("dict observation spaces are not supported by save_stats")
    arrays = {
        "format": np.int64(STATS_FORMAT),
        "norm_obs": np.bool_(vecnormalize.norm_obs),
        "obs_mean": np.asarray(obs_rms.mean, np.float64),
        "obs_var": np.asarray(obs_rms.var, np.float64),
        "obs_count": np.float64(obs_rms.count),
        "clip_obs": np.float64(vecnormalize.clip_obs),
        "epsilon": np.float64(vecnormalize.epsilon),
        "norm_reward": np.bool_(vecnormalize.norm_reward),
        "clip_reward": np.float64(vecnormalize.clip_reward),
        "gamma": np.float64(vecnormalize.gamma),
        "ret_mean": np.asarray(ret_rms.mean, np.float64),
        "ret_var": np.asarray(ret_rms.var, np.float64),
        "ret_count": np.float64(ret_rms.count),
    }
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as f:
        np.savez(f, **arrays)
    tmp.replace(path)


MAX_ZIP_DIRECTORY_BYTES = 1 << 16
"""The largest central directory of a model's zip (``model.zip``, ``vecnormalize.npz``): a
few hundred bytes for their handful of entries. ``zipfile`` reads the whole directory into
one ``ZipInfo`` per entry before any check can run (a 26 MB zip of empty entries took 160 MB
and 3 s), so its size is read from the end record first."""
_EOCD = b"PK\x05\x06"
_ZIP64_LOCATOR = b"PK\x06\x07"
_ZIP64_EOCD = b"PK\x06\x06"


def check_zip_directory(path: Path, limit: int = MAX_ZIP_DIRECTORY_BYTES) -> None:
    """ValueError unless the zip at ``path`` has an end record (zip64 too, as ``zipfile``
    finds it: the last one within the final 64 KiB) declaring a central directory of at most
    ``limit`` bytes. Reads the file's tail only."""
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        f.seek(max(0, size - (22 + 0xFFFF)))
        tail = f.read()
        at = tail.rfind(_EOCD)
        if at < 0 or len(tail) - at < 22:
            raise ValueError("not a zip file (no end of central directory record)")
        directory = int.from_bytes(tail[at + 12 : at + 16], "little")
        locator = tail[at - 20 : at] if at >= 20 else b""
        if locator[:4] == _ZIP64_LOCATOR:
            f.seek(int.from_bytes(locator[8:16], "little"))
            record = f.read(56)
            if len(record) < 56 or record[:4] != _ZIP64_EOCD:
                raise ValueError("corrupt zip64 end of central directory record")
            directory = max(directory, int.from_bytes(record[40:48], "little"))
    if directory > limit:
        raise ValueError(
            f"its zip directory is {directory} bytes, over the limit of {limit} (a model's "
            "zip has a handful of entries)"
        )


def check_entry_sizes(path: Path, limit: int) -> None:
    """ValueError if an entry of the zip (``.npz``) at ``path`` unpacks to more than ``limit``
    bytes: checked from the zip's directory before anything is decompressed."""
    check_zip_directory(path)
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            if info.file_size > limit:
                raise ValueError(f"entry {info.filename!r:.80} unpacks to {info.file_size} bytes")


STATS_FIELDS = ("norm_obs", "obs_mean", "obs_var", "obs_count", "clip_obs", "epsilon")
"""The fields of a ``vecnormalize.npz`` that a loaded policy or a warm start reads."""
MAX_CLIP_OBS = float(np.finfo(np.float32).max)
"""Normalised observations are clipped to ``clip_obs`` and then cast to float32: a larger
bound would let them overflow to inf."""


def read_stats(path: Path) -> ObsStats:
    """The observation statistics in ``path`` (written by ``save_stats``); ValueError naming
    the file and the field if the file is unreadable, holds objects, lacks a field or a
    field's value is of the wrong kind, not finite or inconsistent (``_obs_stats``)."""
    try:
        check_entry_sizes(path, MAX_STATS_ENTRY_BYTES)
        with np.load(path, allow_pickle=False) as z:
            raw = {k: z[k] for k in STATS_FIELDS if k in z.files}
    except Exception as exc:  # zipfile, OSError, object arrays (ValueError) alike
        raise ValueError(f"cannot read normalisation statistics {path}: {exc}") from exc
    try:
        return _obs_stats(raw)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def _obs_stats(raw: Mapping[str, np.ndarray]) -> ObsStats:
    """``ObsStats`` of the arrays of a statistics file; ValueError naming the field."""
    mean, var = _vector(raw, "obs_mean"), _vector(raw, "obs_var")
    if var.shape != mean.shape:
        raise ValueError(f"obs_mean {mean.shape} and obs_var {var.shape} differ in shape")
    if np.any(var < 0):
        raise ValueError("obs_var must be >= 0")
    count = _number(raw, "obs_count") if "obs_count" in raw else None
    clip, eps = _number(raw, "clip_obs", MAX_CLIP_OBS), _number(raw, "epsilon")
    return ObsStats(mean, var, clip, eps, _flag(raw, "norm_obs"), count)


def _field(raw: Mapping[str, np.ndarray], key: str) -> np.ndarray:
    if key not in raw:
        raise ValueError(f"{key} is missing")
    return raw[key]


def _kind(value: np.ndarray) -> str:
    return f"a {value.dtype} array of shape {value.shape}"


def _number(raw: Mapping[str, np.ndarray], key: str, most: float = np.inf) -> float:
    """The field ``key``: one real number in (0, ``most``]."""
    value = _field(raw, key)
    if value.ndim != 0 or value.dtype.kind not in "fiu":
        raise ValueError(f"{key} must be one number, got {_kind(value)}")
    number = float(value)
    if not (np.isfinite(number) and 0 < number <= most):
        bound = f" and <= {most:g}" if np.isfinite(most) else ""
        raise ValueError(f"{key} must be finite and > 0{bound}, got {number!r}")
    return number


def _flag(raw: Mapping[str, np.ndarray], key: str) -> bool:
    """The field ``key``: one boolean."""
    value = _field(raw, key)
    if value.ndim != 0 or value.dtype.kind != "b":
        raise ValueError(f"{key} must be one boolean, got {_kind(value)}")
    return bool(value)


def _vector(raw: Mapping[str, np.ndarray], key: str) -> np.ndarray:
    """The field ``key``: a non-empty vector of finite real numbers (as float64)."""
    value = _field(raw, key)
    if value.ndim != 1 or value.size == 0 or value.dtype.kind not in "fiu":
        raise ValueError(f"{key} must be a vector of real numbers, got {_kind(value)}")
    vector = value.astype(np.float64)
    if not np.all(np.isfinite(vector)):
        raise ValueError(f"{key} holds non-finite values")
    return vector
