"""EnsemblePolicy: several trained policies of one agent acting as one (their mean action, or
their medoid or median).

A model folder holding ``ensemble.yaml`` instead of a ``config.yaml`` is an ensemble:

```yaml
learner: drone_0
combine: mean
members: [member-1, member-2, member-3]
```

``members`` are model folders inside it (relative paths; nothing outside the ensemble's folder
is read), each loaded by ``agents.sb3.load_policy`` as any model folder is (no pickle unless
allowed, its own observation statistics, action repeat and history). Every env step each
member predicts on the same observation and the ensemble combines their actions (clipped
into ``Box(-1, 1)``):

- ``mean``: the mean action; independently trained clones average out part of the errors each
  makes off the expert's states.
- ``medoid``: the action of the member closest to the others (least summed Euclidean distance
  to the other members' actions; the first such member on a tie): always one member's own
  action, so two members that dodge an obstacle on opposite sides are never averaged into
  going straight.
- ``median``: the elementwise median.

Members are not ensembles themselves.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Policy
from hetswarm_marl.config import read_data_file

ENSEMBLE_NAME = "ensemble.yaml"
COMBINES = ("mean", "medoid", "median")
MAX_MEMBERS = 16
MAX_FILE_BYTES = 1 << 16
_KEYS = frozenset({"learner", "combine", "members"})


@dataclass(frozen=True)
class EnsembleSpec:
    """A checked ``ensemble.yaml``: the agent, the combination and the member folders."""

    learner: str
    combine: str
    members: tuple[Path, ...]


def is_ensemble(path: str | Path) -> bool:
    """Whether ``path`` is an ensemble folder (holds ``ensemble.yaml``)."""
    return (Path(path) / ENSEMBLE_NAME).is_file()


def read_ensemble(folder: str | Path) -> EnsembleSpec:
    """``folder``'s ``ensemble.yaml`` checked (ValueError naming the file and the field)."""
    folder = Path(folder)
    where = folder / ENSEMBLE_NAME
    if where.stat().st_size > MAX_FILE_BYTES:
        raise ValueError(f"{where}: larger than {MAX_FILE_BYTES} bytes")
    raw = read_data_file(where, "ensemble")  # nesting and alias-expansion limits too
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: expected a mapping with keys {sorted(_KEYS)}")
    unknown = sorted(set(raw) - _KEYS, key=str)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; expected {sorted(_KEYS)}")
    learner = raw.get("learner")
    if not isinstance(learner, str) or not learner:
        raise ValueError(f"{where}: learner must be an agent name, got {learner!r:.80}")
    combine = raw.get("combine", "mean")
    if combine not in COMBINES:
        raise ValueError(f"{where}: combine {combine!r:.80} is not one of {list(COMBINES)}")
    return EnsembleSpec(learner, combine, _members(folder, raw.get("members"), where))


def _members(folder: Path, members: Any, where: Path) -> tuple[Path, ...]:
    """The member folders, each a distinct directory inside ``folder``."""
    if not isinstance(members, list) or not 1 <= len(members) <= MAX_MEMBERS:
        raise ValueError(
            f"{where}: members must be a list of 1 to {MAX_MEMBERS} folder names, "
            f"got {members!r:.80}"
        )
    root = folder.resolve()
    out: list[Path] = []
    for name in members:
        if not isinstance(name, str) or not name or Path(name).is_absolute():
            raise ValueError(f"{where}: members entry {name!r:.80} is not a relative folder name")
        try:
            path = _member(folder, root, name, where)
        except OSError as exc:  # a name too long for the file system, a loop, no access
            raise ValueError(
                f"{where}: members entry {name!r:.80} cannot be read: {exc.strerror or exc}"
            ) from None
        if path in out:
            raise ValueError(f"{where}: members entry {name!r:.80} is listed twice")
        out.append(path)
    return tuple(out)


def _member(folder: Path, root: Path, name: str, where: Path) -> Path:
    """The member folder ``name`` resolved, checked to be a folder inside ``root`` that is not
    an ensemble (``where``: the ensemble file, for the message)."""
    path = (folder / name).resolve()
    if path == root or not path.is_relative_to(root):
        raise ValueError(f"{where}: members entry {name!r:.80} is outside the ensemble folder")
    if not path.is_dir():
        raise ValueError(f"{where}: members entry {name!r:.80} is not a folder")
    if is_ensemble(path):
        raise ValueError(f"{where}: members entry {name!r:.80} is itself an ensemble")
    return path


def combine_actions(acts: np.ndarray, combine: str) -> np.ndarray:
    """One action (float64) from the members' actions ``acts`` (members x action dims)."""
    if combine == "mean":
        return np.mean(acts, axis=0, dtype=np.float64)
    if combine == "median":
        return np.median(acts.astype(np.float64), axis=0)
    if combine == "medoid":
        a = acts.astype(np.float64)
        spread = np.sqrt(((a[:, None, :] - a[None, :, :]) ** 2).sum(axis=-1)).sum(axis=1)
        return a[int(np.argmin(spread))]
    raise ValueError(f"combine {combine!r} is not one of {list(COMBINES)}")


class EnsemblePolicy:
    """The combined action of ``members`` (``Policy`` objects of one agent), every step."""

    def __init__(self, members: Sequence[Policy], combine: str = "mean"):
        if not members:
            raise ValueError("EnsemblePolicy needs at least one member")
        if combine not in COMBINES:
            raise ValueError(f"combine {combine!r} is not one of {list(COMBINES)}")
        self.members = list(members)
        self.combine = combine

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        acts = [
            np.asarray(m.predict(observation, None, episode_start, deterministic)[0], np.float32)
            for m in self.members
        ]
        shapes = {a.shape for a in acts}
        if len(shapes) > 1:
            shown = ", ".join(f"member {k}: {a.shape}" for k, a in enumerate(acts))
            raise ValueError(f"ensemble members act in different shapes ({shown:.200})")
        action = combine_actions(np.stack(acts), self.combine)
        return np.clip(action, -1.0, 1.0).astype(np.float32), state

    def reset(self) -> None:
        for m in self.members:
            m.reset()


def load_ensemble(
    folder: str | Path, agent: str, load_member: Callable[[Path], Policy]
) -> EnsemblePolicy:
    """The ensemble in ``folder`` for ``agent``; ``load_member`` loads one member folder."""
    spec = read_ensemble(folder)
    if spec.learner != agent:
        raise ValueError(
            f"{Path(folder) / ENSEMBLE_NAME}: the ensemble is for {spec.learner!r}, not {agent!r}"
        )
    return EnsemblePolicy([load_member(m) for m in spec.members], spec.combine)
