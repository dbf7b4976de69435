"""Expert demonstrations on disk: Minari datasets written by ``python -m train.collect``.

Format (one dataset = one learner agent of one suite):

- each episode's ``observations`` are the learner's **raw** per-env-step observations
  (``T + 1`` rows of the env's observation vector, reset observation first), ``actions`` the
  learner's expert's action at each of the ``T`` env steps (48 Hz, no action repeat), rewards
  the single-agent view's reward, ``infos`` the learner's numeric env infos (reset first), and
  the episode ``seed``: reset the same view with that seed and step the actions to replay it;
- the dataset metadata key ``hetswarm`` (``dataset_info``) records the learner, suite, first
  seed, time limit, reward mode, expert digest and the suggested ``history`` (and, in datasets
  written since it existed, ``history_stride``).

The raw frames are stored, not stacks: the history length and the spacing of its frames (the
learner's action repeat times its ``history_stride``, in env steps) are the loader's choice
(``load_demonstrations``), so one dataset serves every ``history`` x ``history_stride`` x
``action_repeat``.

Minari finds datasets under ``MINARI_DATASETS_PATH`` (else ``~/.minari``); ``datasets_root``
points it at a project folder for the duration of a block.

A dataset may be downloaded, so it is untrusted input: ``open_dataset`` checks its files first
(``agents.imitation.dataset_files``: plain size-capped JSON metadata, Box spaces, no env spec
whose entry point Minari would import, the episode file's structure from shapes alone) and
builds the Minari storage from the checked spaces. ``load_demonstrations`` also refuses
non-finite values, spaces that are not the learner's and stacks above ``MAX_DEMO_BYTES``.
Every refusal is a ValueError naming the dataset, the file and the field.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.imitation.dataset_files import (
    INFO_KEY,
    MAIN_DATA_NAME,
    METADATA_NAME,
    box_space,
    check_episodes,
    check_info,
    check_metadata,
    read_metadata,
)
from agents.imitation.history import check_history, stack_episode
from agents.imitation.trail import trail_episode, trail_size
from hetswarm_marl.envs.layout import ObsLayout

DATASET_ID_RE = re.compile(
    r"(?P<namespace>[-_\w][-_\w/]*[-_\w]+)/(?P<dataset>[-_\w]+?)-v(?P<version>\d+)", re.ASCII
)
"""Minari 0.5.4's id grammar (``minari.dataset.minari_dataset.DATASET_ID_RE``: namespace of 2+
characters, ``/``, name, ``-v<N>``) with the namespace and version required and ASCII only: no
``.``, so no ``..`` and no absolute path; matched whole (``fullmatch``)."""
MAX_ID_LENGTH = 200
ROOT_ENV = "MINARI_DATASETS_PATH"
MAX_DEMO_BYTES = 2 << 30
"""Upper bound of the stacked observations ``load_demonstrations`` builds."""


def check_dataset_id(dataset_id: Any) -> str:
    """``dataset_id`` if it has Minari's ``namespace/name-v<N>`` form, else ValueError."""
    ok = isinstance(dataset_id, str) and len(dataset_id) <= MAX_ID_LENGTH
    if not ok or not DATASET_ID_RE.fullmatch(dataset_id) or "//" in dataset_id:
        raise ValueError(
            f"dataset id {dataset_id!r:.60} is not of the form namespace/name-v<N> "
            "(e.g. hetswarm/rover-smoke-v0; Minari's grammar: letters, digits, '_' and '-', "
            "a namespace of 2+ characters, no '.', at most "
            f"{MAX_ID_LENGTH} characters)"
        )
    return dataset_id


@contextlib.contextmanager
def datasets_root(root: str | Path) -> Iterator[Path]:
    """Point Minari at ``root`` (``MINARI_DATASETS_PATH``) inside the block, then restore."""
    root = Path(root).resolve()
    before = os.environ.get(ROOT_ENV)
    os.environ[ROOT_ENV] = str(root)
    try:
        yield root
    finally:
        if before is None:
            os.environ.pop(ROOT_ENV, None)
        else:
            os.environ[ROOT_ENV] = before


def dataset_dir(root: str | Path, dataset_id: str) -> Path:
    """Where Minari keeps ``dataset_id`` under ``root``."""
    return Path(root) / check_dataset_id(dataset_id)


# --- untrusted metadata: plain, size-capped JSON, checked before Minari sees it -------------


