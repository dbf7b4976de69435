"""HetSwarmParallelEnv: the PettingZoo ParallelEnv (documentation card: ``hetswarm_v0``)."""

from __future__ import annotations

import contextlib
import logging
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs import observations as obs_lib
from hetswarm_marl.envs.actions import apply_actions, validate_actions
from hetswarm_marl.envs.context import StepContext
from hetswarm_marl.envs.infos import agent_info
from hetswarm_marl.envs.layout import ObsLayout, drone_layout, rover_layout
from hetswarm_marl.envs.render import render_frame
from hetswarm_marl.scenarios.builtin import builtin_names, load_builtin
from hetswarm_marl.scenarios.generator import (
    FAMILIES,
    GeneratorConfig,
    family_config,
    generate_scenario,
)
from hetswarm_marl.scenarios.loader import load_scenario
from hetswarm_marl.scenarios.reward import rewards, team_outcome
from hetswarm_marl.scenarios.spec import (
    DRONE_RADIUS_M,
    ROVER_RADIUS_M,
    ScenarioSpec,
    check_seed,
    short_repr,
    validate_scenario,
)
from hetswarm_marl.scenarios.team import expand_team
from hetswarm_marl.sim.obstacles import ObstacleField
from hetswarm_marl.sim.quadrotor import Quadrotor
from hetswarm_marl.sim.rover import CHASSIS_HEIGHT_M, Rover, yaw_of
from hetswarm_marl.sim.world import BulletWorld

log = logging.getLogger(__name__)

DEFAULT_START_CLEARANCE_M = 0.3
"""Clearance (m) that scenario files give every start and goal (``validate_scenario``'s
default); a larger vehicle of this env's config needs its own."""


