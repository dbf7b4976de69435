"""The paper's expert controller as ``Policy`` objects, acting on observations only.

- ``ExpertDronePolicy``: APF planner (eq. 1) -> world-frame velocity setpoint + altitude hold.
- ``ExpertRoverPolicy``: impedance link of its reference point to a desired point on its
  leader's path (eq. 2), temporary links to low obstacles that disconnect it from the leader
  (eq. 3) and a pure-pursuit tracker -> (forward speed, yaw rate); in the ``default`` profile
  also the additions of ``avoidance`` (moving-obstacle check, brake, turn guard) and of the
  links (tall obstacles, turned directions, passing movers behind, arena boundary).
- ``make_expert_team(env, profile, overrides)``: one policy per agent, built from
  ``env.config`` and ``env.obs_layout(agent)`` only (never the scenario); profiles and dotted
  parameter names in ``agents.expert.profiles``.

Observations are read through the agent's named ``ObsLayout`` (start offsets resolved once) and
converted to plain floats, so one ``predict`` costs a few tens of microseconds at most. Each
policy's ``diagnostics`` (a dict of floats, refreshed by every single-observation ``predict``)
exposes its planned position and link state, see the classes.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping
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
from agents.expert.columns import (
    DRONE_MATE_COLUMNS,
    OBSTACLE_COLUMNS,
    ROVER_MATE_COLUMNS,
    TableColumns,
)
from agents.expert.follower import Obstacle, ObstacleLinkParams, ObstacleLinks
from agents.expert.formation import FormationParams
from agents.expert.impedance import ImpedanceParams, LeaderLink
from agents.expert.path import LeaderPath
from agents.expert.profiles import ExpertConfig, resolve_profile
from agents.expert.tracking import RoverTrackerParams, track_point

__all__ = [
    "DRONE_DIAGNOSTICS",
    "ROVER_DIAGNOSTICS",
    "ExpertDronePolicy",
    "ExpertRoverPolicy",
    "FormationParams",
    "arena_bounds",
    "make_expert_team",
]

logger = logging.getLogger(__name__)

DRONE_DIAGNOSTICS = ("planned_x", "planned_y", "apf_force", "commanded_speed")
"""Keys of ``ExpertDronePolicy.diagnostics``."""
ROVER_DIAGNOSTICS = (
    "planned_x",
    "planned_y",
    "link_state",
    "linked_obstacles",
    "link_dx",
    "link_dy",
    "desired_x",
    "desired_y",
    "reference_x",
    "reference_y",
    "aim_x",
    "aim_y",
)
"""Keys of ``ExpertRoverPolicy.diagnostics``."""


def _starts(layout: Any) -> dict[str, int]:
    return {name: s.start for name, s in layout.slices.items()}


def _rows(observation: np.ndarray) -> np.ndarray:
    """``observation`` as an array of finite numbers, shape (n,) or (batch, n); ValueError
    otherwise, before any state is touched (one NaN would corrupt the leader's path and the
    link state for the rest of the episode)."""
    obs = np.asarray(observation)
    if obs.ndim not in (1, 2):
        raise ValueError(f"expected an observation of shape (n,) or (batch, n), got {obs.shape}")
    if obs.dtype.kind not in "biuf":
        raise ValueError(f"observation is not numeric: got dtype {obs.dtype}")
    if not np.isfinite(obs).all():
        raise ValueError("observation contains NaN or inf")
    return obs


class _BasePolicy:
    """Shared ``predict`` plumbing: batches, episode starts, float32 output."""

    size: int
    _single: bool = False
    """Whether the current ``_act`` serves a single observation (diagnostics are kept)."""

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
            self._single = True
            return np.array(self._act(obs.tolist()), dtype=np.float32), state
        self._single = False
        return np.array([self._act(row) for row in obs.tolist()], dtype=np.float32), state

    def _act(self, vals: list[float]) -> tuple[float, ...]:
        raise NotImplementedError

    def reset(self) -> None:
        raise NotImplementedError


def _clip1(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


class ExpertDronePolicy(_BasePolicy):
    """Leader drone: APF (eq. 1) replanned every step, altitude hold on the goal height.

    ``diagnostics`` (after each single-observation ``predict``): ``planned_x``, ``planned_y``
    (the APF's next point: position + commanded velocity * dt, m), ``apf_force`` (|F_total|
    before clipping, force units), ``commanded_speed`` (commanded planar speed, m/s)."""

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
        self._ocols = TableColumns.of(layout, "obstacles", OBSTACLE_COLUMNS)
        self._mcols = TableColumns.of(layout, "teammates", DRONE_MATE_COLUMNS)
        self._vmax_xy, self._vmax_z = max_speed_xy, max_speed_z
        self._dt = dt
        self._escape = StallEscape(self.params, dt)
        self._diag = dict.fromkeys(DRONE_DIAGNOSTICS, 0.0)

    @property
    def diagnostics(self) -> dict[str, float]:
        """This step's planned point, APF force and commanded speed (see the class doc)."""
        return self._diag

    def reset(self) -> None:
        self._escape.reset()

    def _act(self, vals: list[float]) -> tuple[float, float, float]:
        p, i = self.params, self._i
        g = i["goal_rel"]
        gx, gy, gz = vals[g], vals[g + 1], vals[g + 2]
        ax, ay = attraction(gx, gy, p)
        rx, ry = obstacle_repulsion(vals, i["obstacles"], self._k, p, self._ocols)
        mx, my = mate_repulsion(vals, i["teammates"], self._t, p, self._mcols)
        rx, ry = rx + mx, ry + my
        fx, fy = ax + rx, ay + ry
        if p.escape:
            tx, ty = self._escape.update(math.hypot(gx, gy), rx, ry, ax, ay)
            fx, fy = fx + tx, fy + ty
        force = math.hypot(fx, fy)
        fx, fy = clip_norm(fx, fy, p.force_clip)
        gain = p.cruise_speed / p.k_att
        vx, vy = fx * gain, fy * gain
        if gz > p.climb_first_m:
            vx = vy = 0.0
        vz = p.kz * gz
        cx, cy = _clip1(vx / self._vmax_xy), _clip1(vy / self._vmax_xy)
        if self._single:
            d, q, dt = self._diag, i["position"], self._dt
            vx, vy = cx * self._vmax_xy, cy * self._vmax_xy
            d["planned_x"], d["planned_y"] = vals[q] + vx * dt, vals[q + 1] + vy * dt
            d["apf_force"], d["commanded_speed"] = force, math.hypot(vx, vy)
        return cx, cy, _clip1(vz / self._vmax_z)


