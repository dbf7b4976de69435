"""Start an RL run from a trained replacement policy (a clone from ``python -m train.imitate``).

``init_from_model(model, venv, path, ...)`` copies a model folder's policy weights into a fresh
SB3 model and its observation statistics into the run's ``VecNormalize``, so the first
decisions of the run are the folder's policy's. Nothing is unpickled: the weights are the
zip's ``policy.pth`` (``agents.sb3.read_weights``), the statistics ``vecnormalize.npz``.
The folder must be a ``replace`` model of the same algorithm, learner, action repeat,
observation history (frames and their stride; the stride is not compared for a single frame)
and leader trail (``env.leader_trail``), with the same layer widths; any difference is a
``ValueError`` naming it. So is a malformed field of the folder's ``config.yaml`` or
``vecnormalize.npz`` (``agents.model_stats.read_stats``; ``obs_count`` must be there,
finite, > 0 and small enough for ``VecNormalize`` to go on updating the statistics), before
training starts.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from agents.sb3 import (
    ObsStats,
    config_history,
    config_history_stride,
    config_repeat,
    config_trail,
    obs_normalised,
    read_config,
    read_stats,
    read_weights,
    resolve,
    stats_path,
)

log = logging.getLogger(__name__)


def _check_recorded(cfg: dict, expected: dict[str, Any], where: Path) -> None:
    try:
        got = _recorded(cfg)
    except ValueError as exc:
        raise ValueError(f"init_from {where}: {exc}") from exc
    wrong = [f"{k}: {got[k]!r:.40} (this run: {v!r})" for k, v in expected.items() if got[k] != v]
    if wrong:
        raise ValueError(f"init_from {where.parent} does not fit this run: {'; '.join(wrong)}")


def _recorded(cfg: dict) -> dict[str, Any]:
    """What a folder's config records of the settings a warm start must share (and
    ``normalize.obs``); ValueError naming the key for a value of the wrong kind."""
    return {
        "mode": cfg.get("mode"),
        "algo": cfg.get("algo"),
        "learner": cfg.get("learner"),
        "env.action_repeat": config_repeat(cfg),
        "env.history": config_history(cfg),
        "env.history_stride": _effective_stride(config_history(cfg), config_history_stride(cfg)),
        "env.leader_trail": config_trail(cfg),
        "normalize.obs": obs_normalised(cfg),
    }


def _effective_stride(history: int, stride: int) -> int:
    """The stride that changes what a policy sees: none (1) for a single frame."""
    return stride if history > 1 else 1


def _load_weights(model: Any, state: dict, where: Path) -> None:
    try:
        model.policy.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise ValueError(
            f"init_from {where}: its weights do not fit this run's policy (check "
            f"hyper.policy_kwargs.net_arch against the folder's config.yaml): {exc}"
        ) from exc


def _load_stats(venv: Any, path: Path, normalised: bool) -> None:
    """Copy the folder's observation statistics into ``venv`` (a ``VecNormalize``)."""
    if not normalised:
        if getattr(venv, "norm_obs", False):
            raise ValueError(
                f"init_from {path.parent}: trained on raw observations, but this "
                "run normalises them (set normalize.obs: false)"
            )
        return
    if not path.is_file():
        raise ValueError(
            f"init_from {path.parent}: normalize.obs is true but {path.name} is missing"
        )
    stats = read_stats(path)
    if not getattr(venv, "norm_obs", False):
        raise ValueError(
            f"init_from {path.parent}: trained on normalised observations, but "
            "this run does not normalise them (set normalize.obs: true)"
        )
    if np.shape(stats.mean) != venv.obs_rms.mean.shape:
        raise ValueError(
            f"{path}: statistics of shape {np.shape(stats.mean)}, this run's "
            f"observations have {venv.obs_rms.mean.shape}"
        )
    if float(venv.clip_obs) != stats.clip_obs or float(venv.epsilon) != stats.epsilon:
        raise ValueError(
            f"{path}: clip_obs/epsilon {stats.clip_obs}/{stats.epsilon} differ "
            f"from this run's {venv.clip_obs}/{venv.epsilon} (normalize.clip_obs)"
        )
    venv.obs_rms.mean = stats.mean.copy()
    venv.obs_rms.var = stats.var.copy()
    venv.obs_rms.count = _running_count(stats, path)


def _running_count(stats: ObsStats, path: Path) -> float:
    """The folder's ``obs_count``, for ``VecNormalize`` to go on updating its statistics;
    ValueError naming ``path`` if it is missing (``read_stats`` checked it is finite and > 0)
    or the running update's sums (count * var, count * mean**2) would overflow to inf (the
    first rollout's observations would be NaN)."""
    if stats.count is None:
        raise ValueError(f"{path}: obs_count is missing (a warm start goes on from it)")
    with np.errstate(over="ignore"):
        sums = np.concatenate([stats.var * stats.count, np.square(stats.mean) * stats.count])
    if not np.all(np.isfinite(sums)):
        raise ValueError(
            f"{path}: obs_count {stats.count:g} times obs_var or obs_mean**2 overflows; "
            "VecNormalize could not update these statistics"
        )
    return stats.count


def init_from_model(
    model: Any,
    venv: Any,
    path: str | Path,
    *,
    algo: str,
    learner: str,
    action_repeat: int,
    history: int = 1,
    history_stride: int = 1,
    leader_trail: bool = False,
) -> None:
    """Load the policy of the model folder ``path`` into ``model`` and its observation
    statistics into ``venv`` (see the module docstring)."""
    model_path, cfg_path = resolve(path)
    cfg = read_config(cfg_path)
    expected = {
        "mode": "replace",
        "algo": algo,
        "learner": learner,
        "env.action_repeat": action_repeat,
        "env.history": history,
        "env.history_stride": _effective_stride(history, history_stride),
        "env.leader_trail": leader_trail,
    }
    _check_recorded(cfg, expected, cfg_path)
    state = read_weights(algo, model_path)
    _load_weights(model, state, model_path)
    _load_stats(venv, stats_path(model_path), obs_normalised(cfg))
    log.info("initialised the %s policy for %s from %s", algo, learner, model_path)
