"""StepContext: one snapshot of the world per control step, computed once.

Observations, rewards, terminations and metrics all read the same snapshot, so no state is
queried twice and all of them agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StepContext:
    """World snapshot after a control step (SI units, world frame).

    Agents are indexed drones first, then rovers (``A = D + R``)."""

    t: float
    pos: np.ndarray
    """(A, 3) positions."""
    vel: np.ndarray
    """(A, 3) linear velocities."""
    yaw: np.ndarray
    """(A,) yaw angles."""
    yaw_rate: np.ndarray
    """(A,) yaw rates."""
    near: np.ndarray
    """(A, N, 2) vectors from each agent to each obstacle's nearest surface point."""
    dist: np.ndarray
    """(A, N) centre-to-surface planar distances."""
    obstacle_vel: np.ndarray
    """(N, 2) obstacle velocities."""
    collided_with: list[str | None]
    """Per agent: kind of what it touched ("tall", "low", "ground", "drone", "rover") or None."""
    goal_dist: np.ndarray
    """(A,) planar distance to the agent's goal."""
    at_goal: np.ndarray
    """(A,) bool."""
    out_of_arena: np.ndarray
    """(A,) bool."""
    min_clearance: np.ndarray
    """(A,) smallest ``dist`` over the obstacles the agent must avoid (inf if none)."""
    link_length: np.ndarray
    """(A,) planar distance from each rover to its leader (nan for drones)."""
