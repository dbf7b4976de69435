"""Shared pieces of the MARL-library examples (issue 7).

``make_parallel_env`` builds the hetswarm_v0 ParallelEnv with a short time limit for quick runs.
No adapter is needed: the env's infos are numbers with fixed keys (``hetswarm_marl.INFO_KEYS``),
which tensor-based libraries (TorchRL, BenchMARL) turn into tensors as they are; the codes of
``termination_reason`` and ``collided_with`` decode with ``hetswarm_marl.termination_reason_name``
and ``hetswarm_marl.collision_kind_name``.
"""

from __future__ import annotations

from typing import Any

import hetswarm_marl
from hetswarm_marl.scenarios import family_config


def make_parallel_env(
    scenario: str = "dynamic", time_limit_s: float | None = None, **kwargs: Any
) -> hetswarm_marl.envs.parallel_env.HetSwarmParallelEnv:
    """The ParallelEnv; ``time_limit_s`` shortens the episodes of a scenario family."""
    if time_limit_s is not None:
        scenario = family_config(scenario, time_limit_s=time_limit_s)
    return hetswarm_marl.parallel_env(scenario=scenario, **kwargs)


def make_vector_env(
    num_envs: int, scenario: str = "dynamic", time_limit_s: float | None = None, **kwargs: Any
) -> hetswarm_marl.HetSwarmVectorEnv:
    """``num_envs`` batched worlds of ``make_parallel_env``'s env (``hetswarm_marl.vector_env``)."""
    if time_limit_s is not None:
        scenario = family_config(scenario, time_limit_s=time_limit_s)
    return hetswarm_marl.vector_env(num_envs=num_envs, scenario=scenario, **kwargs)
