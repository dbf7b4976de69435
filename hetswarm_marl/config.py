"""Frozen, validated configuration of the environment (SI units throughout).

``EnvConfig`` gathers the parts; ``EnvConfig.from_kwargs`` accepts the flat keyword arguments of
``hetswarm_marl.parallel_env(...)`` and nested dicts for the parts. Bad values raise
``ValueError`` naming the field.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hetswarm_marl.scenarios.generator import GeneratorConfig
from hetswarm_marl.scenarios.spec import ScenarioSpec

ACTION_MODES = ("velocity", "low_level")
RENDER_MODES = ("rgb_array", "human")


@dataclass(frozen=True)
class SimConfig:
    """Physics stepping."""

    sim_hz: int = 240
    """Physics rate (Hz)."""
    ctrl_hz: int = 48
    """Control (env step) rate (Hz); must divide ``sim_hz``."""
    solver_iterations: int = 10
    """Bullet constraint-solver iterations per substep."""
    obstacle_update: str = "control"
    """When moving obstacles are re-posed: "substep" (every physics step, exact) or "control"
    (once per control step, at the step's mid-time: position error <= speed / (2 ctrl_hz),
    1.25 cm at 1.2 m/s, for ~40 us less per env step). Observations use the exact pose."""
    cone_friction: bool = False
    """Bullet's cone friction model (True) or its cheaper pyramid approximation (False)."""

    def __post_init__(self) -> None:
        _require(
            self.obstacle_update in ("substep", "control"),
            "sim.obstacle_update",
            f"{self.obstacle_update!r} not in ('substep', 'control')",
        )
        _require(self.sim_hz > 0 and self.ctrl_hz > 0, "sim.sim_hz/ctrl_hz", "must be positive")
        _require(
            self.sim_hz % self.ctrl_hz == 0,
            "sim.ctrl_hz",
            f"{self.ctrl_hz} must divide sim_hz={self.sim_hz}",
        )
        _require(self.solver_iterations >= 1, "sim.solver_iterations", "must be >= 1")

    @property
    def substeps(self) -> int:
        return self.sim_hz // self.ctrl_hz


@dataclass(frozen=True)
class QuadrotorParams:
    """Crazyflie-2.x-class quadrotor ("CF2X") and its cascaded flight controller."""

    mass: float = 0.027
    """kg"""
    arm: float = 0.0397
    """Motor distance from the centre (m)."""
    kf: float = 3.16e-10
    """Thrust coefficient (N/rpm^2): thrust = kf * w^2 per motor."""
    km: float = 7.94e-12
    """Drag-torque coefficient (N m/rpm^2): yaw torque = km * w^2 per motor."""
    ixx: float = 1.4e-5
    iyy: float = 1.4e-5
    izz: float = 2.17e-5
    """Principal inertias (kg m^2)."""
    thrust_to_weight: float = 2.25
    """Max total thrust / weight; sets the max rpm."""
    collision_radius: float = 0.06
    """m (cylinder of length 0.025 m)."""
    max_speed_xy: float = 1.0
    """Horizontal speed limit (m/s); a full action means this speed."""
    max_speed_z: float = 0.5
    """Vertical speed limit (m/s)."""
    max_tilt_rad: float = 0.35
    """Tilt limit of the attitude setpoint (rad)."""
    vel_kp: tuple[float, float, float] = (2.5, 2.5, 4.0)
    """Velocity loop P gains (1/s) -> desired acceleration."""
    vel_ki: tuple[float, float, float] = (0.1, 0.1, 1.5)
    """Velocity loop I gains (1/s^2)."""
    pos_kp: tuple[float, float, float] = (1.0, 1.0, 1.5)
    """Position loop P gains (1/s): pull toward the reference point integrated from the
    velocity setpoint (so a zero setpoint holds position), and position-mode tracking."""
    ref_lead_m: float = 0.05
    """How far the integrated reference point may lead the body (m); bounds overshoot."""
    att_kp: tuple[float, float, float] = (0.012, 0.012, 0.004)
    """Attitude P gains (N m/rad)."""
    att_kd: tuple[float, float, float] = (0.0012, 0.0012, 0.0008)
    """Body-rate damping gains (N m s/rad)."""

    def __post_init__(self) -> None:
        for name in ("mass", "arm", "kf", "km", "ixx", "iyy", "izz", "max_speed_xy", "max_speed_z"):
            _require(getattr(self, name) > 0, f"drone.{name}", "must be positive")
        _require(self.thrust_to_weight > 1.0, "drone.thrust_to_weight", "must exceed 1")
        _require(0 < self.max_tilt_rad < math.pi / 2, "drone.max_tilt_rad", "must lie in (0, pi/2)")

    @property
    def max_rpm(self) -> float:
        return math.sqrt(self.thrust_to_weight * self.mass * 9.81 / (4 * self.kf))

    @property
    def hover_rpm(self) -> float:
        return math.sqrt(self.mass * 9.81 / (4 * self.kf))


@dataclass(frozen=True)
class RoverParams:
    """Differential-drive rover (two driven wheels, two casters) and its drive controller."""

    mass: float = 3.0
    """Chassis mass (kg)."""
    length: float = 0.36
    width: float = 0.26
    """Chassis footprint (m)."""
    wheel_radius: float = 0.05
    track: float = 0.30
    """Distance between the driven wheels (m)."""
    max_speed: float = 0.8
    """Forward speed limit (m/s); a full action means this speed."""
    max_yaw_rate: float = 2.0
    """Yaw-rate limit (rad/s)."""
    speed_kp: float = 1.0
    speed_ki: float = 2.0
    """Speed PI (corrects wheel slip) on measured forward speed."""
    yaw_kp: float = 0.8
    yaw_ki: float = 1.5
    """Yaw-rate PI on measured yaw rate."""
    wheel_force: float = 20.0
    """Max wheel motor force (N m)."""

    def __post_init__(self) -> None:
        for name in (
            "mass",
            "length",
            "width",
            "wheel_radius",
            "track",
            "max_speed",
            "max_yaw_rate",
        ):
            _require(getattr(self, name) > 0, f"rover.{name}", "must be positive")

    @property
    def body_radius(self) -> float:
        """Radius of the circle around the chassis footprint (m), for clearances."""
        return 0.5 * math.hypot(self.length, self.width)


