"""BatchStepper: one control step of every world, the vector env's ``step`` body.

It reads as the scalar ``HetSwarmParallelEnv.step``: validate, command (batched
controllers), PyBullet pass (``physics.advance``), snapshot (``snapshot``), outcome and
rewards (``outcome``), observations (``observe``) and infos, each over all worlds at once.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hetswarm_marl.envs.actions import numeric_array
from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.envs.vector import observe, physics
from hetswarm_marl.envs.vector import outcome as out_lib
from hetswarm_marl.envs.vector.control import ALL, DroneControl, RoverControl
from hetswarm_marl.envs.vector.snapshot import Snapshot, take_snapshot
from hetswarm_marl.envs.vector.worlds import TableRows, WorldTables


def validate_actions(
    actions: Mapping[str, Any], agents: list[str], env: Any, n: int
) -> dict[str, np.ndarray]:
    """Keys, (n, act_dim) shapes and finiteness checked (before anything reaches PyBullet),
    values clipped into ``Box(-1, 1)``; float64 (n, act_dim) per agent."""
    if not isinstance(actions, Mapping):
        raise TypeError(f"actions must be a dict agent -> array, got {type(actions).__name__}")
    missing = sorted(set(agents) - set(actions))
    unknown = sorted(set(actions) - set(agents), key=repr)
    if missing or unknown:
        raise KeyError(
            f"action keys must be the agents {agents}: missing {missing}, unknown {unknown}"
        )
    out = {}
    for a in agents:
        space = env.action_space(a)
        act = numeric_array(actions[a], f"actions[{a!r}]").astype(np.float64)
        if act.shape != (n, *space.shape):
            raise ValueError(
                f"actions[{a!r}] has shape {act.shape}; expected {(n, *space.shape)} "
                "(num_envs x action size)"
            )
        if not np.isfinite(act).all():
            bad = ~np.isfinite(act).all(axis=1)
            raise ValueError(
                f"actions[{a!r}] contains NaN or inf in world(s) {np.flatnonzero(bad).tolist()}"
            )
        out[a] = np.clip(act, space.low, space.high)
    return out


class BatchStepper:
    """Controllers, world tables and the last snapshot's state of ``n`` worlds built like
    ``env`` (a ``HetSwarmParallelEnv``; all worlds share its config)."""

    def __init__(self, env: Any, n: int):
        cfg = self.cfg = env.config
        nd, nr = cfg.n_drones, cfg.n_rovers
        self.nd, self.nr = nd, nr
        self.drone_ids, self.rover_ids = list(env.drone_ids), list(env.rover_ids)
        self.tables = WorldTables(n, nd, nr)
        self.drones = DroneControl(n, nd, cfg.drone)
        self.rovers = RoverControl(n, nr, cfg.rover)
        self.layouts = {a: env.obs_layout(a) for a in env.possible_agents}
        self.pad_dist = env._pad_dist
        self.leaders = [j % nd for j in range(nr)]
        self.mates = [[j for j in range(nd) if j != i] for i in range(nd)] + [
            [nd + m for m in range(nr) if m != j] for j in range(nr)
        ]
        self.dt_ctrl = 1.0 / cfg.sim.ctrl_hz
        self.dt_sim = 1.0 / cfg.sim.sim_hz
        self.substeps = cfg.sim.substeps
        a = nd + nr
        self.state = (
            np.zeros((n, a, 3)),
            np.zeros((n, a, 4)),
            np.zeros((n, a, 3)),
            np.zeros((n, a, 3)),
        )
        self.rover_cs = np.zeros((n, nr, 2))

    def load(self, w: int, env: Any) -> None:
        """Row ``w`` from ``env`` right after its reset (scenario, controllers, state)."""
        self.tables.load(w, env)
        self.drones.load(w, env.drones)
        self.rovers.load(w, env.rovers)
        for k, arr in enumerate(self.state):
            arr[w] = [st[k] for st in env._states]
        yaw = ex.yaw_of(self.state[1][w, self.nd :])
        self.rover_cs[w] = np.stack([ex.cos(yaw), ex.sin(yaw)], axis=-1)

    # ------------------------------------------------------------------ step
    def step(self, acts: dict[str, np.ndarray], active: np.ndarray | None = None):
        """Advance every world, or only the ``active`` ones (an index array); returns their
        (obs, rewards (W', A), reason codes (W',), infos)."""
        t = self.tables
        rows = ALL if active is None else active
        worlds = list(range(t.n_worlds)) if active is None else active.tolist()
        self._command({a: v[rows] for a, v in acts.items()}, rows)
        steps = t.steps.copy()
        steps[rows] += 1
        t_next = steps * self.substeps * self.dt_sim  # idle worlds: their time as it is
        poses = self._move_obstacles(t_next)
        states = physics.advance(
            t,
            worlds,
            self.drones.thrust[rows],
            self.drones.torque[rows],
            self.rovers.wheels[rows],
            self.cfg.rover.wheel_force,
            poses,
            self.substeps,
        )
        t.steps, t.t = steps, t_next
        view = t if active is None else t.rows(active)
        snap = take_snapshot(view, states, self.leaders)
        for full, part in zip(self.state, snap.state, strict=True):
            full[rows] = part
        self.rover_cs[rows] = snap.rover_cs
        outcome = out_lib.team_outcome(snap, self.cfg.link_break_m)
        rew = out_lib.rewards(snap, t.prev_goal_dist[rows], outcome, self.nd, self.cfg.reward)
        truncated = (outcome == 0) & (view.steps >= view.max_steps)
        reason = np.where(truncated, out_lib.TIME_LIMIT, outcome)
        obs = self.observations(snap, view)
        team = out_lib.team_infos(snap, view.t, reason, self.pad_dist)
        infos = {
            a: out_lib.agent_infos(team, i) for i, a in enumerate(self.drone_ids + self.rover_ids)
        }
        t.prev_goal_dist[rows] = snap.goal_dist
        return obs, rew, reason, infos

    def _move_obstacles(self, t_next: np.ndarray) -> np.ndarray | None:
        """Moving obstacles, in one evaluation: their analytic centres and velocities at
        each world's next time ``t_next`` (into the tables, for the snapshot) and the centres
        their bodies take during the step (returned for ``physics.advance``: at the control
        step's mid-time, or at every substep)."""
        t, motion = self.tables, self.tables.motion
        if not len(motion):
            return None
        n_sub, dt = self.substeps, self.dt_sim
        if self.cfg.sim.obstacle_update == "substep":
            times = [t.t + k * dt for k in range(1, n_sub + 1)]
        else:
            times = [t.t + 0.5 * n_sub * dt]
        pos, vel = motion.at(np.stack([*times, t_next]))
        t.centres[motion.world, motion.slot] = pos[-1]
        t.velocities[motion.world, motion.slot] = vel[-1]
        return pos[:-1] if len(times) > 1 else pos[0]

    def _command(self, acts: dict[str, np.ndarray], rows) -> None:
        """``actions.apply_actions`` for every vehicle of the worlds ``rows``."""
        dp, rp = self.cfg.drone, self.cfg.rover
        da, ra = _stack(acts, self.drone_ids), _stack(acts, self.rover_ids)
        pos, quat, vel, ang = (s[rows] for s in self.state)
        nd = self.nd
        if self.cfg.action_mode == "low_level":
            h, m = dp.hover_rpm, dp.max_rpm
            self.drones.command_rpm(h + da * np.where(da >= 0, m - h, h), quat[:, :nd], rows)
            w = rp.max_speed / rp.wheel_radius
            self.rovers.command_wheels(ra[..., 0] * w, ra[..., 1] * w, rows)
            return
        scale = np.array([dp.max_speed_xy, dp.max_speed_xy, dp.max_speed_z])
        d_state = (pos[:, :nd], quat[:, :nd], vel[:, :nd], ang[:, :nd])
        self.drones.command_velocity(da * scale, d_state, self.dt_ctrl, rows)
        self.rovers.command(
            ra[..., 0] * rp.max_speed,
            ra[..., 1] * rp.max_yaw_rate,
            self.rover_cs[rows],
            vel[:, nd:],
            ang[:, nd:],
            self.dt_ctrl,
            rows,
        )

    def observations(self, snap: Snapshot, t: WorldTables | TableRows) -> dict[str, np.ndarray]:
        """Every agent's observation in the worlds of ``t`` (all, or some rows)."""
        k, pad = self.cfg.obs.k_obstacles, self.pad_dist
        left = observe.time_left(t)
        nd, nr = self.nd, self.nr
        rows = observe.obstacle_rows(snap, t, k, pad)
        out = {}
        for i, a in enumerate(self.drone_ids):
            mates = observe.mate_rows(snap, i, self.mates[i], max(1, nd - 1), 3)
            out[a] = observe.drone_obs(self.layouts[a], snap, i, t.goals, rows[:, i], mates, left)
        for j, a in enumerate(self.rover_ids):
            i = nd + j
            mates = observe.mate_rows(snap, i, self.mates[i], max(1, nr - 1), 2)
            out[a] = observe.rover_obs(
                self.layouts[a], snap, i, j, self.leaders[j], t.goals, rows[:, i], mates, left
            )
        return out


def _stack(acts: dict[str, np.ndarray], agents: list[str]) -> np.ndarray:
    """(W, n_agents, dim) actions of ``agents`` (a view for a single agent)."""
    if len(agents) == 1:
        return acts[agents[0]][:, None, :]
    return np.stack([acts[a] for a in agents], axis=1)
