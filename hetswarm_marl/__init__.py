"""HetSwarm-MARL: cooperative air-ground navigation as a PettingZoo environment on PyBullet.

import hetswarm_marl
env = hetswarm_marl.parallel_env()            # ParallelEnv, default dynamic scenario family
aec = hetswarm_marl.env()                     # AEC version
vec = hetswarm_marl.vector_env(num_envs=16)   # 16 worlds in one process, batched
sub = hetswarm_marl.subproc_vector_env(num_envs=16, num_workers=2)  # the same, 2 processes

Infos are numbers only; ``hetswarm_marl.termination_reason_name(info["termination_reason"])``
and ``hetswarm_marl.collision_kind_name(info["collided_with"])`` give the names of the codes
(tables: ``TERMINATION_REASONS``, ``COLLISION_KINDS``; see ``hetswarm_marl.envs.infos``).
"""

import logging

from hetswarm_marl import registration  # noqa: F401  (PettingZoo registry)
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.hetswarm_v0 import env, parallel_env, raw_env
from hetswarm_marl.envs.infos import (
    COLLISION_KINDS,
    INFO_KEYS,
    TERMINATION_REASONS,
    collision_kind_code,
    collision_kind_name,
    termination_reason_code,
    termination_reason_name,
)
from hetswarm_marl.envs.vector import (
    HetSwarmVectorEnv,
    SubprocVectorEnv,
    subproc_vector_env,
    vector_env,
)

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "COLLISION_KINDS",
    "INFO_KEYS",
    "TERMINATION_REASONS",
    "EnvConfig",
    "HetSwarmVectorEnv",
    "SubprocVectorEnv",
    "collision_kind_code",
    "collision_kind_name",
    "env",
    "parallel_env",
    "raw_env",
    "subproc_vector_env",
    "termination_reason_code",
    "termination_reason_name",
    "vector_env",
]
__version__ = "0.1.0"
