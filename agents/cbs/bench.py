"""Planning-time benchmark of the CBS baseline (no simulation).

    python -m agents.cbs.bench                       # paper-static suite, 0.1 m, 1 drone + 1 rover
    python -m agents.cbs.bench --drones 2 --rovers 2 --set grid.resolution=0.05
    python -m agents.cbs.bench --profile paper       # the paper's CBS setup

For every scenario and layer: wall-clock time of rasterising + planning, the obstacle margin in
use (smaller than the profile's when the fallback shrank it), grid path length, shortcut
(tracked) path length, and the smallest centre-to-surface clearance to the obstacles that layer
must avoid, along the grid path and along the shortcut path.
"""

from __future__ import annotations

import argparse
import logging
import math
import time

import numpy as np

from agents.cbs.layer import LayerPlanner
from agents.cbs.params import TeamParams
from agents.cbs.planner import AgentTask
from agents.cbs.profiles import PROFILES, resolve_profile
from agents.cbs.smoothing import path_length
from hetswarm_marl.scenarios.spec import ScenarioSpec, surface_distance
from hetswarm_marl.scenarios.suites import get_suite
from hetswarm_marl.scenarios.team import expand_team

log = logging.getLogger(__name__)

HEADER = (
    "scenario",
    "layer",
    "agent",
    "res m",
    "margin m",
    "plan ms",
    "grid path m",
    "tracked path m",
    "grid clear m",
    "tracked clear m",
)


def clearance(spec: ScenarioSpec, points: np.ndarray, layer: str, step: float = 0.02) -> float:
    """Smallest centre-to-surface distance (m) from the polyline ``points`` (sampled every
    ``step`` m) to the obstacles the layer must avoid (rovers: all; drones: tall)."""
    obstacles = [ob for ob in spec.obstacles if layer == "ground" or ob.kind == "tall"]
    if not obstacles:
        return math.inf
    pts = [points[0, :2]]
    for a, b in zip(points[:-1, :2], points[1:, :2], strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        pts.extend(a + (b - a) * k / n for k in range(1, n + 1))
    return min(surface_distance(ob, (float(p[0]), float(p[1]))) for ob in obstacles for p in pts)


def bench_scenario(
    spec: ScenarioSpec, n_drones: int, n_rovers: int, params: TeamParams
) -> list[tuple]:
    """One row per agent: see ``HEADER``."""
    spec = expand_team(spec, n_drones, n_rovers)
    h = spec.flight_height_m
    layers = {
        "ground": (
            [AgentTask(f"rover_{i}", a.start, a.goal) for i, a in enumerate(spec.rovers)],
            params.rover_separation_m,
        ),
        "air": (
            [
                AgentTask(f"drone_{i}", (*a.start, h), (*a.goal, h))
                for i, a in enumerate(spec.drones)
            ],
            params.drone_separation_m,
        ),
    }
    rows = []
    for layer, (tasks, sep) in layers.items():
        lp = params.layer(sep)
        t0 = time.perf_counter()
        planner = LayerPlanner(spec, layer, tasks, lp)
        ms = (time.perf_counter() - t0) * 1e3
        plan = planner.last_plan
        for task in tasks:
            grid_path = np.asarray(plan.paths[task.name])
            tracked = planner.routes[task.name].line.points
            rows.append(
                (
                    spec.name,
                    layer,
                    task.name,
                    params.grid.resolution,
                    planner.margin,
                    ms,
                    path_length(grid_path),
                    path_length(tracked),
                    clearance(spec, grid_path, layer),
                    clearance(spec, tracked, layer),
                )
            )
    return rows


def format_table(rows: list[tuple]) -> str:
    cells = [HEADER] + [
        (r[0], r[1], r[2], f"{r[3]:g}", f"{r[4]:.2f}", f"{r[5]:.0f}", *(f"{v:.2f}" for v in r[6:]))
        for r in rows
    ]
    widths = [max(len(str(c[k])) for c in cells) for k in range(len(HEADER))]
    lines = [" | ".join(str(c[k]).ljust(widths[k]) for k in range(len(HEADER))) for c in cells]
    lines.insert(1, "-+-".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="paper-static")
    ap.add_argument("--profile", choices=PROFILES, default="default")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a parameter by dotted name, e.g. grid.resolution=0.05 (repeatable)",
    )
    ap.add_argument("--drones", type=int, default=1)
    ap.add_argument("--rovers", type=int, default=1)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        params = resolve_profile(args.profile, dict(_assignment(a) for a in args.set))
    except ValueError as exc:
        ap.error(str(exc))
    rows = []
    for spec in get_suite(args.suite):
        rows.extend(bench_scenario(spec, args.drones, args.rovers, params))
    log.info("%s", format_table(rows))


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep:
        raise ValueError(f"--set expects NAME=VALUE, got {text!r}")
    return name.strip(), value


if __name__ == "__main__":
    main()
