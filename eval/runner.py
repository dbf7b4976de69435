"""Run episode tasks: in-process (1 worker), in a local process pool, or on Ray.

Each worker builds one env per arena and reuses it across episodes (``reset`` with the
episode's scenario). Results stream back as episodes finish; the caller appends them to
``episodes.jsonl`` so an interrupted run loses nothing.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import sys
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from agents.base import Policy
from eval.config import RunConfig
from eval.episode import EpisodeResult, run_task, save_result
from eval.store import RecordWriter, read_records
from eval.tasks import EpisodeTask

log = logging.getLogger(__name__)

MP_CONTEXT = "spawn"


class BackendError(RuntimeError):
    """A backend cannot be used here (e.g. ray is not installed)."""


class Worker:
    """Holds the envs of one worker process and runs tasks on them."""

    def __init__(self, n_drones: int = 1, n_rovers: int = 1):
        self.n_drones, self.n_rovers = n_drones, n_rovers
        self._envs: dict[Any, Any] = {}

    def env_for(self, task: EpisodeTask) -> Any:
        import hetswarm_marl

        key = task.scenario.arena
        if key not in self._envs:
            self._envs[key] = hetswarm_marl.parallel_env(
                scenario=task.scenario, n_drones=self.n_drones, n_rovers=self.n_rovers
            )
        return self._envs[key]

    def run(self, task: EpisodeTask) -> EpisodeResult:
        return run_task(self.env_for(task), task)

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


def run_in_process(
    env: Any, tasks: Iterable[EpisodeTask], given: Mapping[str, Policy] | None = None
) -> list[dict[str, Any]]:
    """The records of ``tasks`` played in turn on ``env`` in this process, writing nothing and
    keeping no trajectories: training-time validation, whose learner is a policy object in
    ``given`` (``eval.episode.team_for``) and whose env carries the training reward."""
    return [run_task(env, t, given, keep_trajectory=False).record for t in tasks]


_worker: Worker | None = None


def _init_worker(n_drones: int, n_rovers: int) -> None:
    global _worker
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _worker = Worker(n_drones, n_rovers)


def _run_in_worker(task: EpisodeTask) -> EpisodeResult:
    assert _worker is not None, "worker not initialised"
    return _worker.run(task)


def _serial(tasks: list[EpisodeTask], cfg: RunConfig) -> Iterator[EpisodeResult]:
    worker = Worker(cfg.n_drones, cfg.n_rovers)
    try:
        for task in tasks:
            yield worker.run(task)
    finally:
        worker.close()


def _pool(tasks: list[EpisodeTask], cfg: RunConfig, n: int) -> Iterator[EpisodeResult]:
    ctx = mp.get_context(MP_CONTEXT)
    with ctx.Pool(n, initializer=_init_worker, initargs=(cfg.n_drones, cfg.n_rovers)) as pool:
        yield from pool.imap_unordered(_run_in_worker, tasks, chunksize=1)


def _ray(tasks: list[EpisodeTask], cfg: RunConfig, n: int) -> Iterator[EpisodeResult]:
    from eval.ray_backend import run_on_ray

    yield from run_on_ray(tasks, cfg, n)


def execute(tasks: list[EpisodeTask], cfg: RunConfig) -> Iterator[EpisodeResult]:
    """Results of ``tasks`` in completion order, on the configured backend."""
    if not tasks:
        return iter(())
    n = min(cfg.workers, len(tasks))
    if cfg.backend == "ray":
        return _ray(tasks, cfg, n)
    if n == 1:
        return _serial(tasks, cfg)
    return _pool(tasks, cfg, n)


def _progress(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="ep",
        file=sys.stderr,
        disable=not enabled,
        dynamic_ncols=True,
        desc="episodes",
    )


def run(cfg: RunConfig, tasks: Iterable[EpisodeTask], out: Path) -> tuple[int, list[dict]]:
    """Run the tasks not yet recorded in ``out``; returns (number run now, the records of the
    tasks: one per task, whatever else the file holds)."""
    tasks = list(tasks)
    keys = {t.key for t in tasks}
    records = read_records(out)
    stray = [r for r in records if r["key"] not in keys]
    if stray:
        log.warning("%s: ignoring %d records of episodes not in this run", out, len(stray))
        records = [r for r in records if r["key"] in keys]
    done = {r["key"] for r in records}
    pending = [t for t in tasks if t.key not in done]
    log.info(
        "%d episodes, %d already done, %d to run",
        len(tasks),
        len(tasks) - len(pending),
        len(pending),
    )
    with (
        RecordWriter(out) as writer,
        _progress(len(tasks), len(tasks) - len(pending), cfg.progress) as bar,
    ):
        for result in execute(pending, cfg):
            save_result(result, out)
            writer.write(result.record)
            records.append(result.record)
            bar.update(1)
    return len(pending), records
