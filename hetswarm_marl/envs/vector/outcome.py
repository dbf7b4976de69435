"""Team outcome, rewards and infos of every world from a batched snapshot.

``team_outcome`` and ``rewards`` are ``hetswarm_marl.scenarios.reward``'s functions over
worlds (same priority of reasons, same reward formula and operation order); ``agent_infos``
is ``hetswarm_marl.envs.infos.agent_info`` with every key batched over worlds.
"""

from __future__ import annotations

import numpy as np

from hetswarm_marl.config import RewardConfig
from hetswarm_marl.envs.infos import LINK_SENTINEL_M, termination_reason_code
from hetswarm_marl.envs.vector.snapshot import Snapshot

GOAL = termination_reason_code("goal")
COLLISION = termination_reason_code("collision")
OUT_OF_ARENA = termination_reason_code("out_of_arena")
LINK_BROKEN = termination_reason_code("link_broken")
TIME_LIMIT = termination_reason_code("time_limit")


def team_outcome(snap: Snapshot, link_break_m: float | None) -> np.ndarray:
    """(W,) termination reason codes of this step (0: none; failure before success)."""
    code = np.where(snap.at_goal.all(axis=1), GOAL, 0)
    if link_break_m is not None:
        broken = np.nanmax(snap.link_length, axis=1, initial=0.0) > link_break_m
        code = np.where(broken, LINK_BROKEN, code)
    code = np.where(snap.out_of_arena.any(axis=1), OUT_OF_ARENA, code)
    return np.where(snap.collided.any(axis=1), COLLISION, code)


def rewards(
    snap: Snapshot,
    prev_goal_dist: np.ndarray,
    outcome: np.ndarray,
    n_drones: int,
    cfg: RewardConfig,
) -> np.ndarray:
    """(W, A) per-agent rewards of this step."""
    r = cfg.progress * (prev_goal_dist - snap.goal_dist) + cfg.time
    failed = (snap.collided != 0) | snap.out_of_arena
    r = r + cfg.collision * failed
    r = np.where((outcome == GOAL)[:, None], r + cfg.goal, r)
    excess = np.maximum(snap.link_length[:, n_drones:] - cfg.link_slack_m, 0.0)
    r[:, n_drones:] += cfg.link * excess
    return r


def team_infos(
    snap: Snapshot, t: np.ndarray, reason: np.ndarray, clearance_pad_m: float
) -> dict[str, np.ndarray]:
    """Every ``INFO_KEYS`` entry of every agent in every world, (W, A, ...) arrays (codes and
    flags int64, the rest float64); ``agent_infos`` cuts one agent's out."""
    clearance_valid = np.isfinite(snap.min_clearance)
    link_valid = np.isfinite(snap.link_length)
    a = snap.pos.shape[1]
    return {
        "termination_reason": np.repeat(reason[:, None], a, axis=1),
        "t": np.repeat(t[:, None], a, axis=1),
        "position": snap.pos,
        "velocity": snap.vel,
        "min_clearance": np.where(clearance_valid, snap.min_clearance, float(clearance_pad_m)),
        "clearance_valid": clearance_valid.astype(np.int64),
        "collided_with": snap.collided,
        "at_goal": snap.at_goal.astype(np.int64),
        "goal_distance": snap.goal_dist,
        "link_length": np.where(link_valid, snap.link_length, LINK_SENTINEL_M),
        "link_valid": link_valid.astype(np.int64),
    }


def agent_infos(team: dict[str, np.ndarray], i: int) -> dict[str, np.ndarray]:
    """Agent ``i``'s infos (``hetswarm_marl.envs.infos.agent_info`` over worlds): each key an
    (W, ...) view of its column of ``team`` (fresh arrays every step)."""
    return {k: v[:, i] for k, v in team.items()}
