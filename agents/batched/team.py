"""``make_batched_expert_team``: the expert team of ``agents.expert.make_expert_team`` for a
batch of worlds (a vector env), one batched policy per agent."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from agents.batched.drone import BatchedDronePolicy
from agents.batched.rover import BatchedRoverPolicy
from agents.batched.rows import checked_batch_size
from agents.expert import make_expert_team


def make_batched_expert_team(
    env: Any,
    batch_size: int,
    profile: str = "default",
    overrides: Mapping[str, Any] | None = None,
    **groups: Any,
) -> dict[str, BatchedDronePolicy | BatchedRoverPolicy]:
    """One batched expert per agent of ``env`` (anything with ``config``, ``possible_agents``,
    ``obs_layout`` and ``leader_of``: a ``parallel_env`` or a ``vector_env``), for
    ``batch_size`` rows; ``profile``, ``overrides`` and parameter groups as
    ``make_expert_team``. Drones: vectorised; rovers: see ``BatchedRoverPolicy``."""
    batch_size = checked_batch_size(batch_size)
    teams = [make_expert_team(env, profile, overrides, **groups) for _ in range(batch_size)]
    out: dict[str, BatchedDronePolicy | BatchedRoverPolicy] = {}
    for agent in env.possible_agents:
        if agent.startswith("drone"):
            layout = env.obs_layout(agent)
            out[agent] = BatchedDronePolicy.like(teams[0][agent], layout, batch_size)
        else:
            out[agent] = BatchedRoverPolicy([team[agent] for team in teams])
    return out
