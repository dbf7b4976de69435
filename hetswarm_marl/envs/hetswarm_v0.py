"""hetswarm_v0: a drone leader and a rover follower cross an obstacle field together.

Documentation card
==================

Agents
    ``drone_0 .. drone_{n_drones-1}`` (quadrotors, leaders) and ``rover_0 .. rover_{n_rovers-1}``
    (differential-drive ground robots, followers); rover ``i`` follows drone ``i mod n_drones``.
    Defaults: one of each. Agents collide with obstacles, the ground (drones) and each other.

Physics
    PyBullet, 240 Hz physics, 48 Hz control (``sim.sim_hz``, ``sim.ctrl_hz``; the latter must
    divide the former). Quadrotor: CF2X-class rigid body, four rotor thrusts ``kf w^2`` and drag
    torques ``km w^2`` applied every substep, cascaded PID flight controller. Rover: own URDF,
    sphere wheels, PI drive controller. Obstacles: ``tall`` (block both) and ``low`` (0.3 m,
    block rovers only), static or moving (linear, circular, waypoint patrol; pure functions of t).

Action spaces (``Box(-1, 1, float32)``, out-of-range values are clipped)
    ``action_mode="velocity"`` (default): drone ``(vx, vy, vz)`` world-frame velocity setpoint
    in units of ``drone.max_speed_xy`` (1 m/s) and ``drone.max_speed_z`` (0.5 m/s), tracked by the
    onboard controller (a zero action holds position); rover ``(v, w)`` forward speed in units of
    ``rover.max_speed`` (0.8 m/s) and yaw rate in units of ``rover.max_yaw_rate`` (2 rad/s).
    ``action_mode="low_level"``: drone four motor speeds (0 = hover rpm, +1 = max, -1 = stopped);
    rover two wheel speeds (left, right) in units of ``max_speed / wheel_radius``.

Observation spaces (float32 ``Box``; named layouts, ``env.obs_layout(agent).unpack(obs)``)
    drone: ``position`` (3, m), ``velocity`` (3, m/s), ``goal_rel`` (3, m), ``obstacles``
    (K x 8: nearest *tall* obstacles, see ``hetswarm_marl.envs.layout``), ``teammates``
    (other drones: dx, dy, dz, vx, vy, vz, valid), ``time_left_frac``.
    rover: ``position`` (2), ``heading`` (cos, sin), ``velocity`` (2), ``speed``, ``yaw_rate``,
    ``goal_rel`` (2), ``leader_rel`` (3), ``leader_vel`` (3), ``obstacles`` (K x 8: tall *and*
    low), ``teammates`` (other rovers: dx, dy, vx, vy, valid), ``time_left_frac``.
    ``state()``: all observations concatenated in ``possible_agents`` order.

Reward (weights in ``RewardConfig``)
    r_i = progress * (d_goal_i(t-1) - d_goal_i(t)) + time
          + collision * [agent i collided or left the arena]
          + goal * [all agents at their goals]
          + link * max(0, |p_rover - p_leader| - link_slack_m)      (rovers only)

Termination and truncation (shared by the team)
    terminated: "goal" (every agent within ``goal_tolerance_m``), "collision", "out_of_arena",
    "link_broken" (only with ``link_break_m``). truncated: "time_limit" (``time_limit_s``).
    Never both. ``infos[agent]["termination_reason"]`` says which, as an int code.

Infos (numbers only, the same keys ``hetswarm_marl.INFO_KEYS`` at reset and at every step)
    ``termination_reason``: code, ``hetswarm_marl.TERMINATION_REASONS[code]`` is its name
    (0 ``None``: the episode goes on, 1 goal, 2 collision, 3 out_of_arena, 4 link_broken,
    5 time_limit); ``collided_with``: code of what the agent touched this step,
    ``hetswarm_marl.COLLISION_KINDS[code]`` (0 ``None``: nothing, 1 tall, 2 low, 3 drone,
    4 rover, 5 ground); ``hetswarm_marl.termination_reason_name(code)`` and
    ``collision_kind_name(code)`` decode them (ValueError for an unknown code).
    ``t`` (s); ``position``, ``velocity`` ((3,) float arrays, m, m/s); ``goal_distance`` (m);
    ``at_goal`` (0/1); ``min_clearance`` (centre-to-surface, m, to the nearest obstacle the agent
    must avoid; with none, the arena diagonal + 1 m and ``clearance_valid`` 0, else 1);
    ``link_length`` (rover-to-leader planar distance, m; 0.0 for drones, which have no leader,
    with ``link_valid`` 0, else 1). Every value is finite.

Arguments (``EnvConfig``)
    scenario: family ("static", "dynamic" (default), "failure": a new layout per reset), a
    builtin name, a YAML/JSON file, a ``ScenarioSpec`` or a ``GeneratorConfig``;
    n_drones, n_rovers; action_mode; render_mode (None, "rgb_array", "human" -- needs a display);
    link_break_m; max_cycles (cap on steps per episode, below the scenario's time limit;
    PettingZoo's name); sim, drone, rover, obs, reward (dataclasses or dicts).

Vector version
    ``hetswarm_marl.vector_env(num_envs=N, **arguments above)``: N worlds in one process,
    batched (dict of (N, ...) arrays per agent, Gymnasium ``SAME_STEP`` autoreset), world i
    bit-identical to this env reset with ``seed + i``; see ``hetswarm_marl.envs.vector.env``.
    ``hetswarm_marl.subproc_vector_env(num_envs=N, num_workers=K, ...)``: the same, the worlds
    split over K worker processes (``hetswarm_marl.envs.vector.subproc``).

Version history
    v0: first release.
    v0 (update 1): infos are numeric with fixed keys (integer codes for termination reason
        and collision kind, sentinels with validity flags); vehicle bodies are built from their
        parameters; arguments and scenario files are validated for type, finiteness and range.
    v0 (update 2): ``vector_env``, the batched N-world version (same numerics).
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from hetswarm_marl.envs.actions import validate_actions
from hetswarm_marl.envs.parallel_env import HetSwarmParallelEnv


def parallel_env(**kwargs) -> HetSwarmParallelEnv:
    """The ParallelEnv (keyword arguments: see the card above)."""
    return HetSwarmParallelEnv(**kwargs)


class HetSwarmAECEnv(parallel_to_aec_wrapper):
    """PettingZoo's conversion of the parallel env, with each agent's action checked at its
    own ``step`` (shape, numbers, finiteness: the parallel env's ``validate_actions``) before it
    is buffered: a bad action raises ``ValueError`` naming that agent, is not kept, and the
    same agent is still to act. A done agent's step takes ``None`` only."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            if action is not None:
                raise ValueError(
                    f"{agent!r} is done (terminated or truncated): its step takes None, got "
                    f"{type(action).__name__}"
                )
            return super().step(None)
        if action is None:
            raise ValueError(
                f"action of {agent!r} is None; a live agent needs an action of shape "
                f"{self.env.action_space(agent).shape} (None is for agents that are done)"
            )
        checked = validate_actions({agent: action}, [agent], self.env.action_spaces)[agent]
        return super().step(checked)

    def observe(self, agent: str) -> Any:
        """``agent``'s latest observation; ``KeyError`` naming the agents for another name (or
        before ``reset``)."""
        if agent not in self.possible_agents:
            raise KeyError(f"{agent!r} is no agent of this env; agents are {self.possible_agents}")
        if agent not in getattr(self, "_observations", {}):
            raise KeyError(f"no observation of {agent!r} yet: call reset() first")
        return super().observe(agent)


def raw_env(**kwargs):
    """The AEC version: PettingZoo's conversion (``HetSwarmAECEnv``), order enforced."""
    return OrderEnforcingWrapper(HetSwarmAECEnv(parallel_env(**kwargs)))


env = raw_env
