"""HetSwarm-MARL: cooperative air-ground navigation as a PettingZoo environment on PyBullet.

import hetswarm_marl
env = hetswarm_marl.parallel_env()            # ParallelEnv, default dynamic scenario family
aec = hetswarm_marl.env()                     # AEC version
"""

import logging

from hetswarm_marl import registration  # noqa: F401  (PettingZoo registry)
from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.hetswarm_v0 import env, parallel_env, raw_env

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["EnvConfig", "env", "parallel_env", "raw_env"]
__version__ = "0.1.0"
