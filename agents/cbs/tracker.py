"""``CBSPolicy``: follows its agent's CBS route in the env's action space (``agents.base.Policy``).

Time is counted internally (predict calls / control rate); ``reset()`` (or a truthy
``episode_start``) starts a new episode from the initial plan. The policies of one layer share
its ``LayerPlanner``, so resetting one resets the layer's plan for all of them: reset them all
together, at the start of an episode (a plan is for one concrete scenario; build a new team for
a new layout).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.cbs.control import TrackerParams, drone_velocity, rover_command
from agents.cbs.layer import LayerPlanner
from agents.cbs.route import Route
from hetswarm_marl.config import QuadrotorParams, RoverParams
from hetswarm_marl.envs.layout import ObsLayout


class CBSPolicy:
    """Path follower of one drone or rover on a (shared) CBS layer plan."""

    def __init__(
        self,
        agent: str,
        layout: ObsLayout,
        layer: LayerPlanner,
        vehicle: QuadrotorParams | RoverParams,
        ctrl_hz: float = 48.0,
        params: TrackerParams | None = None,
    ):
        self.agent, self.layout, self.layer = agent, layout, layer
        self.is_drone = isinstance(vehicle, QuadrotorParams)
        self.vehicle = vehicle
        self.dt = 1.0 / ctrl_hz
        self.params = params or layer.params.tracker
        self.reset()

    def reset(self) -> None:
        self._steps = 0
        self._s = 0.0
        self._route: Route | None = None
        self._stopped = False
        self.layer.reset()

    @property
    def route(self) -> Route:
        """The route being followed (the initial plan before the first ``predict``)."""
        return self._route or self.layer.routes[self.agent]

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if episode_start is not None and np.any(episode_start):
            self.reset()
        f = self.layout.unpack(np.asarray(observation, np.float32))
        pos = np.asarray(f["position"], float)
        t = self._steps * self.dt
        self._steps += 1
        route = self.layer.route(self.agent, t, pos)
        if route is not self._route:
            self._route, self._s = route, 0.0
        target, to_goal = self._target(route, pos, t)
        if target is None:
            return np.zeros(3 if self.is_drone else 2, np.float32), state
        if self.is_drone:
            return self._drone_action(pos, target, to_goal), state
        heading = math.atan2(float(f["heading"][1]), float(f["heading"][0]))
        return self._rover_action(pos, heading, target, to_goal), state

    def _target(self, route: Route, pos: np.ndarray, t: float) -> tuple[np.ndarray | None, float]:
        """The pursued point and the remaining distance, or ``(None, 0)`` to stand still."""
        p = self.params
        goal = route.goal
        d_goal = float(np.hypot(*(goal[:2] - pos[:2])))
        self._stopped = d_goal < (p.resume_radius_m if self._stopped else p.stop_radius_m)
        if self._stopped:
            return None, 0.0
        line = route.line
        self._s = max(self._s, line.project(pos, s_min=self._s, window=1.0))
        s_target = min(self._s + p.lookahead_m, route.scheduled_arclength(t, p.schedule_lead_s))
        if s_target <= self._s + 0.02 and s_target < line.length:
            return None, 0.0  # ahead of the conflict-free schedule: wait
        to_goal = max(line.length - self._s, d_goal)
        target = line.at(s_target)
        if self.is_drone and len(target) == 2:
            target = np.array([*target, self.layer.spec.flight_height_m])
        return target, to_goal

    def _drone_action(self, pos: np.ndarray, target: np.ndarray, to_goal: float) -> np.ndarray:
        v = drone_velocity(pos, target, to_goal, self.params)
        q = self.vehicle
        scale = np.array([q.max_speed_xy, q.max_speed_xy, q.max_speed_z])
        return np.clip(v / scale, -1.0, 1.0).astype(np.float32)

    def _rover_action(self, pos, heading: float, target: np.ndarray, to_goal: float) -> np.ndarray:
        v, w = rover_command(pos, heading, target, to_goal, self.params)
        r = self.vehicle
        return np.clip(np.array([v / r.max_speed, w / r.max_yaw_rate]), -1.0, 1.0).astype(
            np.float32
        )
