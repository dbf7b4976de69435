"""Fit a scenario to a team size: extra drones and rovers start beside the scenario's own.

Agent ``drone_j`` uses ``spec.drones[j]`` when the scenario lists it; otherwise it copies
``spec.drones[j % n]`` shifted sideways (perpendicular to its route) by a whole number of
``spacing_m`` steps, nearest first, alternating sides. A spot is skipped when it is taken
(its start or goal closer than ``spacing_m`` to a start or goal of an agent of the same kind
already in the team) or lies within ``EDGE_MARGIN_M`` of the arena's edge; when every such spot
is, one closer to the edge (but inside the arena) is taken. Rovers likewise.
When no spot is free, ``expand_team`` raises ``ValueError`` naming the agent and the scenario.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

from hetswarm_marl.scenarios.spec import (
    MAX_AGENTS,
    MAX_SIZE_M,
    AgentSpec,
    Arena,
    ScenarioSpec,
    check_range,
    check_value,
    short_repr,
)

EDGE_MARGIN_M = 0.3
"""Closest an added agent's start or goal may come to the arena's edge (m)."""
_SPACING_SLACK = 1e-6
"""Relative slack on ``spacing_m``, so spots exactly one step apart are not "taken"."""


def expand_team(
    spec: ScenarioSpec, n_drones: int, n_rovers: int, spacing_m: float = 0.7
) -> ScenarioSpec:
    """A copy of ``spec`` with exactly ``n_drones`` drones and ``n_rovers`` rovers."""
    if len(spec.drones) == n_drones and len(spec.rovers) == n_rovers:
        return spec
    owner = f"expand_team (scenario {short_repr(spec.name)}): "
    check_range(spacing_m, owner, "spacing_m", 0.0, MAX_SIZE_M, lo_open=True)
    for name, n in (("n_drones", n_drones), ("n_rovers", n_rovers)):
        check_value(n, int, name, owner)
        check_range(n, owner, name, 1, MAX_AGENTS)
    return replace(
        spec,
        drones=_fit(spec, spec.drones, "drone", n_drones, spacing_m),
        rovers=_fit(spec, spec.rovers, "rover", n_rovers, spacing_m),
    )


def _fit(
    spec: ScenarioSpec, agents: tuple[AgentSpec, ...], kind: str, n: int, spacing: float
) -> tuple[AgentSpec, ...]:
    if n <= len(agents):
        return agents[:n]
    out = list(agents)
    for j in range(len(agents), n):
        b = j % len(agents)
        step = j // len(agents)
        first_side = 1.0 if step % 2 else -1.0
        placed = _beside(agents[b], out, spacing, first_side, spec.arena)
        if placed is None:
            raise ValueError(
                f"scenario {short_repr(spec.name)}: cannot place {kind}_{j} beside {kind}s[{b}] "
                f"(start {_xy(agents[b].start)}, goal {_xy(agents[b].goal)}): every spot "
                f"{spacing:g} m steps to either side is taken by another {kind} or outside the "
                f"arena; use fewer {kind}s or a wider arena"
            )
        out.append(placed)
    return tuple(out)


def _beside(
    a: AgentSpec, team: list[AgentSpec], spacing: float, first_side: float, arena: Arena
) -> AgentSpec | None:
    """The nearest free copy of ``a`` shifted sideways, or None: first at least
    ``EDGE_MARGIN_M`` inside the arena, else anywhere inside it (there, the other side first:
    the spot the expansion took before it skipped taken ones)."""
    dx, dy = a.goal[0] - a.start[0], a.goal[1] - a.start[1]
    norm = math.hypot(dx, dy)
    p = (-dy / norm, dx / norm) if norm > 0 else (0.0, 1.0)
    for margin, side in ((EDGE_MARGIN_M, first_side), (0.0, -first_side)):
        for k in _offsets(a, p, spacing, side, arena, margin):
            s = (a.start[0] + k * p[0], a.start[1] + k * p[1])
            g = (a.goal[0] + k * p[0], a.goal[1] + k * p[1])
            inside = arena.contains(*s, margin=margin) and arena.contains(*g, margin=margin)
            if inside and not _taken(s, g, team, spacing):
                return AgentSpec(start=s, goal=g, start_yaw=a.start_yaw)
    return None


def _offsets(
    a: AgentSpec,
    p: tuple[float, float],
    spacing: float,
    first_side: float,
    arena: Arena,
    margin: float,
) -> Iterator[float]:
    """Sideways shifts (whole steps, never 0) that may keep both the start and the goal
    ``margin`` inside the arena (one step of slack each way; the caller checks): nearest
    first, ``first_side``'s first on a tie."""
    lo, hi = _inside_interval(a, p, arena, margin)
    if lo > hi:
        return
    i_lo, i_hi = math.ceil(lo / spacing) - 1, math.floor(hi / spacing) + 1
    m_first = 1 if i_lo <= 0 <= i_hi else min(abs(i_lo), abs(i_hi))
    m_last = max(abs(i_lo), abs(i_hi))
    for m in range(max(m_first, 1), m_last + 1):
        for side in (first_side, -first_side):
            i = int(side) * m
            if i_lo <= i <= i_hi:
                yield i * spacing


def _inside_interval(
    a: AgentSpec, p: tuple[float, float], arena: Arena, margin: float
) -> tuple[float, float]:
    """Range of ``k`` for which ``start + k p`` and ``goal + k p`` both lie inside the arena
    shrunk by ``margin`` (empty when ``lo > hi``)."""
    lo, hi = -math.inf, math.inf
    bounds = (
        (arena.x_min + margin, arena.x_max - margin),
        (arena.y_min + margin, arena.y_max - margin),
    )
    for q in (a.start, a.goal):
        for axis, (b_lo, b_hi) in enumerate(bounds):
            if p[axis] == 0.0:
                if not b_lo <= q[axis] <= b_hi:
                    return (math.inf, -math.inf)
                continue
            k0, k1 = sorted(((b_lo - q[axis]) / p[axis], (b_hi - q[axis]) / p[axis]))
            lo, hi = max(lo, k0), min(hi, k1)
    return lo, hi


def _taken(
    s: tuple[float, float], g: tuple[float, float], team: list[AgentSpec], spacing: float
) -> bool:
    gap = spacing * (1.0 - _SPACING_SLACK)
    return any(math.dist(s, o.start) < gap or math.dist(g, o.goal) < gap for o in team)


def _xy(p: tuple[float, float]) -> str:
    return f"({p[0]:.3g}, {p[1]:.3g})"