@dataclass(frozen=True)
class ObservationConfig:
    """What agents observe."""

    k_obstacles: int = 8
    """Nearest obstacles listed per agent (padded with a mask)."""
    max_obstacle_speed: float = 3.0
    """Bound of obstacle velocities in the observation space (m/s)."""

    def __post_init__(self) -> None:
        _require(self.k_obstacles >= 1, "obs.k_obstacles", "must be >= 1")


@dataclass(frozen=True)
class RewardConfig:
    """Reward weights (see the env card in ``hetswarm_marl/envs/hetswarm_v0.py``).

    The defaults keep the outcomes in order for a ~30 s crossing (1,440 steps at 48 Hz): a
    team success scores above a collision, whatever the route length (an earlier -0.01 per
    step and -0.05 link weight made many expert successes score below early collisions)."""

    progress: float = 1.0
    """Per metre of planar progress toward the agent's goal."""
    time: float = -0.002
    """Per control step (-2.9 over a 30 s episode)."""
    collision: float = -10.0
    """Once, to the agent that collides (or leaves the arena)."""
    goal: float = 10.0
    """Once, to every agent when the whole team has arrived."""
    link: float = -0.01
    """Rovers only: per step and per metre the leader is beyond ``link_slack_m``."""
    link_slack_m: float = 1.0
    """Leader distance a rover may keep without the link penalty (m)."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything ``HetSwarmParallelEnv`` needs.

    ``scenario``: a builtin name (``hetswarm_marl.scenarios.builtin_names()``), a family name
    (``static``/``dynamic``/``failure``: a new generated layout on every reset), a path to a
    YAML/JSON scenario file, a ``ScenarioSpec``, or a ``GeneratorConfig``.
    """

    scenario: str | ScenarioSpec | GeneratorConfig = "dynamic"
    n_drones: int = 1
    n_rovers: int = 1
    action_mode: str = "velocity"
    """``velocity``: drone world-frame (vx, vy, vz), rover (forward speed, yaw rate), tracked by
    the onboard PID. ``low_level``: drone four motor rpm, rover two wheel speeds."""
    render_mode: str | None = None
    link_break_m: float | None = None
    """Terminate (``link_broken``) if a rover is farther than this from its leader (m)."""
    max_cycles: int | None = None
    """Truncate after this many env steps (PettingZoo convention), in addition to the
    scenario's ``time_limit_s``."""
    sim: SimConfig = field(default_factory=SimConfig)
    drone: QuadrotorParams = field(default_factory=QuadrotorParams)
    rover: RoverParams = field(default_factory=RoverParams)
    obs: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        _require(1 <= self.n_drones <= 8, "n_drones", f"{self.n_drones} must lie in [1, 8]")
        _require(1 <= self.n_rovers <= 8, "n_rovers", f"{self.n_rovers} must lie in [1, 8]")
        _require(
            self.action_mode in ACTION_MODES,
            "action_mode",
            f"{self.action_mode!r} not in {ACTION_MODES}",
        )
        _require(
            self.render_mode is None or self.render_mode in RENDER_MODES,
            "render_mode",
            f"{self.render_mode!r} not in {RENDER_MODES} or None",
        )
        _require(
            self.link_break_m is None or self.link_break_m > 0,
            "link_break_m",
            "must be positive or None",
        )
        _require(
            self.max_cycles is None or self.max_cycles >= 1, "max_cycles", "must be >= 1 or None"
        )
        _require(
            isinstance(self.scenario, str | Path | ScenarioSpec | GeneratorConfig),
            "scenario",
            f"unsupported type {type(self.scenario).__name__}",
        )

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from ``parallel_env`` keyword arguments; part dicts become dataclasses."""
        known = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - set(known))
        if unknown:
            raise TypeError(f"unknown env argument(s) {unknown}; valid: {sorted(known)}")
        parts = {
            "sim": SimConfig,
            "drone": QuadrotorParams,
            "rover": RoverParams,
            "obs": ObservationConfig,
            "reward": RewardConfig,
        }
        built = {}
        for k, v in kwargs.items():
            if k in parts and isinstance(v, dict):
                v = _part_from_dict(parts[k], v, k)
            if k == "scenario" and isinstance(v, Path):
                v = str(v)
            built[k] = v
        return cls(**built)

    @classmethod
    def from_file(cls, path: str | Path) -> EnvConfig:
        """Load an env config from YAML/JSON (same keys as ``parallel_env``)."""
        path = Path(path)
        raw = (
            json.loads(path.read_text())
            if path.suffix == ".json"
            else yaml.safe_load(path.read_text())
        )
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: expected a mapping of env arguments")
        try:
            return cls.from_kwargs(**raw)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: {exc}") from exc


def _part_from_dict(cls: type, values: dict[str, Any], prefix: str) -> Any:
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"field '{prefix}': unknown key(s) {unknown}; valid: {sorted(known)}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def _require(ok: bool, field_name: str, message: str) -> None:
    if not ok:
        raise ValueError(f"EnvConfig field '{field_name}': {message}")
