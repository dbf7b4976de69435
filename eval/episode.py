"""Run one episode on a (reused) env, record its trajectory and compute its metrics."""

from __future__ import annotations

import io
import json
import logging
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from agents.base import Policy
from agents.model_stats import check_entry_sizes
from eval.policies import build_team, no_plan_errors
from eval.store import check_regular_file
from eval.tasks import EpisodeTask
from hetswarm_marl.envs.infos import collision_kind_name, termination_reason_name
from hetswarm_marl.metrics import (
    Footprint,
    Trajectory,
    drone_footprint,
    episode_metrics,
    rover_footprint,
)
from hetswarm_marl.scenarios.loader import scenario_from_dict, scenario_to_dict
from hetswarm_marl.scenarios.spec import ScenarioSpec

log = logging.getLogger(__name__)

DIAGNOSTICS_ATTR = "diagnostics"
"""Optional policy attribute: a dict of floats describing the last single-observation predict
(the expert's ``planned_x``/``planned_y``, ``link_state``, ...), recorded per step."""
PLAN_KEYS = ("planned_x", "planned_y")
"""Diagnostics that give the position the policy planned for its agent."""
HEADING_FIELD = "heading"
"""Observation field (cos, sin of the yaw) whose value gives an agent's recorded heading."""


def footprints_of(env: Any) -> dict[str, Footprint]:
    """Every agent's collision footprint, from the env's vehicle parameters."""
    rover, drone = rover_footprint(env.config.rover), drone_footprint(env.config.drone)
    return {a: drone if a.startswith("drone") else rover for a in env.possible_agents}


class Recorder:
    """Per-sample positions, headings, contact labels and policy diagnostics of every agent
    (the env's numeric infos decoded: contact labels are names such as ``"tall"``, or None).

    Sample ``k`` is the state after step ``k`` (0: the reset); the diagnostics of sample ``k``
    come from the predict on its observation, so the last sample has none (NaN)."""

    def __init__(
        self, agents: list[str], team: dict[str, Any], layouts: dict[str, Any] | None = None
    ):
        self.agents = agents
        self.times: list[float] = []
        self.pos: dict[str, list] = {a: [] for a in agents}
        self.hits: dict[str, list] = {a: [] for a in agents}
        self.heading_at = {
            a: lay.slices[HEADING_FIELD].start
            for a, lay in (layouts or {}).items()
            if HEADING_FIELD in lay.slices
        }
        self.yaw: dict[str, list] = {a: [] for a in self.heading_at}
        self.reporters = {a: p for a, p in team.items() if hasattr(p, DIAGNOSTICS_ATTR)}
        self.diag: dict[str, list[dict[str, float]]] = {a: [] for a in self.reporters}

    def add(self, infos: dict[str, dict], obs: dict[str, np.ndarray] | None = None) -> None:
        """Record the sample after a step (or the reset) from its infos and observations."""
        self.times.append(float(infos[self.agents[0]]["t"]))
        for a in self.agents:
            self.pos[a].append(np.asarray(infos[a]["position"], float))
            self.hits[a].append(collision_kind_name(infos[a]["collided_with"]))
        for a, start in self.heading_at.items():
            o = None if obs is None else obs.get(a)
            yaw = math.nan if o is None else math.atan2(float(o[start + 1]), float(o[start]))
            self.yaw[a].append(yaw)

    def add_diagnostics(self) -> None:
        """Record the policies' diagnostics of the current sample (call after the predicts)."""
        k = len(self.times) - 1
        for a, policy in self.reporters.items():
            values = diagnostics_of(a, getattr(policy, DIAGNOSTICS_ATTR))
            rows = self.diag[a]
            rows.extend({} for _ in range(k - len(rows)))
            rows.append(values)

    def diagnostics(self) -> dict[str, dict[str, np.ndarray]]:
        """agent -> name -> (T,) values (NaN where the policy reported none)."""
        out: dict[str, dict[str, np.ndarray]] = {}
        n = len(self.times)
        for a, rows in self.diag.items():
            names = list(dict.fromkeys(k for row in rows for k in row))
            arrays = {k: np.full(n, np.nan) for k in names}
            for i, row in enumerate(rows[:n]):
                for k, v in row.items():
                    arrays[k][i] = v
            if arrays:
                out[a] = arrays
        return out

    def trajectory(self, env: Any, reason: str | None) -> Trajectory:
        spec = env.scenario
        goals = [g.goal for g in spec.drones] + [g.goal for g in spec.rovers]
        diagnostics = self.diagnostics()
        return Trajectory(
            times=np.asarray(self.times),
            positions={a: np.asarray(self.pos[a]) for a in self.agents},
            obstacles=spec.obstacles,
            leaders={a: env.leader_of(a) for a in self.agents if a.startswith("rover")},
            collided_with=self.hits,
            termination_reason=reason,
            planned=planned_from(diagnostics),
            goals=dict(zip(env.possible_agents, goals, strict=True)),
            goal_tolerance_m=spec.goal_tolerance_m,
            headings={a: np.asarray(v, float) for a, v in self.yaw.items()},
            diagnostics=diagnostics,
            footprints=footprints_of(env),
        )


