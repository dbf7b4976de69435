"""Frozen, validated configuration of the environment (SI units throughout).

``EnvConfig`` gathers the parts; ``EnvConfig.from_kwargs`` accepts the flat keyword arguments of
``hetswarm_marl.parallel_env(...)`` and nested dicts for the parts. Bad values raise
``ValueError`` naming the field.

Every field is checked against its annotation by ``check_fields`` (first thing in each
``__post_init__``): ``int`` takes integers but not bools, ``float`` takes finite ints and floats
but not bools, both bounded by ``MAX_ABS``; tuples, optional values, strings and nested
dataclasses are checked likewise. The same checks serve other configs (training files):

- ``check_fields(obj, owner, prefix)``: every field of a dataclass instance;
- ``check_value(value, annotation, where, owner)``: one value against an annotation
  (``float``, ``int | None``, ``tuple[float, float]``, ...);
- ``check_mapping(values, schema, owner, prefix)``: a plain dict of settings against a
  ``{key: annotation}`` schema (unknown keys refused);
- ``check_range(value, owner, where, lo, hi)``: a number in an interval;
- ``check_seed(value, owner, where)``: a random seed (an integer in [0, 2**128));
- ``read_data_file(path)``: a YAML/JSON file parsed with size, nesting and alias limits;
- ``short_repr(value)``: a bounded repr for error messages.

All raise ``ValueError("{owner}field '{where}': ...")``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hetswarm_marl.scenarios.generator import GeneratorConfig
from hetswarm_marl.scenarios.loader import read_data_file
from hetswarm_marl.scenarios.spec import (
    MAX_ABS,
    ScenarioSpec,
    check_fields,
    check_range,
    check_seed,
    check_value,
    short_repr,
)

__all__ = [
    "ACTION_MODES",
    "MAX_ABS",
    "RENDER_MODES",
    "EnvConfig",
    "ObservationConfig",
    "QuadrotorParams",
    "RewardConfig",
    "RoverParams",
    "SimConfig",
    "check_fields",
    "check_mapping",
    "check_range",
    "check_seed",
    "check_value",
    "read_data_file",
    "short_repr",
]

ACTION_MODES = ("velocity", "low_level")
RENDER_MODES = ("rgb_array", "human")
OWNER = "EnvConfig "
"""Prefix of every env-argument error message."""
MAX_AGENTS_PER_KIND = 8
MAX_SIM_HZ = 10_000
MAX_SOLVER_ITERATIONS = 1_000
MAX_K_OBSTACLES = 256
MAX_REWARD_WEIGHT = 1e6
MAX_CYCLES = 10**9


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
        check_fields(self, OWNER, "sim")
        _require(
            self.obstacle_update in ("substep", "control"),
            "sim.obstacle_update",
            f"{short_repr(self.obstacle_update)} not in ('substep', 'control')",
        )
        check_range(self.sim_hz, OWNER, "sim.sim_hz", 1, MAX_SIM_HZ)
        check_range(self.ctrl_hz, OWNER, "sim.ctrl_hz", 1, self.sim_hz)
        _require(
            self.sim_hz % self.ctrl_hz == 0,
            "sim.ctrl_hz",
            f"{self.ctrl_hz} must divide sim_hz={self.sim_hz}",
        )
        check_range(
            self.solver_iterations, OWNER, "sim.solver_iterations", 1, MAX_SOLVER_ITERATIONS
        )

    @property
    def substeps(self) -> int:
        return self.sim_hz // self.ctrl_hz


@dataclass(frozen=True)
class QuadrotorParams:
    """Crazyflie-2.x-class quadrotor ("CF2X") and its cascaded flight controller."""

    mass: float = 0.027
    """Body mass (kg); the simulated body is built with it and the controller assumes it."""
    arm: float = 0.0397
    """Motor distance from the centre (m)."""
    kf: float = 3.16e-10
    """Thrust coefficient (N/rpm^2): thrust = kf * w^2 per motor."""
    km: float = 7.94e-12
    """Drag-torque coefficient (N m/rpm^2): yaw torque = km * w^2 per motor."""
    ixx: float = 1.4e-5
    iyy: float = 1.4e-5
    izz: float = 2.17e-5
    """Principal inertias of the simulated body (kg m^2); each must not exceed the sum of the
    other two."""
    thrust_to_weight: float = 2.25
    """Max total thrust / weight; sets the max rpm."""
    collision_radius: float = 0.06
    """Radius of the body's collision cylinder (m; the cylinder is 0.025 m long)."""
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
        check_fields(self, OWNER, "drone")
        positive = ("mass", "arm", "kf", "km", "ixx", "iyy", "izz", "collision_radius")
        for name in (*positive, "max_speed_xy", "max_speed_z"):
            _require(getattr(self, name) > 0, f"drone.{name}", "must be positive")
        inertia = {"ixx": self.ixx, "iyy": self.iyy, "izz": self.izz}
        for name, value in inertia.items():
            others = sum(inertia.values()) - value
            _require(
                value <= others * (1.0 + 1e-9),
                f"drone.{name}",
                f"{value} exceeds the sum of the other two principal inertias ({others}); "
                "no rigid body has such an inertia",
            )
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
    """Chassis mass (kg); each of the two wheels adds 0.2 kg."""
    length: float = 0.36
    width: float = 0.26
    """Chassis box footprint (m); the box is 0.08 m tall. The casters sit 0.04 m inside the
    front and rear faces, so ``length`` must leave room for them (>= 0.15 m)."""
    wheel_radius: float = 0.05
    """Radius of the driven wheels (m); the axles sit this high above the ground."""
    track: float = 0.30
    """Distance between the driven wheels' centres (m)."""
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
        check_fields(self, OWNER, "rover")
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
        # casters: centres 0.04 m inside the chassis ends, radius 0.025 m, ahead of the axle
        _require(
            self.length >= 0.15,
            "rover.length",
            f"{self.length} m leaves no room for the casters; must be >= 0.15",
        )

    @property
    def body_radius(self) -> float:
        """Radius (m) of the circle, seen from above, around everything of the body that
        collides: the chassis corners or the wheels' outer edges, whichever reach farther (the
        casters lie inside the chassis). Scenario clearances use it."""
        corners = 0.5 * math.hypot(self.length, self.width)
        return max(corners, 0.5 * self.track + self.wheel_radius)