class ExpertRoverPolicy(_BasePolicy):
    """Follower rover. Per step: read the obstacles and update the obstacle links (eq. 3); take
    the desired point p_d from the leader (``formation``: on its recorded path ``trail`` metres
    behind it, or beside it in the world frame); advance the impedance link (eq. 2) of the
    rover's reference point (its planned position) toward p_d -- along the path in the path
    frame, so the reference never leaves the path the drone flew; aim along the path from the
    rover's own nearest point on it, at the speed that closes the distance to the reference (in
    the world frame: at the reference led by its velocity; the rover's goal when close); steer
    the aim round linked obstacles; track it; then (additions) brake for static obstacles
    ahead, check the command against moving ones and never turn with a corner against a
    static one.

    Disconnect and reconnect (the paper): while linked to an obstacle the rover is disconnected
    from the leader: its reference no longer follows the leader but moves on along the leader's
    recorded path at the speed it had (at least ``links.coast_min_speed``; the link's mass
    without its spring and damper), while the rover is deflected round the linked obstacles.
    When the last link is released it reconnects: the link's state restarts from the rover's
    own (projected) position and velocity, so the spring pulls it back to p_d smoothly. A
    second, never-disconnected copy of the link keeps integrating: the planned position.

    ``diagnostics`` (after each single-observation ``predict``): ``planned_x``, ``planned_y``
    (m: the leader link's reference point, where the rover would be without deflection by
    ground obstacles), ``link_state`` (0 connected to the leader, 1 linked to an obstacle and
    disconnected), ``linked_obstacles`` (count), ``link_dx``, ``link_dy`` (m: Δx of eq. 2,
    planned minus desired point, in the plane), ``desired_x``, ``desired_y`` (m: p_d),
    ``reference_x``, ``reference_y`` (m: the reference point the rover follows now: the planned
    one until a disconnection, then the disconnected or reconnected one), ``aim_x``, ``aim_y``
    (m: the point the tracker steers to)."""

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
        ocols = TableColumns.of(layout, "obstacles", OBSTACLE_COLUMNS)
        self._mcols = TableColumns.of(layout, "teammates", ROVER_MATE_COLUMNS)
        self._vmax, self._wmax = max_speed, max_yaw_rate
        self._dt = dt
        self._on_path = self.formation.frame == "path"
        self._default_offset = self.formation.offset_for(follower_index)
        self._trail = self.formation.trail_for(follower_index)
        self._link = LeaderLink(self.impedance, dt)
        self._planned = LeaderLink(self.impedance, dt)
        self._path = LeaderPath()
        self._obstacles = ObstacleLinks(self.links_params, dt, bounds, ocols)
        self._check = MovingObstacleCheck(self.avoid)
        self._check.bounds = bounds
        self._mates: list[Obstacle] = []
        self._diag = dict.fromkeys(ROVER_DIAGNOSTICS, 0.0)
        self.reset()

    @property
    def diagnostics(self) -> dict[str, float]:
        """This step's planned and desired points, link state and Δx (see the class doc)."""
        return self._diag

    def reset(self) -> None:
        self._link.reset()
        self._planned.reset()
        self._path.reset()
        self._obstacles.reset()
        self._check.reset()
        self._offset: tuple[float, float] | None = None
        self._disconnected = False
        self._coast = (0.0, 0.0)
        """Disconnected reference: (arc length, speed) along the leader's path."""
        self._s_rover = 0.0

    @property
    def linked_to_obstacle(self) -> bool:
        """True while a temporary obstacle link is formed."""
        return self._obstacles.linked

    @property
    def disconnected(self) -> bool:
        """True while the rover is disconnected from its leader (linked to an obstacle)."""
        return self._disconnected

    def _act(self, vals: list[float]) -> tuple[float, float]:
        i = self._i
        px, py = vals[i["position"]], vals[i["position"] + 1]
        c, s = vals[i["heading"]], vals[i["heading"] + 1]
        obs = self._obstacles
        vi = i["velocity"]
        obs.update(vals, i["obstacles"], self._k, px, py, vals[i["speed"]], vals[vi], vals[vi + 1])
        ax, ay, speed = self._aim(vals, px, py)
        tr = self.tracker
        ax, ay = obs.steer(px, py, ax, ay, tr.tau, tr.cruise_speed)
        reverse = self.tracker.reverse_from_movers and obs.moving_linked
        v, w = track_point(ax - px, ay - py, c, s, tr, reverse_ok=reverse, speed=speed)
        others = self._with_mates(vals, px, py) if self._t_valid(vals) else obs.seen
        v = brake(others, px, py, c, s, v, self.brake)
        v, w = self._check.choose(others, px, py, c, s, v, w, (ax, ay))
        if not self._check.active:  # an evasion already keeps clear of static obstacles
            v, w = turn_guard(obs.seen, px, py, c, s, v, w, self.brake)
        if self._single:
            self._diag["aim_x"], self._diag["aim_y"] = ax, ay
        return _clip1(v / self._vmax), _clip1(w / self._wmax)

    def _aim(self, vals: list[float], px: float, py: float) -> tuple[float, float, float | None]:
        """Aim point and desired speed (None: the tracker's own) of this step."""
        i = self._i
        lr, lv = i["leader_rel"], i["leader_vel"]
        lx, ly = px + vals[lr], py + vals[lr + 1]
        lvx, lvy = vals[lv], vals[lv + 1]
        if self._offset is None:
            fm = self.formation
            self._offset = (-vals[lr], -vals[lr + 1]) if fm.from_start else self._default_offset
        self._path.add(lx, ly)
        if self._on_path:
            ax, ay, speed = self._aim_on_path(vals, px, py, math.hypot(lvx, lvy))
        else:
            ax, ay, speed = self._aim_in_plane(vals, px, py, lx, ly, lvx, lvy)
        g = i["goal_rel"]
        gx, gy = vals[g], vals[g + 1]
        if math.hypot(gx, gy) < self.formation.goal_capture_radius:
            return px + gx, py + gy, None
        return ax, ay, speed

    def _linked_now(self) -> bool:
        """Whether the rover is disconnected this step (linked, with ``links.disconnect``)."""
        return self._obstacles.linked and self.links_params.disconnect

    def _aim_on_path(
        self, vals: list[float], px: float, py: float, leader_speed: float
    ) -> tuple[float, float, float]:
        """Path frame: the link acts on the arc length along the leader's path."""
        path, link = self._path, self._link
        length = path.length
        s_d = length - self._trail
        v_d = leader_speed if s_d > 0.0 else 0.0
        s_d = max(s_d, 0.0)
        self._planned.step(s_d, 0.0, v_d, 0.0)
        s_rov = path.project(px, py, self._s_rover - 0.3, min(self._s_rover + 1.0, length))
        self._s_rover = s_rov
        if self._linked_now():
            if not self._disconnected:
                self._start_coast(link.x, link.vx)
            s_ref, v_ref = self._coast_step(length)
        else:
            if self._disconnected:  # reconnect from where the rover is
                v = self._i["velocity"]
                _, _, ux, uy = path.point(s_rov)
                link.restart(s_rov, 0.0, vals[v] * ux + vals[v + 1] * uy, 0.0)
                self._disconnected = False
            link.step(s_d, 0.0, v_d, 0.0)
            s_ref, v_ref = min(link.x, length), link.vx
        if self._single:
            self._record_path(s_d, s_ref)
        tr = self.tracker
        s_aim = s_ref + tr.lookahead_s * v_ref
        if self._disconnected:  # head for the reference, round the linked obstacles
            ax, ay, _, _ = path.point(max(s_aim, s_rov + tr.path_lookahead_m))
            return ax, ay, None
        ax, ay, _, _ = path.point(max(min(s_rov + tr.path_lookahead_m, s_aim), s_rov))
        return ax, ay, (s_aim - s_rov) / tr.tau

    def _aim_in_plane(
        self,
        vals: list[float],
        px: float,
        py: float,
        lx: float,
        ly: float,
        lvx: float,
        lvy: float,
    ) -> tuple[float, float, None]:
        """World frame: a planar link to the leader plus the offset."""
        link = self._link
        ox, oy = self._offset
        dx, dy = lx + ox, ly + oy
        self._planned.step(dx, dy, lvx, lvy)
        if self._linked_now():
            if not self._disconnected:
                self._start_coast(self._path.length, math.hypot(link.vx, link.vy))
            s, v = self._coast_step(self._path.length)
            x, y, ux, uy = self._path.point(s)
            rx, ry, rvx, rvy = x + ox, y + oy, v * ux, v * uy
        else:
            if self._disconnected:  # reconnect from where the rover is
                vi = self._i["velocity"]
                link.restart(px, py, vals[vi], vals[vi + 1])
                self._disconnected = False
            rx, ry = link.step(dx, dy, lvx, lvy)
            rvx, rvy = link.vx, link.vy
        if self._single:
            self._record_plane(dx, dy)
            self._diag["reference_x"], self._diag["reference_y"] = rx, ry
        lead = self.tracker.lookahead_s
        return rx + lead * rvx, ry + lead * rvy, None

    def _start_coast(self, s: float, v: float) -> None:
        """Disconnect: the reference moves on along the path from arc length ``s``."""
        self._coast = (s, max(v, self.links_params.coast_min_speed))
        self._disconnected = True

    def _coast_step(self, s_max: float) -> tuple[float, float]:
        """One period of the disconnected reference (at most to ``s_max``): arc length and
        speed along the path."""
        s, v = self._coast
        s_next = s + v * self._dt
        if s_next >= s_max:
            self._coast = (max(s, s_max), v)
            return self._coast[0], 0.0
        self._coast = (s_next, v)
        return s_next, v

    def _record_path(self, s_d: float, s_ref: float) -> None:
        d, path = self._diag, self._path
        x, y, _, _ = path.point(self._planned.x)
        xd, yd, _, _ = path.point(s_d)
        d["reference_x"], d["reference_y"], _, _ = path.point(s_ref)
        d["planned_x"], d["planned_y"] = x, y
        d["desired_x"], d["desired_y"] = xd, yd
        d["link_dx"], d["link_dy"] = x - xd, y - yd
        self._record_links()

    def _record_plane(self, dx: float, dy: float) -> None:
        d, plan = self._diag, self._planned
        d["planned_x"], d["planned_y"] = plan.x, plan.y
        d["link_dx"], d["link_dy"] = plan.dx, plan.dy
        d["desired_x"], d["desired_y"] = dx, dy
        self._record_links()

    def _record_links(self) -> None:
        d = self._diag
        d["link_state"] = 1.0 if self._disconnected else 0.0
        d["linked_obstacles"] = float(len(self._obstacles.links))

    def _t_valid(self, vals: list[float]) -> bool:
        return vals[self._i["teammates"] + self._mcols["valid"]] >= 0.5

    def _with_mates(self, vals: list[float], px: float, py: float) -> list[Obstacle]:
        """Observed obstacles plus the other rovers (as obstacles of ``mate_radius``)."""
        out = self._mates
        out[:] = self._obstacles.seen
        b0, r, reach = self._i["teammates"], self.formation.mate_radius, self.formation.mate_range
        c = self._mcols
        idx, idy, ivx, ivy, ivalid = c["dx"], c["dy"], c["vx"], c["vy"], c["valid"]
        for k in range(self._t):
            b = b0 + c.stride * k
            dx, dy = vals[b + idx], vals[b + idy]
            if vals[b + ivalid] >= 0.5 and dx * dx + dy * dy < reach * reach:
                out.append(Obstacle(px + dx, py + dy, r, vals[b + ivx], vals[b + ivy]))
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
    profile: str = "default",
    overrides: Mapping[str, Any] | None = None,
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

    ``profile``: ``"default"`` (the paper's controller with every addition) or ``"paper"`` (the
    paper's controller alone), see ``agents.expert.profiles``; ``overrides``: dotted parameter
    names -> values (or strings), e.g. ``{"impedance.stiffness": 4.0}``. A parameter group given
    as a dataclass (``apf=``, ``impedance=``, ...) replaces that group of the profile whole.
    ``paper_faithful=True`` is ``profile="paper"``. ``bounds``: the arena ``(x_min, x_max,
    y_min, y_max)`` the rovers keep inside; ``"auto"`` takes it from ``env.config`` (see
    ``arena_bounds``), None ignores the boundary."""
    cfg = env.config
    if cfg.action_mode != "velocity":
        raise ValueError(f"the expert needs action_mode='velocity', got {cfg.action_mode!r}")
    if paper_faithful:
        if profile not in ("default", "paper"):
            raise ValueError(f"paper_faithful=True contradicts profile={profile!r}")
        profile = "paper"
    conf = _with_groups(
        resolve_profile(profile, overrides),
        apf=apf,
        impedance=impedance,
        links=links,
        tracker=tracker,
        formation=formation,
        avoid=avoid,
        brake=brake,
    )
    dt = 1.0 / cfg.sim.ctrl_hz
    if bounds == "auto":
        bounds = arena_bounds(cfg)
    team: dict[str, _BasePolicy] = {}
    followers: dict[str, int] = {}
    for agent in env.possible_agents:
        layout = env.obs_layout(agent)
        if agent.startswith("drone"):
            team[agent] = ExpertDronePolicy(
                layout, conf.apf, cfg.drone.max_speed_xy, cfg.drone.max_speed_z, dt
            )
            continue
        leader = env.leader_of(agent)
        k = followers.get(leader, 0)
        followers[leader] = k + 1
        team[agent] = ExpertRoverPolicy(
            layout,
            impedance=conf.impedance,
            links=conf.links,
            tracker=conf.tracker,
            formation=conf.formation,
            avoid=conf.avoid,
            brake=conf.brake,
            follower_index=k,
            bounds=bounds,
            max_speed=cfg.rover.max_speed,
            max_yaw_rate=cfg.rover.max_yaw_rate,
            dt=dt,
        )
    logger.debug("expert team (%s) for %s", profile, sorted(team))
    return team


def _with_groups(conf: ExpertConfig, **groups: Any) -> ExpertConfig:
    """``conf`` with the groups given (not None) replaced whole."""
    given = {k: v for k, v in groups.items() if v is not None}
    return dataclasses.replace(conf, **given) if given else conf
