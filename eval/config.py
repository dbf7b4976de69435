"""Run configuration (frozen) and the identity that decides whether two runs may share a DIR."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from eval.fingerprint import file_digest, model_digest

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
        if self.max_trajectory_figures < 0:
            raise ValueError(
                f"max_trajectory_figures must be >= 0, got {self.max_trajectory_figures}"
            )
        if self.address is not None and self.backend != "ray":
            raise ValueError(f"address is for the ray backend, not {self.backend!r}")

    @property
    def assignment(self) -> dict[str, str]:
        return dict(self.policies)

    def identity(self) -> dict[str, object]:
        """Everything that changes the episode records (not workers, backend or outputs): the
        arguments, the scenario files' contents and the contents of every model folder behind a
        path SPEC (``models``, present only when a policy is a path)."""
        identity: dict[str, object] = {
            "format": 1,
            "suites": list(self.suites),
            "scenario_files": [_file_id(f) for f in self.scenario_files],
            "policies": [f"{a}={s}" for a, s in self.policies],
            "episodes": self.episodes,
            "seed": self.seed,
            "n_drones": self.n_drones,
            "n_rovers": self.n_rovers,
        }
        models = self.model_digests()
        if models:
            identity["models"] = models
        return identity

    def model_digests(self) -> dict[str, str]:
        """{SPEC: content digest} of the policies that are paths (the run's own output folder,
        should it lie inside a model folder, is left out)."""
        from eval.policies import is_path_spec

        specs = dict.fromkeys(s for _, s in self.policies if is_path_spec(s))
        return {s: model_digest(s, exclude=(self.out,)) for s in specs}


def _file_id(name: str) -> str:
    path = Path(name)
    if not path.is_file():
        return name  # a builtin scenario name
    return f"{path.name}#{file_digest(path)}"
