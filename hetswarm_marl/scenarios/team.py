"""Fit a scenario to a team size: extra drones and rovers start beside the scenario's own.

Agent ``drone_j`` uses ``spec.drones[j]`` when the scenario lists it; otherwise it copies
``spec.drones[j % n]`` shifted sideways (perpendicular to its route) by ``spacing_m`` steps,
alternating sides. Rovers likewise.
"""

from __future__ import annotations

import math
from dataclasses import replace

from hetswarm_marl.scenarios.spec import AgentSpec, Arena, ScenarioSpec


def expand_team(
    spec: ScenarioSpec, n_drones: int, n_rovers: int, spacing_m: float = 0.7
) -> ScenarioSpec:
    """A copy of ``spec`` with exactly ``n_drones`` drones and ``n_rovers`` rovers."""
    if len(spec.drones) == n_drones and len(spec.rovers) == n_rovers:
        return spec
    return replace(
        spec,
        drones=_fit(spec.drones, n_drones, spacing_m, spec.arena),
        rovers=_fit(spec.rovers, n_rovers, spacing_m, spec.arena),
    )


def _fit(
    agents: tuple[AgentSpec, ...], n: int, spacing: float, arena: Arena
) -> tuple[AgentSpec, ...]:
    if n <= len(agents):
        return agents[:n]
    out = list(agents)
    for j in range(len(agents), n):
        base = agents[j % len(agents)]
        step = j // len(agents)
        side = 1.0 if step % 2 else -1.0
        k = (step + 1) // 2 * spacing * side
        out.append(_shifted(base, k, arena))
    return tuple(out)


def _shifted(a: AgentSpec, k: float, arena: Arena) -> AgentSpec:
    dx, dy = a.goal[0] - a.start[0], a.goal[1] - a.start[1]
    n = math.hypot(dx, dy) or 1.0
    px, py = -dy / n, dx / n
    for sign in (1.0, -1.0):
        s = (a.start[0] + sign * k * px, a.start[1] + sign * k * py)
        g = (a.goal[0] + sign * k * px, a.goal[1] + sign * k * py)
        if arena.contains(*s, margin=0.3) and arena.contains(*g, margin=0.3):
            return AgentSpec(start=s, goal=g, start_yaw=a.start_yaw)
    return AgentSpec(start=s, goal=g, start_yaw=a.start_yaw)
