"""The batched training env (``num_envs`` > 1): N worlds of one ``hetswarm_marl.vector_env``.

Order: vector env -> ``SingleAgentVecEnv`` (partners: batched experts, or per-world copies of
trained partners; residual mode: ``ResidualVecAdapter`` over the learner's batched expert;
``env.action_repeat``) -> ``VecMonitor`` (episode returns, lengths, ``is_success``) ->
VecNormalize (in ``train.envs.make_vec_env``). Each world is the env that ``num_envs`` 1
builds (same layouts from the suite, same reward, same wrappers' rules); world ``i`` is
seeded ``seed + i``, as SB3 seeds a ``DummyVecEnv``. With ``num_workers`` K > 1 the worlds
are split over K processes (``hetswarm_marl.subproc_vector_env``), with the same results;
the partners, the adapter and SB3 stay in this process.
"""

from __future__ import annotations

import logging
from typing import Any

import hetswarm_marl
from agents.batched import PerRowPolicy, make_batched_expert_team
from agents.residual import ResidualVecAdapter
from hetswarm_marl.wrappers.vec_single_agent import SingleAgentVecEnv
from train.config import TrainConfig
from train.envs import SuiteSampler, make_team

log = logging.getLogger(__name__)

SMALL_BLOCK = 32
"""Worlds per worker process below which the workers' lockstep and the parent's serial part
(validating, pickling, merging: ~1 ms a step) cost more than a second core gains."""


def make_vector_env(cfg: TrainConfig) -> Any:
    """The raw vector env (``train.envs.make_parallel_env``'s arguments, ``num_envs`` worlds,
    over ``num_workers`` processes when it is > 1)."""
    kwargs: dict[str, Any] = {"scenario": "failure"}
    if cfg.env.reward_weights:
        kwargs["reward"] = cfg.env.reward_config()
    if cfg.num_workers > 1:
        return hetswarm_marl.subproc_vector_env(cfg.num_envs, cfg.num_workers, **kwargs)
    return hetswarm_marl.vector_env(num_envs=cfg.num_envs, **kwargs)


def template_world(venv: Any) -> Any:
    """One world of ``venv`` to read the config, spaces and layouts from (never stepped):
    the subprocess env's local ``template``, or the in-process env's first world."""
    template = getattr(venv, "template", None)
    return template if template is not None else venv.envs[0]


def batched_team(cfg: TrainConfig, venv: Any) -> dict[str, Any]:
    """One batched policy per agent: the batched expert (the learner's entry is its expert,
    the base of a residual), or per-world copies of a trained partner from ``cfg.partners``."""
    n, world = venv.num_envs, template_world(venv)
    team: dict[str, Any] = make_batched_expert_team(world, n)
    for agent in cfg.partners:
        copies = [make_team(cfg, world)[agent] for _ in range(n)]
        dim = int(world.action_space(agent).shape[0])
        team[agent] = PerRowPolicy(copies, dim, world.obs_layout(agent).size)
    return team


def make_batched_vec_env(cfg: TrainConfig) -> Any:
    """``SingleAgentVecEnv`` + ``VecMonitor`` over ``cfg.num_envs`` worlds (see the module)."""
    from stable_baselines3.common.vec_env import VecMonitor

    venv = make_vector_env(cfg)
    try:
        team = batched_team(cfg, venv)
    except BaseException:
        venv.close()  # worker processes, if any, end now rather than at garbage collection
        raise
    partners = {a: p for a, p in team.items() if a != cfg.learner}
    adapter = None
    if cfg.mode == "residual":
        adapter = ResidualVecAdapter(
            team[cfg.learner],
            cfg.num_envs,
            venv.single_observation_space(cfg.learner),
            venv.single_action_space(cfg.learner),
            cfg.residual.scale,
            cfg.residual.include_base_action,
        )
    vec = SingleAgentVecEnv(
        venv,
        cfg.learner,
        partners,
        cfg.env.reward,
        SuiteSampler(cfg.suite, cfg.env.time_limit_s),
        cfg.env.action_repeat,
        adapter,
    )
    where = f"over {cfg.num_workers} worker processes" if cfg.num_workers > 1 else "in process"
    log.info("training on %d batched worlds, %s", cfg.num_envs, where)
    if cfg.num_workers > 1 and cfg.num_envs < SMALL_BLOCK * cfg.num_workers:
        log.info(
            "blocks of fewer than %d worlds per worker usually step slower than one process "
            "(README: vector env benchmark); --num-workers 1 may train faster",
            SMALL_BLOCK,
        )
    return VecMonitor(vec, info_keywords=("is_success",))
