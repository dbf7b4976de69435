"""The paper's expert controller as ``Policy`` objects, acting on observations only.

- ``ExpertDronePolicy``: APF planner (eq. 1) -> world-frame velocity setpoint + altitude hold.
- ``ExpertRoverPolicy``: impedance link to its leader (eq. 2), temporary obstacle links (eq. 3)
  and a pure-pursuit tracker -> (forward speed, yaw rate), then the safety layers of
  ``avoidance`` (moving-obstacle check, brake, no turning against a static obstacle; not in
  the paper; without them the rover collides in this physics, see ``AvoidParams``).
- ``make_expert_team(env)``: one policy per agent, built from ``env.config`` and
  ``env.obs_layout(agent)`` only (never the scenario).

Observations are read through the agent's named ``ObsLayout`` (start offsets resolved once) and
converted to plain floats, so one ``predict`` costs a few tens of microseconds at most.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.expert.apf import (
    APFParams,
    StallEscape,
    attraction,
    clip_norm,
    mate_repulsion,
    obstacle_repulsion,
)
from agents.expert.avoidance import (
    AvoidParams,
    BrakeParams,
    MovingObstacleCheck,
    brake,
    turn_guard,
)
from agents.expert.follower import Obstacle, ObstacleLinkParams, ObstacleLinks
from agents.expert.impedance import ImpedanceLink, ImpedanceParams
from agents.expert.tracking import RoverTrackerParams, track_point

logger = logging.getLogger(__name__)

ROVER_MATE_STRIDE = 5
"""Values per rover teammate entry: dx, dy, vx, vy, valid."""


@dataclass(frozen=True)
class FormationParams:
    """Where a rover sits relative to its leader, and when it heads for its own goal."""

    offset: tuple[float, float] = (0.0, -0.5)
    """World-frame offset (m) of a leader's first follower from the leader (paper group: 0.5 m).
    The k-th follower uses ``(k // 2 + 1) * offset``, mirrored for odd k."""
    from_start: bool = False
    """Use the rover's initial position relative to its leader as its offset instead."""
    goal_capture_radius: float = 0.6
    """Within this distance (m) of its own goal the rover drives to the goal itself."""
    mate_radius: float = 0.25
    """Other rovers count as obstacles of this radius (m) in the moving-obstacle check."""
    mate_range: float = 1.0
    """... when their centre is closer than this (m); farther ones react in time themselves."""

    def offset_for(self, k: int) -> tuple[float, float]:
        """Offset (m) of the ``k``-th follower (0-based) of one leader."""
        scale = (k // 2 + 1) * (1.0 if k % 2 == 0 else -1.0)
        return self.offset[0] * scale, self.offset[1] * scale


def _starts(layout: Any) -> dict[str, int]:
    return {name: s.start for name, s in layout.slices.items()}


def _rows(observation: np.ndarray) -> np.ndarray:
    obs = np.asarray(observation)
    if obs.ndim not in (1, 2):
        raise ValueError(f"expected an observation of shape (n,) or (batch, n), got {obs.shape}")
    return obs


class _BasePolicy:
    """Shared ``predict`` plumbing: batches, episode starts, float32 output."""

    size: int

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action (float32, in ``Box(-1, 1)``) for one observation or a batch of one agent's."""
        obs = _rows(observation)
        if obs.shape[-1] != self.size:
            raise ValueError(f"observation has {obs.shape[-1]} values; layout has {self.size}")
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        if obs.ndim == 1:
            return np.array(self._act(obs.tolist()), dtype=np.float32), state
        return np.array([self._act(row) for row in obs.tolist()], dtype=np.float32), state

    def _act(self, vals: list[float]) -> tuple[float, ...]:
        raise NotImplementedError

    def reset(self) -> None:
        raise NotImplementedError


def _clip1(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


class ExpertDronePolicy(_BasePolicy):
    """Leader drone: APF (eq. 1) replanned every step, altitude hold on the goal height."""

    def __init__(
        self,
        layout: Any,
        params: APFParams | None = None,
        max_speed_xy: float = 1.0,
        max_speed_z: float = 0.5,
        dt: float = 1.0 / 48.0,
    ):
        self.params = params or APFParams()
        self.size = layout.size
        self._i = _starts(layout)
        self._k = layout.shapes["obstacles"][0]
        self._t = layout.shapes["teammates"][0]
        self._vmax_xy, self._vmax_z = max_speed_xy, max_speed_z
        self._escape = StallEscape(self.params, dt)

    def reset(self) -> None:
        self._escape.reset()

    def _act(self, vals: list[float]) -> tuple[float, float, float]:
        p, i = self.params, self._i
        g = i["goal_rel"]
        gx, gy, gz = vals[g], vals[g + 1], vals[g + 2]
        ax, ay = attraction(gx, gy, p)
        rx, ry = obstacle_repulsion(vals, i["obstacles"], self._k, p)
        mx, my = mate_repulsion(vals, i["teammates"], self._t, p)
        rx, ry = rx + mx, ry + my
        fx, fy = ax + rx, ay + ry
        if p.escape:
            tx, ty = self._escape.update(math.hypot(gx, gy), rx, ry, ax, ay)
            fx, fy = fx + tx, fy + ty
        fx, fy = clip_norm(fx, fy, p.force_clip)
        gain = p.cruise_speed / p.force_clip
        vx, vy = fx * gain, fy * gain
        if gz > p.climb_first_m:
            vx = vy = 0.0
        vz = p.kz * gz
        return _clip1(vx / self._vmax_xy), _clip1(vy / self._vmax_xy), _clip1(vz / self._vmax_z)


class ExpertRoverPolicy(_BasePolicy):
    """Follower rover. Per step: read the obstacles and update the obstacle links; aim at the
    impedance setpoint (leader + ``offset_gain`` * link displacement + formation offset, led by
    the leader's velocity; the rover's goal when close); steer the aim round linked obstacles;
    track it; then brake for static obstacles ahead, check the command against moving ones and
    never turn with a corner against a static one."""

    def __init__(
        self,
        layout: Any,
        impedance: ImpedanceParams | None = None,
        links: ObstacleLinkParams | None = None,
        tracker: RoverTrackerParams | None = None,
        formation: FormationParams | None = None,
        avoid: AvoidParams | None = None,
        brake: BrakeParams | None = None,
        follower_index: int = 0,
        bounds: tuple[float, float, float, float] | None = None,
        max_speed: float = 0.8,
        max_yaw_rate: float = 2.0,
        dt: float = 1.0 / 48.0,
    ):
        self.impedance = impedance or ImpedanceParams()
        self.links_params = links or ObstacleLinkParams()
        self.tracker = tracker or RoverTrackerParams()
        self.formation = formation or FormationParams()
        self.avoid = avoid or AvoidParams()
        self.brake = brake or BrakeParams()
        self.size = layout.size
        self._i = _starts(layout)
        self._k = layout.shapes["obstacles"][0]
        self._t = layout.shapes["teammates"][0]
        self._vmax, self._wmax = max_speed, max_yaw_rate
        self._default_offset = self.formation.offset_for(follower_index)
        self._link = ImpedanceLink(self.impedance, dt)
        self._obstacles = ObstacleLinks(self.links_params, dt, bounds)
        self._check = MovingObstacleCheck(self.avoid)
        self._check.bounds = bounds
        self._mates: list[Obstacle] = []
        self.reset()

    def reset(self) -> None:
        self._link.reset()
        self._obstacles.reset()
        self._check.reset()
        self._offset: tuple[float, float] | None = None

    @property
    def linked_to_obstacle(self) -> bool:
        """True while a temporary obstacle link has replaced the leader link."""
        return self._obstacles.linked

    def _act(self, vals: list[float]) -> tuple[float, float]:
        i = self._i
        px, py = vals[i["position"]], vals[i["position"] + 1]
        c, s = vals[i["heading"]], vals[i["heading"] + 1]
        obs = self._obstacles
        obs.update(vals, i["obstacles"], self._k, px, py, vals[i["speed"]])
        ax, ay = self._aim(vals, px, py)
        ax, ay = obs.steer(px, py, ax, ay)
        v, w = track_point(ax - px, ay - py, c, s, self.tracker)
        others = self._with_mates(vals, px, py) if self._t_valid(vals) else obs.seen
        v = brake(others, px, py, c, s, v, self.brake)
        v, w = self._check.choose(others, px, py, c, s, v, w, (ax, ay))
        if not self._check.active:  # an evasion already keeps clear of static obstacles
            v, w = turn_guard(obs.seen, px, py, c, s, v, w, self.brake)
        return _clip1(v / self._vmax), _clip1(w / self._wmax)

    def _aim(self, vals: list[float], px: float, py: float) -> tuple[float, float]:
        """Aim point: the impedance setpoint (eq. 2; frozen while linked to an obstacle) led by
        the leader's velocity, or the rover's own goal once it is close."""
        i = self._i
        lr, lv = i["leader_rel"], i["leader_vel"]
        lx, ly = px + vals[lr], py + vals[lr + 1]
        lvx, lvy = vals[lv], vals[lv + 1]
        if self._offset is None:
            fm = self.formation
            self._offset = (-vals[lr], -vals[lr + 1]) if fm.from_start else self._default_offset
        ox, oy = self._offset
        if self._obstacles.linked:  # disconnected from the leader: the link state is frozen
            k = self.impedance.offset_gain
            sx, sy = lx + k * self._link.x[0] + ox, ly + k * self._link.x[1] + oy
        else:
            sx, sy = self._link.follow(lx, ly, lvx, lvy, ox, oy)
        g = i["goal_rel"]
        gx, gy = vals[g], vals[g + 1]
        if math.hypot(gx, gy) < self.formation.goal_capture_radius:
            return px + gx, py + gy
        lead = self.tracker.lookahead_s
        return sx + lead * lvx, sy + lead * lvy

    def _t_valid(self, vals: list[float]) -> bool:
        return vals[self._i["teammates"] + 4] >= 0.5

    def _with_mates(self, vals: list[float], px: float, py: float) -> list[Obstacle]:
        """Observed obstacles plus the other rovers (as obstacles of ``mate_radius``)."""
        out = self._mates
        out[:] = self._obstacles.seen
        b0, r, reach = self._i["teammates"], self.formation.mate_radius, self.formation.mate_range
        for k in range(self._t):
            b = b0 + ROVER_MATE_STRIDE * k
            dx, dy = vals[b], vals[b + 1]
            if vals[b + 4] >= 0.5 and dx * dx + dy * dy < reach * reach:
                out.append(Obstacle(px + dx, py + dy, r, vals[b + 2], vals[b + 3]))
        return out


def arena_bounds(config: Any) -> tuple[float, float, float, float] | None:
    """Arena ``(x_min, x_max, y_min, y_max)`` of an env config's scenario source, if known.

    The arena is part of the task (like the goal), so the expert may know it; the scenario's
    obstacles it never reads."""
    from hetswarm_marl.scenarios import builtin_names, family_config, load_builtin, load_scenario
    from hetswarm_marl.scenarios.generator import FAMILIES

    src = config.scenario
    try:
        if isinstance(src, str):
            if src in FAMILIES:
                src = family_config(src)
            elif src in builtin_names():
                src = load_builtin(src)
            else:
                src = load_scenario(src)
        a = src.arena
    except (AttributeError, OSError, ValueError):
        logger.warning("arena of scenario %r unknown: the rover expert ignores the boundary", src)
        return None
    return (a.x_min, a.x_max, a.y_min, a.y_max)


def make_expert_team(
    env: Any,
    *,
    apf: APFParams | None = None,
    impedance: ImpedanceParams | None = None,
    links: ObstacleLinkParams | None = None,
    tracker: RoverTrackerParams | None = None,
    formation: FormationParams | None = None,
    avoid: AvoidParams | None = None,
    brake: BrakeParams | None = None,
    bounds: tuple[float, float, float, float] | None | str = "auto",
    paper_faithful: bool = False,
) -> dict[str, _BasePolicy]:
    """One expert policy per agent of ``env`` (velocity action mode), keyed by agent id.

    Parts left as None take their defaults, except that the drones' APF gets the local-minimum
    escape (``APFParams(escape=True)``): without it a drone can stall for good between two
    obstacles. ``paper_faithful=True`` gives the paper's controller alone instead, for
    ablations: APF without escape, no moving-obstacle check, no brake (in this physics the rover
    then collides on two of the four static scenarios).
    ``bounds``: the arena ``(x_min, x_max, y_min, y_max)`` the rovers keep inside; ``"auto"``
    takes it from ``env.config`` (see ``arena_bounds``), None ignores the boundary."""
    cfg = env.config
    if cfg.action_mode != "velocity":
        raise ValueError(f"the expert needs action_mode='velocity', got {cfg.action_mode!r}")
    if paper_faithful:
        apf = apf or APFParams()
        avoid = avoid or AvoidParams(enabled=False)
        brake = brake or BrakeParams(enabled=False)
    else:
        apf = apf or APFParams(escape=True)
    dt = 1.0 / cfg.sim.ctrl_hz
    if bounds == "auto":
        bounds = arena_bounds(cfg)
    team: dict[str, _BasePolicy] = {}
    followers: dict[str, int] = {}
    for agent in env.possible_agents:
        layout = env.obs_layout(agent)
        if agent.startswith("drone"):
            team[agent] = ExpertDronePolicy(
                layout, apf, cfg.drone.max_speed_xy, cfg.drone.max_speed_z, dt
            )
            continue
        leader = env.leader_of(agent)
        k = followers.get(leader, 0)
        followers[leader] = k + 1
        team[agent] = ExpertRoverPolicy(
            layout,
            impedance=impedance,
            links=links,
            tracker=tracker,
            formation=formation,
            avoid=avoid,
            brake=brake,
            follower_index=k,
            bounds=bounds,
            max_speed=cfg.rover.max_speed,
            max_yaw_rate=cfg.rover.max_yaw_rate,
            dt=dt,
        )
    logger.debug("expert team for %s", sorted(team))
    return team
