"""Reward and termination of the cooperative crossing task (formula in the env card).

The team shares one outcome: the episode terminates for every agent when all agents are at
their goals ("goal"), or when any agent collides ("collision"), leaves the arena
("out_of_arena") or a rover loses its leader ("link_broken"). The time limit only truncates.
"""

from __future__ import annotations

import numpy as np

from hetswarm_marl.config import RewardConfig
from hetswarm_marl.envs.context import StepContext


def team_outcome(ctx: StepContext, link_break_m: float | None) -> str | None:
    """The termination reason of this step, or None (priority: failure before success)."""
    if any(k is not None for k in ctx.collided_with):
        return "collision"
    if ctx.out_of_arena.any():
        return "out_of_arena"
    if link_break_m is not None and np.nanmax(ctx.link_length, initial=0.0) > link_break_m:
        return "link_broken"
    if ctx.at_goal.all():
        return "goal"
    return None


def rewards(
    ctx: StepContext,
    prev_goal_dist: np.ndarray,
    outcome: str | None,
    n_drones: int,
    cfg: RewardConfig,
) -> np.ndarray:
    """Per-agent reward of this step, (A,)."""
    r = cfg.progress * (prev_goal_dist - ctx.goal_dist) + cfg.time
    failed = np.array([k is not None for k in ctx.collided_with]) | ctx.out_of_arena
    r = r + cfg.collision * failed
    if outcome == "goal":
        r = r + cfg.goal
    r[n_drones:] += cfg.link * np.maximum(ctx.link_length[n_drones:] - cfg.link_slack_m, 0.0)
    return r
