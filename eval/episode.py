"""Run one episode on a (reused) env, record its trajectory and compute its metrics."""

from __future__ import annotations

import io
import json
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eval.policies import build_team, no_plan_errors
from eval.tasks import EpisodeTask
from hetswarm_marl.metrics import Trajectory, episode_metrics
from hetswarm_marl.scenarios.loader import scenario_from_dict, scenario_to_dict
from hetswarm_marl.scenarios.spec import ScenarioSpec

log = logging.getLogger(__name__)

PLAN_ATTR = "planned_position"
"""Optional policy attribute: the (x, y) the policy planned for its agent at the last step."""


class Recorder:
    """Per-step positions, contact labels and planned positions of every agent."""

    def __init__(self, agents: list[str], team: dict[str, Any]):
        self.agents = agents
        self.times: list[float] = []
        self.pos: dict[str, list] = {a: [] for a in agents}
        self.hits: dict[str, list] = {a: [] for a in agents}
        self.planners = {a: p for a, p in team.items() if hasattr(p, PLAN_ATTR)}
        self.plans: dict[str, list] = {a: [] for a in self.planners}

    def add(self, infos: dict[str, dict]) -> None:
        self.times.append(float(infos[self.agents[0]]["t"]))
        for a in self.agents:
            self.pos[a].append(np.asarray(infos[a]["position"], float))
            self.hits[a].append(infos[a]["collided_with"])
        for a, policy in self.planners.items():
            plan = getattr(policy, PLAN_ATTR, None)
            self.plans[a].append((math.nan, math.nan) if plan is None else tuple(plan)[:2])

    def trajectory(self, env: Any, reason: str | None) -> Trajectory:
        spec = env.scenario
        goals = [g.goal for g in spec.drones] + [g.goal for g in spec.rovers]
        return Trajectory(
            times=np.asarray(self.times),
            positions={a: np.asarray(self.pos[a]) for a in self.agents},
            obstacles=spec.obstacles,
            leaders={a: env.leader_of(a) for a in self.agents if a.startswith("rover")},
            collided_with=self.hits,
            termination_reason=reason,
            planned={a: np.asarray(v, float) for a, v in self.plans.items()},
            goals=dict(zip(env.possible_agents, goals, strict=True)),
            goal_tolerance_m=spec.goal_tolerance_m,
        )


def play(env: Any, task: EpisodeTask, frame_hook=None) -> tuple[Trajectory | None, str | None]:
    """Run the episode; returns its trajectory and termination reason (``None`` trajectory and
    ``"no_plan"`` when the policy found no plan for the scenario)."""
    obs, infos = env.reset(seed=task.seed, options={"scenario": task.scenario})
    try:
        team = build_team(env, dict(task.policies), env.scenario, task.seed)
    except no_plan_errors() as exc:
        log.warning("%s: no plan (%s)", task.key, exc)
        return None, "no_plan"
    for policy in team.values():
        policy.reset()
    rec = Recorder(list(env.possible_agents), team)
    rec.add(infos)
    reason = None
    while env.agents:
        actions = {a: team[a].predict(obs[a], deterministic=True)[0] for a in env.agents}
        obs, _, _, _, infos = env.step(actions)
        rec.add(infos)
        reason = infos[rec.agents[0]]["termination_reason"]
        if frame_hook is not None:
            frame_hook(env)
    return rec.trajectory(env, reason), reason


def base_record(task: EpisodeTask) -> dict[str, Any]:
    spec = task.scenario
    return {
        "key": task.key,
        "suite": task.suite,
        "index": task.index,
        "scenario": spec.name,
        "family": spec.family,
        "speed_ratio": spec.speed_ratio,
        "seed": task.seed,
        "run_seed": task.run_seed,
        "policies": task.policies_key,
    }


@dataclass(frozen=True)
class EpisodeResult:
    """A finished episode: its record (JSON-ready, deterministic: no wall-clock values) and its
    trajectory as ``.npz`` bytes (None if it never started)."""

    record: dict[str, Any]
    trajectory: bytes | None


def run_task(env: Any, task: EpisodeTask) -> EpisodeResult:
    """Play ``task`` on ``env`` and measure it."""
    traj, reason = play(env, task)
    record = base_record(task)
    if traj is None:
        record |= {"success": False, "termination_reason": reason, "steps": 0}
        return EpisodeResult(record, None)
    record |= {"steps": len(traj.times) - 1, **episode_metrics(traj)}
    record["trajectory"] = (Path("trajectories") / task.trajectory_name).as_posix()
    data = trajectory_bytes(traj, env.scenario)
    return EpisodeResult({k: _plain(v) for k, v in record.items()}, data)


def trajectory_bytes(traj: Trajectory, scenario: ScenarioSpec) -> bytes:
    """The trajectory and its (team-expanded) scenario as compressed ``.npz`` bytes."""
    arrays = {
        "times": traj.times,
        "scenario": np.array(json.dumps(scenario_to_dict(scenario))),
        "reason": np.array(traj.termination_reason or ""),
    }
    for a, p in traj.positions.items():
        arrays[f"pos__{a}"] = p
        arrays[f"hit__{a}"] = np.array([h or "" for h in traj.collided_with[a]])
    for a, p in traj.planned.items():
        arrays[f"plan__{a}"] = p
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def save_result(result: EpisodeResult, out_dir: Path) -> None:
    """Write the result's trajectory file atomically (the record is written by the caller)."""
    if result.trajectory is None:
        return
    path = Path(out_dir) / result.record["trajectory"]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    tmp.write_bytes(result.trajectory)
    os.replace(tmp, path)


def load_trajectory(path: Path) -> tuple[Trajectory, ScenarioSpec]:
    """Read a saved trajectory and its scenario."""
    with np.load(path) as z:
        spec = scenario_from_dict(json.loads(str(z["scenario"])))
        agents = [k[5:] for k in z.files if k.startswith("pos__")]
        goals = [g.goal for g in spec.drones] + [g.goal for g in spec.rovers]
        traj = Trajectory(
            times=z["times"],
            positions={a: z[f"pos__{a}"] for a in agents},
            obstacles=spec.obstacles,
            leaders=default_leaders(agents),
            collided_with={a: [h or None for h in z[f"hit__{a}"].tolist()] for a in agents},
            termination_reason=str(z["reason"]) or None,
            planned={k[6:]: z[k] for k in z.files if k.startswith("plan__")},
            goals=dict(zip(agents, goals, strict=False)),  # saved in possible_agents order
            goal_tolerance_m=spec.goal_tolerance_m,
        )
    return traj, spec


def default_leaders(agents: list[str]) -> dict[str, str]:
    """rover i follows drone i mod n_drones (the env's rule)."""
    drones = sorted((a for a in agents if a.startswith("drone")), key=_index)
    rovers = [a for a in agents if a.startswith("rover")]
    if not drones:
        return {}
    return {r: drones[_index(r) % len(drones)] for r in rovers}


def _index(agent: str) -> int:
    return int(agent.rsplit("_", 1)[1])


def _plain(v: Any) -> Any:
    """JSON-ready value: numpy scalars to Python, non-finite floats to None."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
