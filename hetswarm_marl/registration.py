"""Registration of hetswarm_v0 with PettingZoo's registry (imported by ``hetswarm_marl``).

PettingZoo (``pettingzoo.register``/``pettingzoo.make``, PettingZoo >= 1.27; skipped, with a debug
log line, on older versions that have no registry)
    ``pettingzoo.make("parallel", "hetswarm_v0", **kwargs)``: the ParallelEnv
    ``pettingzoo.make("aec", "hetswarm_v0", **kwargs)``: the AEC version
    (keyword arguments: ``EnvConfig``)

The single-agent Gymnasium views (``HetSwarm/Rover-v0``, ``HetSwarm/Drone-v0``) drive the other
agents with policies, so they are registered by ``agents.registration`` (``import agents``).
"""

from __future__ import annotations

import logging

log = logging.getLogger(__name__)

PETTINGZOO_ID = "hetswarm_v0"

_PARALLEL_ENTRY = "hetswarm_marl.envs.hetswarm_v0:parallel_env"
_AEC_ENTRY = "hetswarm_marl.envs.hetswarm_v0:raw_env"


def register_pettingzoo() -> bool:
    """Register ``hetswarm_v0`` with PettingZoo's registry; False where PettingZoo has none."""
    try:
        import pettingzoo
    except ImportError:  # pragma: no cover - pettingzoo is a dependency
        return False
    register = getattr(pettingzoo, "register", None)
    registries = {
        "parallel": getattr(pettingzoo, "parallel_registry", None),
        "aec": getattr(pettingzoo, "aec_registry", None),
    }
    if register is None or any(r is None for r in registries.values()):
        log.debug(
            "pettingzoo %s has no env registry: hetswarm_v0 not registered",
            getattr(pettingzoo, "__version__", "?"),
        )
        return False
    for env_type, entry in (("parallel", _PARALLEL_ENTRY), ("aec", _AEC_ENTRY)):
        if not _pettingzoo_registered(env_type, PETTINGZOO_ID):
            register(env_type, PETTINGZOO_ID, entry_point=entry)
    return True


def _pettingzoo_registered(env_type: str, env_id: str) -> bool:
    import pettingzoo

    try:
        pettingzoo.spec(env_type, env_id)
    except Exception:  # NameNotFound & co.; their module moved between releases
        return False
    return True


def register_envs() -> dict[str, bool]:
    """Register with PettingZoo; what was registered (``{"pettingzoo": bool}``)."""
    return {"pettingzoo": register_pettingzoo()}


register_envs()
