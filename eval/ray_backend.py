"""Ray backend (optional extra ``ray``): one actor per worker, each holding its envs.

Without ``--address`` a private local instance is started (never a stray cluster left running
by someone else). With ``--address`` the run joins that cluster and ships the ``eval``,
``agents`` and ``hetswarm_marl`` packages to it (``runtime_env`` ``py_modules``); the cluster's
Python must have the project's dependencies installed. Trajectories come back to the driver,
which writes every file.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

from eval.config import RunConfig
from eval.episode import EpisodeResult
from eval.runner import BackendError, Worker
from eval.tasks import EpisodeTask

log = logging.getLogger(__name__)


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise BackendError(
            "--backend ray needs ray, which is not installed; "
            "pip install 'ray[default]' (the project's [ray] extra)"
        ) from exc
    return ray


def _runtime_env(address: str | None) -> dict | None:
    if not address:
        return None
    import agents
    import eval as eval_pkg
    import hetswarm_marl

    return {"py_modules": [eval_pkg, agents, hetswarm_marl]}


def run_on_ray(tasks: list[EpisodeTask], cfg: RunConfig, n: int) -> Iterator[EpisodeResult]:
    """Results of ``tasks`` in completion order, from ``n`` Ray actors."""
    ray = _import_ray()
    from ray.util import ActorPool

    started = not ray.is_initialized()
    if started:
        ray.init(
            # no address: a new local instance, never the cluster a stale
            # /tmp/ray/ray_current_cluster names (ray.init(None) tries it and hangs if it died)
            address=cfg.address or "local",
            runtime_env=_runtime_env(cfg.address),
            include_dashboard=False,
            log_to_driver=False,
        )
    try:
        actor = ray.remote(num_cpus=1)(Worker)
        pool = ActorPool([actor.remote(cfg.n_drones, cfg.n_rovers) for _ in range(n)])
        yield from pool.map_unordered(lambda a, t: a.run.remote(t), tasks)
    finally:
        if started:
            ray.shutdown()
