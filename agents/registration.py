"""Gymnasium registration of the single-agent views (imported by ``agents``).

``gymnasium.make(ID, **kwargs)``: one learner agent, the others driven by partner policies
    ``HetSwarm/Rover-v0``: learner ``rover_0``
    ``HetSwarm/Drone-v0``: learner ``drone_0``
    keyword arguments: see ``make_single_agent_env`` (``partners="expert"`` by default).

Without importing ``agents`` first, Gymnasium's module prefix does the import:
``gymnasium.make("agents.registration:HetSwarm/Rover-v0")``.
"""

from __future__ import annotations

from typing import Any

GYMNASIUM_IDS = {"HetSwarm/Rover-v0": "rover_0", "HetSwarm/Drone-v0": "drone_0"}
PARTNER_KINDS = ("expert", "zero", "random")

_SINGLE_ENTRY = "agents.registration:make_single_agent_env"


def make_single_agent_env(
    learner: str = "rover_0",
    partners: str | dict[str, Any] = "expert",
    reward: str = "agent",
    seed: int | None = None,
    **env_kwargs: Any,
):
    """A ``SingleAgentEnv``: ``learner`` acts, every other agent is driven by a partner policy.

    ``partners``: ``"expert"`` (the HetSwarm expert of ``agents.expert``), ``"zero"`` (hold
    still / stop), ``"random"`` (uniform actions, seeded by ``seed``), or a dict agent -> policy
    (objects with ``predict`` and ``reset``). ``reward``: ``"agent"`` or ``"team"``. The other
    keyword arguments build the ParallelEnv (``EnvConfig``: scenario, n_drones, ...).
    """
    from hetswarm_marl.envs.hetswarm_v0 import parallel_env
    from hetswarm_marl.wrappers.single_agent import SingleAgentEnv

    env = parallel_env(**env_kwargs)
    if learner not in env.possible_agents:
        raise ValueError(f"unknown learner {learner!r}; agents are {env.possible_agents}")
    others = [a for a in env.possible_agents if a != learner]
    if isinstance(partners, str):
        partners = _partner_policies(env, partners, others, seed)
    return SingleAgentEnv(env, learner, partners, reward)


def _partner_policies(env: Any, kind: str, agents: list[str], seed: int | None) -> dict[str, Any]:
    if kind == "expert":
        from agents.expert import make_expert_team

        team = make_expert_team(env)
        return {a: team[a] for a in agents}
    if kind == "zero":
        from agents.base import ZeroPolicy

        return {a: ZeroPolicy(env.action_space(a).shape[0]) for a in agents}
    if kind == "random":
        from agents.base import RandomPolicy

        return {
            a: RandomPolicy(env.action_space(a).shape[0], None if seed is None else seed + i)
            for i, a in enumerate(agents)
        }
    raise ValueError(f"unknown partners {kind!r}; valid: {list(PARTNER_KINDS)} or a dict")


def register_gymnasium() -> list[str]:
    """Register the single-agent views with Gymnasium; the ids registered (or already there)."""
    import gymnasium

    for env_id, learner in GYMNASIUM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=_SINGLE_ENTRY,
                kwargs={"learner": learner},
                disable_env_checker=False,
            )
    return list(GYMNASIUM_IDS)


register_gymnasium()