class HetSwarmParallelEnv(ParallelEnv):
    """Drone leaders and rover followers crossing an obstacle field (see ``hetswarm_v0``)."""

    metadata = {
        "name": "hetswarm_v0",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 48,
        "is_parallelizable": True,
    }

    def __init__(self, config: EnvConfig | None = None, **kwargs: Any):
        check_config_arg(config, kwargs)
        self.config = config if config is not None else EnvConfig.from_kwargs(**kwargs)
        cfg = self.config
        self.render_mode = cfg.render_mode
        self._source = _scenario_source(cfg)
        self.drone_ids = [f"drone_{i}" for i in range(cfg.n_drones)]
        self.rover_ids = [f"rover_{i}" for i in range(cfg.n_rovers)]
        self.possible_agents = self.drone_ids + self.rover_ids
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self._build_spaces()
        self.world: BulletWorld | None = None
        self.scenario: ScenarioSpec | None = None
        self._needs_reset = True

    # ------------------------------------------------------------------ spaces
    def _build_spaces(self) -> None:
        cfg = self.config
        arena = _arena_of(self._source)
        diag, v_obs = arena.diagonal + 1.0, cfg.obs.max_obstacle_speed
        k = cfg.obs.k_obstacles
        self._layouts: dict[str, ObsLayout] = {}
        for a in self.drone_ids:
            self._layouts[a] = drone_layout(k, cfg.n_drones - 1, diag, arena.z_max, v_obs)
        for a in self.rover_ids:
            self._layouts[a] = rover_layout(k, cfg.n_rovers - 1, diag, v_obs)
        self._pad_dist = diag
        self.observation_spaces = {a: self._layouts[a].space for a in self.possible_agents}
        dims = {"velocity": (3, 2), "low_level": (4, 2)}[cfg.action_mode]
        self.action_spaces = {
            a: spaces.Box(-1.0, 1.0, (dims[0] if a.startswith("drone") else dims[1],), np.float32)
            for a in self.possible_agents
        }
        n = len(self.possible_agents)
        state_low = np.concatenate([self._layouts[a].space.low for a in self.possible_agents])
        state_high = np.concatenate([self._layouts[a].space.high for a in self.possible_agents])
        self.state_space = spaces.Box(state_low, state_high, dtype=np.float32)
        self._n_agents = n

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[self._check_agent(agent)]

    def obs_layout(self, agent: str) -> ObsLayout:
        """The named layout of ``agent``'s observation vector."""
        return self._layouts[self._check_agent(agent)]

    def leader_of(self, rover: str) -> str:
        """The drone that ``rover`` follows (rover i follows drone i mod n_drones)."""
        if self._check_agent(rover) not in self.rover_ids:
            raise KeyError(f"{rover!r} is no rover (drones lead); rovers are {self.rover_ids}")
        i = self.rover_ids.index(rover)
        return self.drone_ids[i % len(self.drone_ids)]

    def _check_agent(self, agent: str) -> str:
        if agent not in self._index:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
        return agent

    # ------------------------------------------------------------------ lifecycle
    def _ensure_world(self) -> None:
        if self.world is not None and not self.world.closed:
            return
        cfg = self.config
        self.world = BulletWorld(
            cfg.sim.sim_hz,
            cfg.sim.solver_iterations,
            gui=cfg.render_mode == "human",
            cone_friction=cfg.sim.cone_friction,
        )
        self.drones = [Quadrotor(self.world, cfg.drone) for _ in self.drone_ids]
        self.rovers = [Rover(self.world, cfg.rover) for _ in self.rover_ids]
        self.obstacles = ObstacleField(self.world)
        self._body_kind = {v.body: "drone" for v in self.drones} | {
            v.body: "rover" for v in self.rovers
        }
        self._body_kind[self.world.ground] = "ground"

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode. ``seed``: an integer >= 0 (or None: continue the env's stream);
        ``options``: None or ``{"scenario": ...}`` (any ``EnvConfig.scenario`` value; None
        means the env's own). Bad arguments raise ``ValueError`` naming them, and a reset that
        fails leaves the env needing a reset (``step`` raises) rather than in the old episode."""
        self._needs_reset = True
        self.agents = []
        if seed is not None:
            check_seed(seed, "reset() argument ")
        fresh = seed is not None or not hasattr(self, "_rng")
        rng = np.random.default_rng(seed) if fresh else self._rng
        spec = self._next_scenario(options, rng)
        self._rng = rng
        self._ensure_world()
        self.scenario = spec
        self.world.forget_contacts([v.body for v in self.drones + self.rovers])
        for d, ag in zip(self.drones, spec.drones, strict=True):
            d.reset((ag.start[0], ag.start[1], spec.flight_height_m), ag.start_yaw)
        for r, ag in zip(self.rovers, spec.rovers, strict=True):
            r.reset(ag.start, ag.start_yaw)
        self.obstacles.load(spec.obstacles)
        self._goals = np.array(
            [(g.goal[0], g.goal[1], spec.flight_height_m) for g in spec.drones]
            + [(g.goal[0], g.goal[1], CHASSIS_HEIGHT_M) for g in spec.rovers]
        )
        self._leaders = [i % len(self.drones) for i in range(len(self.rovers))]
        self._table = obs_lib.ObstacleTable(
            self.obstacles.is_low,
            self.obstacles.bounding_radius,
            self._pad_dist,
            self.config.obs.k_obstacles,
        )
        nd = len(self.drones)
        # drones avoid tall obstacles only; rovers avoid both kinds
        self._must_avoid = np.ones((len(self.possible_agents), len(spec.obstacles)), bool)
        self._must_avoid[:nd] = ~self.obstacles.is_low
        self._mates = [[j for j in range(nd) if j != i] for i in range(nd)] + [
            [nd + m for m in range(len(self.rovers)) if m != j] for j in range(len(self.rovers))
        ]
        self.t = 0.0
        self.steps = 0
        self._max_steps = int(math.ceil(spec.time_limit_s * self.config.sim.ctrl_hz))
        if self.config.max_cycles is not None:
            self._max_steps = min(self._max_steps, self.config.max_cycles)
        self.agents = list(self.possible_agents)
        self._ctx = self._snapshot()
        self._needs_reset = False
        return self._observations(), self._infos(None)

    def _next_scenario(self, options: Any, rng: np.random.Generator) -> ScenarioSpec:
        """The episode's scenario: from ``options["scenario"]`` or the env's own source."""
        cfg = self.config
        where = "reset() argument options"
        src = self._source
        if options is not None:
            if not isinstance(options, dict):
                raise ValueError(f"{where}: expected a dict or None, got {short_repr(options)}")
            unknown = [short_repr(k, 40) for k in options if k != "scenario"]
            if unknown:  # a warning, not an error: PettingZoo's API tests pass {"options": 1}
                warnings.warn(
                    f"{where}: unknown key(s) {', '.join(unknown[:5])} ignored; valid: "
                    "['scenario']",
                    UserWarning,
                    stacklevel=3,
                )
            if options.get("scenario") is not None:
                src = resolve_source(options["scenario"], f"{where}['scenario']")
        if isinstance(src, GeneratorConfig):
            spec = generate_scenario(src, rng, n_drones=cfg.n_drones, n_rovers=cfg.n_rovers)
        else:
            spec = expand_team(src, cfg.n_drones, cfg.n_rovers)
            # starts and goals need room for this env's vehicles, which may exceed the default
            drone_r, rover_r = cfg.drone.collision_radius, cfg.rover.body_radius
            bigger = drone_r > DRONE_RADIUS_M or rover_r > ROVER_RADIUS_M
            if spec is not src or _start_clearance(cfg) > DEFAULT_START_CLEARANCE_M or bigger:
                validate_for_config(spec, cfg, f"scenario {short_repr(spec.name)}")
        self.check_fits(spec, f"scenario {short_repr(spec.name)}")
        return spec

    def check_fits(self, src: ScenarioSpec | GeneratorConfig, where: str) -> None:
        """``ValueError`` starting with ``where`` if the arena of ``src`` is larger than the
        one this env's observation spaces were built for."""
        if _arena_of(src).diagonal + 1.0 > self._pad_dist + 1e-9:
            raise ValueError(
                f"{where}: arena is larger than the one the observation spaces were built "
                "for; build the env with this scenario instead"
            )

    def step(self, actions: dict[str, np.ndarray]):
        if self._needs_reset or not self.agents:
            raise RuntimeError(
                "step() called before reset() or after the episode ended; call reset()"
            )
        acts = validate_actions(actions, self.agents, self.action_spaces)
        cfg = self.config
        dt_ctrl = 1.0 / cfg.sim.ctrl_hz
        apply_actions(self, acts, dt_ctrl)
        world, drones, obstacles = self.world, self.drones, self.obstacles
        n_sub = cfg.sim.substeps
        per_substep = obstacles.has_moving and cfg.sim.obstacle_update == "substep"
        if obstacles.has_moving and not per_substep:
            obstacles.pose_at(self.t + 0.5 * n_sub * world.dt)
        for k in range(1, n_sub + 1):
            if per_substep:
                obstacles.pose_at(self.t + k * world.dt)
            for d in drones:
                d.apply_motor_forces()
            world.step()
        self.steps += 1
        self.t = self.steps * n_sub * world.dt
        prev = self._ctx.goal_dist
        self._ctx = ctx = self._snapshot()
        outcome = team_outcome(ctx, cfg.link_break_m)
        r = rewards(ctx, prev, outcome, len(drones), cfg.reward)
        truncated = outcome is None and self.steps >= self._max_steps
        reason = outcome or ("time_limit" if truncated else None)
        obs = self._observations()
        infos = self._infos(reason)
        agents = self.agents
        rew = {a: float(r[self._index[a]]) for a in agents}
        term = {a: outcome is not None for a in agents}
        trunc = {a: truncated for a in agents}
        if outcome is not None or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rew, term, trunc, infos

    # ------------------------------------------------------------------ snapshot
    def _snapshot(self) -> StepContext:
        vehicles = self.drones + self.rovers
        states = [v.read_state() for v in vehicles]
        self._states = states
        pos = np.array([st[0] for st in states])
        vel = np.array([st[2] for st in states])
        yaw = np.array([yaw_of(st[1]) for st in states])
        yaw_rate = np.array([st[3][2] for st in states])
        obstacles = self.obstacles
        if obstacles.has_moving:
            obstacles.state_at(self.t)
        near, dist = obstacles.surface_vectors(pos[:, :2])
        spec = self.scenario
        rel = pos[:, :2] - self._goals[:, :2]
        goal_dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        a = spec.arena
        out = np.array(
            [
                not (a.x_min <= x <= a.x_max and a.y_min <= y <= a.y_max) or z > a.z_max
                for x, y, z in pos.tolist()
            ]
        )
        if dist.shape[1]:
            min_clear = np.where(self._must_avoid, dist, np.inf).min(axis=1)
        else:
            min_clear = np.full(len(vehicles), np.inf)
        nd = len(self.drones)
        link = np.full(len(vehicles), np.nan)
        for j, lead in enumerate(self._leaders):
            link[nd + j] = math.hypot(pos[nd + j, 0] - pos[lead, 0], pos[nd + j, 1] - pos[lead, 1])
        return StepContext(
            t=self.t,
            pos=pos,
            vel=vel,
            yaw=yaw,
            yaw_rate=yaw_rate,
            near=near,
            dist=dist,
            obstacle_vel=obstacles.velocities,
            collided_with=self._collisions(vehicles),
            goal_dist=goal_dist,
            at_goal=goal_dist < spec.goal_tolerance_m,
            out_of_arena=out,
            min_clearance=min_clear,
            link_length=link,
        )

    def _collisions(self, vehicles) -> list[str | None]:
        out: list[str | None] = []
        world = self.world
        obstacle_kind = self.obstacles.kind_of_body
        for i, v in enumerate(vehicles):
            hit = None
            for other in world.contacts_of(v.body):
                kind = obstacle_kind.get(other) or self._body_kind.get(other)
                if kind == "ground" and i >= len(self.drones):
                    continue  # rovers drive on the ground
                if kind is not None:
                    hit = kind
                    break
            out.append(hit)
        return out

    def _observations(self) -> dict[str, np.ndarray]:
        ctx, table = self._ctx, self._table
        time_left = max(0.0, 1.0 - self.steps / self._max_steps)
        nd = len(self.drones)
        out = {}
        for i, a in enumerate(self.drone_ids):
            rows = table.rows(ctx, i, table.tall_idx)
            mates = obs_lib.mate_rows(ctx, i, self._mates[i], max(1, nd - 1), 3)
            out[a] = obs_lib.drone_obs(
                self._layouts[a], ctx, i, self._goals[i], rows, mates, time_left
            )
        nr = len(self.rovers)
        for j, a in enumerate(self.rover_ids):
            i = nd + j
            rows = table.rows(ctx, i, table.all_idx)
            mates = obs_lib.mate_rows(ctx, i, self._mates[i], max(1, nr - 1), 2)
            out[a] = obs_lib.rover_obs(
                self._layouts[a], ctx, i, self._leaders[j], self._goals[i], rows, mates, time_left
            )
        return out

    def _infos(self, reason: str | None) -> dict[str, dict[str, Any]]:
        """Numeric infos with fixed keys (``hetswarm_marl.envs.infos``): codes, sentinels, flags."""
        ctx = self._ctx
        return {
            a: agent_info(ctx, self._index[a], reason, self._pad_dist) for a in self.possible_agents
        }

    def state(self) -> np.ndarray:
        """Global state: every agent's observation, concatenated in ``possible_agents`` order."""
        if self._needs_reset and self.world is None:
            raise RuntimeError("state() called before reset(); call reset()")
        obs = self._observations()
        return np.concatenate([obs[a] for a in self.possible_agents])

    # ------------------------------------------------------------------ misc
    def render(self):
        if self.render_mode is None:
            log.warning("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self.world is None:
            raise RuntimeError("render() called before reset(); call reset()")
        if self.render_mode == "rgb_array":
            return render_frame(self.world.client, self.scenario)
        return None

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
        self.world = None
        self._needs_reset = True
        self.agents = []

    def __getstate__(self) -> dict:
        # The PyBullet client cannot be shared or pickled: copies rebuild their own world.
        return {"config": self.config}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["config"])

    def __del__(self) -> None:
        # at interpreter shutdown pybullet may be gone already
        with contextlib.suppress(Exception):
            self.close()


def _start_clearance(cfg: EnvConfig) -> float:
    """Clearance every start and goal needs from obstacles for this config's vehicles (m)."""
    return max(DEFAULT_START_CLEARANCE_M, cfg.rover.body_radius, cfg.drone.collision_radius)


def validate_for_config(spec: ScenarioSpec, cfg: EnvConfig, label: str) -> None:
    """``validate_scenario`` with the clearances and footprints of ``cfg``'s vehicles (what an
    env of ``cfg`` checks a team-fitted scenario with)."""
    validate_scenario(
        spec,
        label,
        body_radius=_start_clearance(cfg),
        drone_radius=cfg.drone.collision_radius,
        rover_radius=cfg.rover.body_radius,
    )


def check_config_arg(config: Any, kwargs: dict[str, Any]) -> None:
    """``config``: None or an ``EnvConfig``, and not both it and keyword arguments
    (``TypeError`` otherwise)."""
    if config is not None and not isinstance(config, EnvConfig):
        raise TypeError(
            f"config must be an EnvConfig or None (pass env arguments as keywords, or "
            f"EnvConfig.from_kwargs(**d) for a dict), got {type(config).__name__}"
        )
    if config is not None and kwargs:
        raise TypeError("pass either an EnvConfig or keyword arguments, not both")


def _scenario_source(cfg: EnvConfig) -> ScenarioSpec | GeneratorConfig:
    return resolve_source(cfg.scenario, "EnvConfig field 'scenario'")


def resolve_source(src: Any, where: str) -> ScenarioSpec | GeneratorConfig:
    """A scenario source (name, file, ScenarioSpec or GeneratorConfig), checked; errors are
    ``ValueError`` starting with ``where`` (the argument it came from)."""
    if isinstance(src, GeneratorConfig):
        return src
    if isinstance(src, ScenarioSpec):
        validate_scenario(src, f"{where} (scenario {short_repr(src.name)})")
        return src
    if not isinstance(src, str | Path):
        raise ValueError(
            f"{where}: expected a scenario name or file, a ScenarioSpec or a GeneratorConfig, "
            f"got {short_repr(src)}"
        )
    name = str(src)
    if name in FAMILIES:
        return family_config(name)
    if name in builtin_names():
        return load_builtin(name)
    try:
        is_file = "\0" not in name and Path(name).exists()
    except OSError:  # e.g. a name too long for the file system
        is_file = False
    if Path(name).suffix in (".yaml", ".yml", ".json") or is_file:
        return load_scenario(name)
    raise ValueError(
        f"{where}: {short_repr(name)} is neither a family {list(FAMILIES)}, a builtin "
        f"scenario {list(builtin_names())}, nor a scenario file"
    )


def _arena_of(src: ScenarioSpec | GeneratorConfig):
    return src.arena