def diagnostics_of(agent: str, values: Any) -> dict[str, float]:
    """A policy's diagnostics as {name: float}; ``TypeError`` naming the agent otherwise."""
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise TypeError(
            f"{agent}: policy.diagnostics must be a dict of floats, got {type(values).__name__}"
        )
    out = {}
    for k, v in values.items():
        try:
            out[str(k)] = float(v)
        except (TypeError, ValueError):
            raise TypeError(
                f"{agent}: policy.diagnostics[{k!r}] must be a number, got {v!r:.80}"
            ) from None
    return out


def planned_from(diagnostics: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """agent -> (T, 2) planned positions, for the agents whose diagnostics give them."""
    return {
        a: np.column_stack([d[k] for k in PLAN_KEYS])
        for a, d in diagnostics.items()
        if all(k in d for k in PLAN_KEYS)
    }


class Playout(NamedTuple):
    """What ``play`` returns: the trajectory (None when the policy found no plan), the
    termination reason and the team return (the env's rewards summed over agents and steps)."""

    trajectory: Trajectory | None
    reason: str | None
    team_return: float


def team_for(
    env: Any, task: EpisodeTask, given: Mapping[str, Policy] | None = None
) -> dict[str, Policy]:
    """The episode's team (call after ``env.reset``): each agent's SPEC built by
    ``eval.policies.build_team``, except the agents in ``given``, whose policy objects stand in
    (e.g. a model being trained: it has no path yet). ``given`` policies are reset with the
    others at the start of the episode, never rebuilt."""
    given = given or {}
    unknown = sorted(set(given) - {a for a, _ in task.policies})
    if unknown:
        raise ValueError(f"given policies for {unknown}: not agents of the task")
    # a given agent's SPEC is not built (a placeholder keeps the others' random seeds)
    specs = {a: ("zero" if a in given else s) for a, s in task.policies}
    return build_team(env, specs, env.scenario, task.seed) | dict(given)


def play(
    env: Any,
    task: EpisodeTask,
    frame_hook=None,
    given: Mapping[str, Policy] | None = None,
) -> Playout:
    """Run the episode (``given``: see ``team_for``); the trajectory is None and the reason
    ``"no_plan"`` when the policy found no plan for the scenario."""
    obs, infos = env.reset(seed=task.seed, options={"scenario": task.scenario})
    try:
        team = team_for(env, task, given)
    except no_plan_errors() as exc:
        log.warning("%s: no plan (%s)", task.key, exc)
        return Playout(None, "no_plan", 0.0)
    for policy in team.values():
        policy.reset()
    agents = list(env.possible_agents)
    rec = Recorder(agents, team, {a: env.obs_layout(a) for a in agents})
    rec.add(infos, obs)
    reason, total = None, 0.0
    while env.agents:
        actions = {a: team[a].predict(obs[a], deterministic=True)[0] for a in env.agents}
        rec.add_diagnostics()
        obs, rewards, _, _, infos = env.step(actions)
        total += float(sum(rewards.values()))
        rec.add(infos, obs)
        reason = termination_reason_name(infos[rec.agents[0]]["termination_reason"])
        if frame_hook is not None:
            frame_hook(env)
    return Playout(rec.trajectory(env, reason), reason, total)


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


def run_task(
    env: Any,
    task: EpisodeTask,
    given: Mapping[str, Policy] | None = None,
    keep_trajectory: bool = True,
) -> EpisodeResult:
    """Play ``task`` on ``env`` and measure it (``given``: see ``team_for``). Without
    ``keep_trajectory`` the record names no trajectory file and none is encoded."""
    traj, reason, team_return = play(env, task, given=given)
    record = base_record(task)
    if traj is None:
        record |= {"success": False, "termination_reason": reason, "steps": 0, "team_return": 0.0}
        return EpisodeResult(record, None)
    record |= {"steps": len(traj.times) - 1, "team_return": team_return, **episode_metrics(traj)}
    if not keep_trajectory:
        return EpisodeResult({k: _plain(v) for k, v in record.items()}, None)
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
    for a, yaw in traj.headings.items():
        arrays[f"yaw__{a}"] = yaw
    for a, values in traj.diagnostics.items():
        for name, v in values.items():
            arrays[f"diag__{a}__{name}"] = v
    if traj.footprints:
        shapes = {a: f.to_dict() for a, f in traj.footprints.items()}
        arrays["footprints"] = np.array(json.dumps(shapes))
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


MAX_TRAJECTORY_ENTRY_BYTES = 256 << 20
"""The most bytes one array of a trajectory ``.npz`` may unpack to (a 60 s episode's positions
are 70 kB; 256 MiB is a 10-day episode at 48 Hz): a larger entry, a zip bomb in a damaged or
hostile run folder, is refused from the zip's directory before it is decompressed."""


def load_trajectory(path: Path) -> tuple[Trajectory, ScenarioSpec]:
    """Read a saved trajectory and its scenario (files from before headings, diagnostics and
    footprints were recorded load without them). ``ValueError`` naming the file if it is no
    regular file, an entry would unpack beyond ``MAX_TRAJECTORY_ENTRY_BYTES``, holds objects
    (never unpickled) or lacks a field."""
    try:
        check_regular_file(path, "trajectory")
        check_entry_sizes(path, MAX_TRAJECTORY_ENTRY_BYTES)
        return _read_trajectory(path)
    except Exception as exc:  # zipfile, numpy, JSON and scenario errors alike
        raise ValueError(f"cannot read trajectory {path}: {type(exc).__name__}: {exc}") from exc


def _read_trajectory(path: Path) -> tuple[Trajectory, ScenarioSpec]:
    with np.load(path, allow_pickle=False) as z:
        spec = scenario_from_dict(json.loads(str(z["scenario"])))
        agents = [k[5:] for k in z.files if k.startswith("pos__")]
        goals = [g.goal for g in spec.drones] + [g.goal for g in spec.rovers]
        diagnostics: dict[str, dict[str, np.ndarray]] = {}
        for k in z.files:
            if k.startswith("diag__"):
                agent, _, name = k[6:].partition("__")
                diagnostics.setdefault(agent, {})[name] = z[k]
        planned = {k[6:]: z[k] for k in z.files if k.startswith("plan__")}
        shapes = json.loads(str(z["footprints"])) if "footprints" in z.files else {}
        traj = Trajectory(
            times=z["times"],
            positions={a: z[f"pos__{a}"] for a in agents},
            obstacles=spec.obstacles,
            leaders=default_leaders(agents),
            collided_with={a: [h or None for h in z[f"hit__{a}"].tolist()] for a in agents},
            termination_reason=str(z["reason"]) or None,
            planned=planned | planned_from(diagnostics),
            goals=dict(zip(agents, goals, strict=False)),  # saved in possible_agents order
            goal_tolerance_m=spec.goal_tolerance_m,
            headings={k[5:]: z[k] for k in z.files if k.startswith("yaw__")},
            diagnostics=diagnostics,
            footprints={a: Footprint.from_dict(d) for a, d in shapes.items()},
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
