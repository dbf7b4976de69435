"""Vector env: N worlds of ``hetswarm_v0`` in one process, batched and bit-identical to the
single env (see ``hetswarm_marl.envs.vector.env``), or split over worker processes with the
same API and results (``hetswarm_marl.envs.vector.subproc``)."""

from hetswarm_marl.envs.vector.env import HetSwarmVectorEnv, vector_env
from hetswarm_marl.envs.vector.subproc import SubprocVectorEnv, subproc_vector_env

__all__ = ["HetSwarmVectorEnv", "SubprocVectorEnv", "subproc_vector_env", "vector_env"]
