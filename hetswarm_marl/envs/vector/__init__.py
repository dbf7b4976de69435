"""Vector env: N worlds of ``hetswarm_v0`` in one process, batched and bit-identical to the
single env (see ``hetswarm_marl.envs.vector.env``)."""

from hetswarm_marl.envs.vector.env import HetSwarmVectorEnv, vector_env

__all__ = ["HetSwarmVectorEnv", "vector_env"]