def open_dataset(dataset_id: str, root: str | Path) -> Any:
    """The Minari dataset ``dataset_id`` under ``root``; ValueError if it is missing, was not
    written by ``train.collect`` or is malformed. A downloaded dataset is untrusted: its
    ``metadata.json`` and the structure of its episode file are checked first (``read_metadata``,
    ``check_metadata``, ``box_space``, ``check_info``, ``check_episodes``), and the Minari
    storage is built from the checked spaces, so no ``gym.make`` of anything in the files ever
    runs."""
    from minari import MinariDataset
    from minari.dataset._storages import get_minari_storage  # minari is pinned (0.5.4)

    where = dataset_dir(root, dataset_id)
    if not (where / "data").is_dir():
        raise ValueError(f"no Minari dataset {dataset_id!r} under {Path(root)} (looked in {where})")
    data = where / "data"
    meta = read_metadata(data, dataset_id)
    label = f"dataset {dataset_id!r}: {data / METADATA_NAME}"
    check_metadata(meta, label)
    check_info(meta.get(INFO_KEY), label)
    obs_space = box_space(meta, "observation_space", label)
    act_space = box_space(meta, "action_space", label)
    n, m = obs_space.shape[0], act_space.shape[0]
    check_episodes(data / MAIN_DATA_NAME, dataset_id, meta, n, m)
    storage = get_minari_storage("hdf5")(data, obs_space, act_space, jpeg_encoding=False)
    return MinariDataset(storage)


def dataset_info(dataset: Any) -> dict[str, Any]:
    """The ``hetswarm`` metadata of a dataset (see the module docstring), its required keys
    checked (``check_info``); ValueError if absent or malformed."""
    data = Path(dataset.storage.data_path)
    meta = read_metadata(data, dataset.id)
    return check_info(meta.get(INFO_KEY), f"dataset {dataset.id!r}: {data / METADATA_NAME}")


@dataclass(frozen=True, eq=False)
class Demonstrations:
    """(observation, expert action) pairs: ``observations`` ``(N, k * n)`` stacked frames,
    ``actions`` ``(N, m)``; ``starts`` ``(N,)`` bool marks the first pair of each sequence
    (consecutive decisions of one episode, in order) where the pairs are sequences, as a
    recurrent learner needs them; None for pairs in no particular order."""

    observations: np.ndarray
    actions: np.ndarray
    starts: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.observations.ndim != 2 or self.actions.ndim != 2:
            raise ValueError("observations and actions must be 2-D arrays")
        if len(self.observations) != len(self.actions):
            raise ValueError(
                f"{len(self.observations)} observations but {len(self.actions)} actions"
            )
        if self.starts is not None:
            starts = np.asarray(self.starts)
            if starts.shape != (len(self.actions),) or starts.dtype != bool:
                raise ValueError(f"starts must be ({len(self.actions)},) bool, got {starts.shape}")
            if len(starts) and not starts[0]:
                raise ValueError("starts[0] must be True: the pairs begin a sequence")

    def __len__(self) -> int:
        return len(self.actions)

    def concat(self, other: Demonstrations) -> Demonstrations:
        """Both sets of pairs (DAgger's aggregation); see ``joined``."""
        return Demonstrations.joined([self, other])

    @staticmethod
    def joined(parts: Sequence[Demonstrations]) -> Demonstrations:
        """The pairs of every part, in order (one copy); sequences stay sequences only if every
        part is one."""
        if not parts:
            raise ValueError("nothing to join: no demonstrations")
        starts = [p.starts for p in parts]
        return Demonstrations(
            np.concatenate([p.observations for p in parts]).astype(np.float32),
            np.concatenate([p.actions for p in parts]).astype(np.float32),
            None if any(x is None for x in starts) else np.concatenate(starts),
        )


def sequence_starts(n: int) -> np.ndarray:
    """``starts`` of one sequence of ``n`` pairs."""
    starts = np.zeros(n, bool)
    starts[:1] = True
    return starts