@dataclass(frozen=True)
class ObservationConfig:
    """What agents observe."""

    k_obstacles: int = 8
    """Nearest obstacles listed per agent (padded with a mask)."""
    max_obstacle_speed: float = 3.0
    """Bound of obstacle velocities in the observation space (m/s)."""

    def __post_init__(self) -> None:
        check_fields(self, OWNER, "obs")
        check_range(self.k_obstacles, OWNER, "obs.k_obstacles", 1, MAX_K_OBSTACLES)
        check_range(
            self.max_obstacle_speed, OWNER, "obs.max_obstacle_speed", 0.0, 1e3, lo_open=True
        )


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

    def __post_init__(self) -> None:
        check_fields(self, OWNER, "reward")
        for f in dataclasses.fields(self):
            if f.name != "link_slack_m":
                w = MAX_REWARD_WEIGHT
                check_range(getattr(self, f.name), OWNER, f"reward.{f.name}", -w, w)
        check_range(self.link_slack_m, OWNER, "reward.link_slack_m", 0.0, 1e3)


@dataclass(frozen=True)
class EnvConfig:
    """Everything ``HetSwarmParallelEnv`` needs.

    ``scenario``: a builtin name (``hetswarm_marl.scenarios.builtin_names()``), a family name
    (``static``/``dynamic``/``failure``: a new generated layout on every reset), a path to a
    YAML/JSON scenario file, a ``ScenarioSpec``, or a ``GeneratorConfig``.
    """

    scenario: str | Path | ScenarioSpec | GeneratorConfig = "dynamic"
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
        check_fields(self, OWNER)
        check_range(self.n_drones, OWNER, "n_drones", 1, MAX_AGENTS_PER_KIND)
        check_range(self.n_rovers, OWNER, "n_rovers", 1, MAX_AGENTS_PER_KIND)
        _require(
            self.action_mode in ACTION_MODES,
            "action_mode",
            f"{short_repr(self.action_mode)} not in {ACTION_MODES}",
        )
        _require(
            self.render_mode is None or self.render_mode in RENDER_MODES,
            "render_mode",
            f"{short_repr(self.render_mode)} not in {RENDER_MODES} or None",
        )
        if self.link_break_m is not None:
            check_range(self.link_break_m, OWNER, "link_break_m", 0.0, 1e4, lo_open=True)
        if self.max_cycles is not None:
            check_range(self.max_cycles, OWNER, "max_cycles", 1, MAX_CYCLES)
        if isinstance(self.scenario, str | Path):
            name = str(self.scenario)
            _require(bool(name) and "\0" not in name, "scenario", f"{short_repr(name)} is no name")

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from ``parallel_env`` keyword arguments; part dicts become dataclasses."""
        known = {f.name: f for f in dataclasses.fields(cls)}
        unknown = [short_repr(k, 40) for k in kwargs if k not in known]
        if unknown:
            raise TypeError(
                f"unknown env argument(s) {', '.join(unknown[:5])}; valid: {sorted(known)}"
            )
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
        """Load an env config from YAML/JSON (same keys as ``parallel_env``); any problem is a
        ``ValueError`` naming the file (and the field)."""
        raw = read_data_file(path, what="env config")
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: expected a mapping of env arguments, got {short_repr(raw)}")
        if not all(isinstance(k, str) for k in raw):
            bad = next(k for k in raw if not isinstance(k, str))
            raise ValueError(f"{path}: env argument names are strings, got {short_repr(bad)}")
        try:
            return cls.from_kwargs(**raw)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: {exc}") from exc


def check_mapping(
    values: Any, schema: Mapping[str, Any], owner: str = "", prefix: str = ""
) -> None:
    """Check a plain mapping of settings: every key is in ``schema`` (``{key: annotation}``)
    and its value passes ``check_value`` against that annotation (keys missing from ``values``
    are fine). E.g. ``check_mapping(hyper, {"learning_rate": float, "n_steps": int},
    "train config ", "hyper")`` refuses ``{"learning_rate": "fast"}`` naming
    ``hyper.learning_rate``."""
    where = prefix or "<root>"
    if not isinstance(values, Mapping):
        raise ValueError(f"{owner}field '{where}': expected a mapping, got {short_repr(values)}")
    for key, value in values.items():
        if not isinstance(key, str) or key not in schema:
            raise ValueError(
                f"{owner}field '{where}': unknown key {short_repr(key, 40)}; "
                f"valid: {sorted(schema)}"
            )
        check_value(value, schema[key], f"{prefix}.{key}" if prefix else key, owner)


def _part_from_dict(cls: type, values: dict[str, Any], prefix: str) -> Any:
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = [short_repr(k, 40) for k in values if not isinstance(k, str) or k not in known]
    if unknown:
        shown = ", ".join(unknown[:5])
        raise ValueError(f"{OWNER}field '{prefix}': unknown key(s) {shown}; valid: {sorted(known)}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def _require(ok: bool, field_name: str, message: str) -> None:
    if not ok:
        raise ValueError(f"{OWNER}field '{field_name}': {message}")
