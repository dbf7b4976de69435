"""Figures in the paper's style. Each function returns a ``matplotlib.figure.Figure`` (no
pyplot state; Agg canvas); the CLI saves them.

Top-down trajectories: drone solid black, rover dashed blue, the rover's planned path (when its
policy reported one) dotted cyan, drone-rover links red dashed every ``link_every`` samples, tall
obstacles black, low ones green, safety regions as light circles, moving obstacles' paths dashed
purple.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from hetswarm_marl.metrics import (
    NEAR_LOW_M,
    NEAR_TALL_M,
    Trajectory,
    clearance_series,
    obstacles_avoided_by,
    speeds,
)
from hetswarm_marl.scenarios.spec import ObstacleSpec, ScenarioSpec


@dataclass(frozen=True)
class PlotStyle:
    """Colours and sizes. Safety margins (m beyond the obstacle surface): drone APF influence
    around tall obstacles, rover deflection region around low ones (paper group's values)."""

    drone_color: str = "black"
    rover_color: str = "tab:blue"
    link_color: str = "red"
    tall_color: str = "black"
    low_color: str = "tab:green"
    tall_safety_color: str = "0.85"
    low_safety_color: str = "#c9f2c9"
    path_color: str = "purple"
    plan_color: str = "tab:cyan"
    tall_safety_m: float = 0.45
    low_safety_m: float = 0.65
    link_every: int = 48
    figsize: tuple[float, float] = (8.0, 5.0)


def _obstacle_patch(ob: ObstacleSpec, xy: tuple[float, float], color: str, grow: float = 0.0, **kw):
    if ob.shape == "box":
        hx, hy = ob.half_extents[0] + grow, ob.half_extents[1] + grow
        return Rectangle((xy[0] - hx, xy[1] - hy), 2 * hx, 2 * hy, color=color, **kw)
    return Circle(xy, ob.radius + grow, color=color, **kw)


def draw_obstacles(ax, obstacles: Sequence[ObstacleSpec], style: PlotStyle, t: float = 0.0) -> None:
    """Safety regions, bodies (posed at time ``t``) and moving obstacles' paths."""
    for ob in obstacles:
        tall = ob.kind == "tall"
        xy = ob.motion.position_at(ob.position, t)
        margin = style.tall_safety_m if tall else style.low_safety_m
        safety = style.tall_safety_color if tall else style.low_safety_color
        ax.add_patch(
            Circle(xy, ob.bounding_radius + margin, color=safety, alpha=0.6, lw=0, zorder=1)
        )
        ax.add_patch(
            _obstacle_patch(ob, xy, style.tall_color if tall else style.low_color, zorder=3)
        )
        if ob.moving:
            path = np.asarray(ob.motion.swept_points(ob.position))
            ax.plot(path[:, 0], path[:, 1], ls="--", color=style.path_color, lw=1.2, zorder=2)


def trajectory_figure(
    scenario: ScenarioSpec,
    traj: Trajectory,
    style: PlotStyle | None = None,
    title: str | None = None,
) -> Figure:
    """Top-down view of one episode."""
    style = style or PlotStyle()
    fig = Figure(figsize=style.figsize)
    ax = fig.add_subplot()
    draw_obstacles(ax, scenario.obstacles, style)
    for agent, pos in traj.positions.items():
        drone = agent.startswith("drone")
        ax.plot(
            pos[:, 0],
            pos[:, 1],
            ls="-" if drone else "--",
            lw=1.8 if drone else 1.5,
            color=style.drone_color if drone else style.rover_color,
            label=agent,
            zorder=4,
        )
        ax.plot(*pos[0, :2], marker="o", color="0.4", ms=5, zorder=5)
    for agent, plan in traj.planned.items():
        if not agent.startswith("drone"):
            ax.plot(
                plan[:, 0],
                plan[:, 1],
                ls=":",
                lw=1.0,
                color=style.plan_color,
                label=f"{agent} planned",
                zorder=4,
            )
    for rover, leader in traj.leaders.items():
        r, d = traj.positions[rover], traj.positions[leader]
        for k in range(0, len(r), max(1, style.link_every)):
            ax.plot(
                [r[k, 0], d[k, 0]],
                [r[k, 1], d[k, 1]],
                ls="--",
                color=style.link_color,
                lw=0.8,
                zorder=3,
            )
    for goal in traj.goals.values():
        ax.plot(*goal[:2], marker="*", color="gold", mec="k", ms=11, zorder=6)
    a = scenario.arena
    ax.set_xlim(a.x_min, a.x_max)
    ax.set_ylim(a.y_min, a.y_max)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or scenario.name)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _near_spans(t: np.ndarray, near: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of consecutive true samples of ``near``."""
    spans, start = [], None
    for k, flag in enumerate(near):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            spans.append((float(t[start]), float(t[k - 1])))
            start = None
    if start is not None:
        spans.append((float(t[start]), float(t[-1])))
    return spans


def speed_figure(traj: Trajectory, title: str = "Speed profile") -> Figure:
    """Speed against time, one panel per agent; shaded where the agent is near an obstacle it
    avoids (drones: within the APF influence distance, rovers: the deflection region; see
    ``hetswarm_marl.metrics``), dotted: the speed its policy commanded, when it reports one."""
    agents = list(traj.positions)
    fig = Figure(figsize=(8.0, 2.2 * len(agents) + 0.6))
    axes = fig.subplots(len(agents), 1, sharex=True, squeeze=False)[:, 0]
    t = np.asarray(traj.times)
    for ax, agent in zip(axes, agents, strict=True):
        pos = traj.positions[agent]
        v = speeds(pos, traj.dt)
        drone = agent.startswith("drone")
        radius = NEAR_TALL_M if drone else NEAR_LOW_M
        avoid = obstacles_avoided_by(agent, traj.obstacles)
        near = clearance_series(pos, avoid, t) <= radius
        for k, (a, b) in enumerate(_near_spans(t, near)):
            label = f"within {radius:g} m of an obstacle" if k == 0 else None
            ax.axvspan(a, b, color="tab:orange", alpha=0.2, lw=0, label=label)
        ax.plot(t[1:], v, color="black" if drone else "tab:blue", ls="-" if drone else "--")
        commanded = traj.diagnostics.get(agent, {}).get("commanded_speed")
        if commanded is not None:
            ax.plot(t, commanded, color="0.5", ls=":", lw=1.0, label="commanded")
        ax.set_ylabel(f"{agent}\nspeed (m/s)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def success_vs_speed_figure(rows: Sequence[dict]) -> Figure:
    """Success rate (Wilson 95 % bars) against obstacle speed ratio, one line per policy set."""
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.add_subplot()
    for policies in dict.fromkeys(r["policies"] for r in rows):
        sub = sorted((r for r in rows if r["policies"] == policies), key=lambda r: r["speed_ratio"])
        x = np.array([r["speed_ratio"] for r in sub])
        y = np.array([r["success_rate"] for r in sub])
        lo = np.array([r["success_rate.ci95"][0] for r in sub])
        hi = np.array([r["success_rate.ci95"][1] for r in sub])
        ax.errorbar(
            x,
            100 * y,
            yerr=100 * np.maximum(np.vstack([y - lo, hi - y]), 0.0),
            marker="o",
            capsize=3,
            label=policies,
        )
    ax.set_xlabel("obstacle speed / agents' cruise speed")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