def episode_pairs(
    episode: Any,
    history: int,
    stride: int,
    repeat: int | None = None,
    trail_layout: ObsLayout | None = None,
) -> Demonstrations:
    """One recorded episode as pairs: the stacked observation before each step and the
    expert's action at that step (the final observation has no action). With ``repeat`` (a
    recurrent learner's action repeat), the pairs are ``repeat`` sequences of decisions, one
    per phase: steps ``p, p + repeat, ...`` for ``p = 0 .. repeat - 1``. ``trail_layout``: the
    learner's observation layout, to append its leader's path to every frame
    (``agents.imitation.trail``)."""
    obs = np.asarray(episode.observations, dtype=np.float32)
    actions = np.asarray(episode.actions, dtype=np.float32)
    if obs.ndim != 2 or actions.ndim != 2 or len(obs) != len(actions) + 1:
        raise ValueError(
            f"episode {episode.id}: expected T+1 observations and T actions of one Box agent, "
            f"got {obs.shape} and {actions.shape}"
        )
    frames = obs[:-1] if trail_layout is None else trail_episode(trail_layout, obs[:-1])
    stacked = stack_episode(frames, history, stride)
    if repeat is None:
        return Demonstrations(stacked, actions)
    order = np.argsort(np.arange(len(actions)) % repeat, kind="stable")  # phase by phase
    phase = order % repeat
    starts = np.ones(len(order), bool)
    starts[1:] = phase[1:] != phase[:-1]
    return Demonstrations(stacked[order], actions[order], starts)


def check_spaces(dataset: Any, name: str, spaces: tuple[gym.spaces.Box, gym.spaces.Box]) -> None:
    """ValueError naming the dataset and the space unless its observation and action widths
    are those of the learner's view (``spaces``: its observation and action spaces)."""
    for key, want, got in zip(
        ("observation_space", "action_space"),
        spaces,
        (dataset.observation_space, dataset.action_space),
        strict=True,
    ):
        if tuple(want.shape) != tuple(got.shape):
            raise ValueError(
                f"dataset {name!r}: {key} has shape {tuple(got.shape)} but the learner's view "
                f"has {tuple(want.shape)} (hetswarm.learner: a dataset of another agent?)"
            )


def check_finite(episode: Any, name: str) -> None:
    """ValueError naming the dataset, episode, field and first row unless the episode's
    observations and actions are all finite."""
    for key in ("observations", "actions"):
        values = np.asarray(getattr(episode, key))
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ValueError(
                f"dataset {name!r}: episode {episode.id} {key} row {row} is not finite (NaN or inf)"
            )


def check_memory(name: str, steps: int, history: int, width: int) -> None:
    """ValueError naming the history if the stacked observations of ``steps`` pairs of
    ``history`` frames of ``width`` values would exceed ``MAX_DEMO_BYTES``."""
    need = steps * history * width * np.dtype(np.float32).itemsize
    if need > MAX_DEMO_BYTES:
        raise ValueError(
            f"dataset {name!r}: {steps} steps x history {history} x {width} values x 4 bytes "
            f"= {need / 2**30:.2f} GiB of stacked observations, above the "
            f"{MAX_DEMO_BYTES / 2**30:.3g} GiB limit: choose a shorter history (--history; "
            f"the dataset suggests {INFO_KEY}.history)"
        )


def load_demonstrations(
    dataset_id: str,
    root: str | Path,
    history: int,
    stride: int = 1,
    history_stride: int = 1,
    sequences: bool = False,
    trail_layout: ObsLayout | None = None,
    spaces: tuple[gym.spaces.Box, gym.spaces.Box] | None = None,
) -> tuple[Demonstrations, dict[str, Any]]:
    """Every step of every episode of a ``train.collect`` dataset as pairs whose observations
    stack ``history`` frames ``stride * history_stride`` env steps apart, and the dataset's
    ``hetswarm`` info. ``stride``: env steps per learner decision (its action repeat);
    ``history_stride``: decisions between the frames (``agents.imitation.history``).
    ``sequences``: as sequences of decisions (``episode_pairs`` with ``repeat = stride``), for
    a recurrent learner. ``trail_layout``: the learner's observation layout, to append its
    leader's path (``episode_pairs``). ``spaces``: the learner's view's (observation, action)
    spaces, which the dataset's must match. ValueError naming the dataset and the field for a
    malformed dataset (``open_dataset``, ``check_finite``) or stacks above
    ``MAX_DEMO_BYTES``."""
    history, stride = check_history(history), check_history(stride, "stride")
    steps = stride * check_history(history_stride, "history_stride")
    dataset = open_dataset(dataset_id, root)
    if spaces is not None:
        check_spaces(dataset, dataset_id, spaces)
    width = dataset.observation_space.shape[0] + (trail_size() if trail_layout else 0)
    check_memory(dataset_id, dataset.total_steps, history, width)
    repeat = stride if sequences else None
    parts = []
    for ep in dataset.iterate_episodes():
        check_finite(ep, dataset_id)
        parts.append(episode_pairs(ep, history, steps, repeat, trail_layout))
    if not parts:
        raise ValueError(f"dataset {dataset_id!r} has no episodes")
    return Demonstrations.joined(parts), dataset_info(dataset)
