"""Run configuration (frozen) and the identity that decides whether two runs may share a DIR."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

DEFAULT_SUITE = "paper-dynamic"
CUSTOM_SUITE = "custom"
"""Suite name given to the episodes of ``--scenario`` files."""
BACKENDS = ("local", "ray")


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class RunConfig:
    """What to evaluate and where to put it.

    suites: suite names (``hetswarm_marl.scenarios.suites``); scenario_files: scenario files or
    builtin names, run as the suite ``custom``; policies: (agent, SPEC) pairs in agent order;
    episodes: per suite (None: the suite's natural size; for files: one per file);
    seed: the run seed (episode ``i`` uses a seed derived from (seed, i)).
    """

    suites: tuple[str, ...] = (DEFAULT_SUITE,)
    scenario_files: tuple[str, ...] = ()
    policies: tuple[tuple[str, str], ...] = (("drone_0", "expert"), ("rover_0", "expert"))
    episodes: int | None = None
    seed: int = 0
    n_drones: int = 1
    n_rovers: int = 1
    out: Path = Path("runs/eval")
    workers: int = field(default_factory=default_workers)
    backend: str = "local"
    address: str | None = None
    progress: bool = True
    figures: bool = True
    video: bool = False
    max_trajectory_figures: int = 6

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r} not in {BACKENDS}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.episodes is not None and self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if not self.suites and not self.scenario_files:
            raise ValueError("nothing to run: give a suite or scenario files")

    @property
    def assignment(self) -> dict[str, str]:
        return dict(self.policies)

    def identity(self) -> dict[str, object]:
        """Everything that changes the episode records (not workers, backend or outputs)."""
        return {
            "format": 1,
            "suites": list(self.suites),
            "scenario_files": [_file_id(f) for f in self.scenario_files],
            "policies": [f"{a}={s}" for a, s in self.policies],
            "episodes": self.episodes,
            "seed": self.seed,
            "n_drones": self.n_drones,
            "n_rovers": self.n_rovers,
        }


def _file_id(name: str) -> str:
    path = Path(name)
    if not path.is_file():
        return name  # a builtin scenario name
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    return f"{path.name}#{digest}"
