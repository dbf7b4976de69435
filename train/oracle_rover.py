"""A privileged rover teacher for ``python -m train.distill``: the expert rover whose
moving-obstacle check knows where every moving obstacle will be.

The expert rover's ``MovingObstacleCheck`` rolls its candidate arcs out against moving
obstacles at their observed constant velocity; a ping-pong crosser that turns round inside the
2 s horizon is predicted wrongly, and most of the rover's collisions on the failure suite
happen while that check is evading (``train/README.md``). ``OracleRoverTeacher`` is the same
expert with one change: each moving obstacle's displacement over the horizon is read from the
scenario's motion model at the env's clock (``Motion.position_at``), not extrapolated. It is
privileged (it reads the env's scenario and time, which no deployed policy sees) and serves only
as a teacher: the student, a threat residual on the plain expert rover, sees the observation
only and must learn what it can of that foresight (learning from a privileged teacher).

The teacher is stateful like the expert (links, evasion), so ``advance`` runs it on every env
step's observation; ``corrected`` returns its action for the current step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from agents.expert import make_expert_team
from agents.expert.avoidance import MovingObstacleCheck
from agents.expert.follower import Obstacle

MATCH_DISTANCE_M = 0.35
"""An observed obstacle is the scenario's moving obstacle whose centre is nearest, if within this
(the observation's centre of a round obstacle is exact up to float32 rounding)."""

Movers = Callable[[], tuple[float, list[tuple[Any, tuple[float, float]]]]]
"""``() -> (t, [(obstacle spec, its centre now), ...])`` for the scenario's moving obstacles."""


class OracleCheck(MovingObstacleCheck):
    """``MovingObstacleCheck`` predicting moving obstacles by their true future (``movers``);
    an obstacle it cannot match to the scenario keeps the constant-velocity prediction."""

    def __init__(self, base: MovingObstacleCheck, movers: Movers):
        super().__init__(base.p)
        self.bounds = base.bounds
        self._movers = movers

    def _future(self, ob: Obstacle, n: int) -> list[tuple[float, float]] | None:
        t0, movers = self._movers()
        best, best_d = None, MATCH_DISTANCE_M
        for spec, now in movers:
            d = math.hypot(now[0] - ob.cx, now[1] - ob.cy)
            if d < best_d:
                best, best_d = (spec, now), d
        if best is None:
            return None
        spec, now = best
        out = []
        for t in self._times[:n]:
            x, y = spec.motion.position_at(spec.position, t0 + t)
            out.append((x - now[0], y - now[1]))
        return out

    def _path_margin(
        self, arc, ob: Obstacle, n: int, clearance: float, px: float, py: float, c: float, s: float
    ) -> float:
        moving = abs(ob.vx) + abs(ob.vy) > self.p.moving_speed
        disp = self._future(ob, n) if moving else None
        if disp is None:
            return super()._path_margin(arc, ob, n, clearance, px, py, c, s)
        return _closest_approach(arc, disp, ob, n, clearance, px, py, c, s)


def _closest_approach(
    arc: Sequence[tuple[float, float]],
    disp: Sequence[tuple[float, float]],
    ob: Obstacle,
    n: int,
    clearance: float,
    px: float,
    py: float,
    c: float,
    s: float,
) -> float:
    """``MovingObstacleCheck._path_margin`` with the obstacle displaced by ``disp[k]`` at the
    ``k``-th instant instead of ``velocity * t``."""
    need = ob.radius + clearance
    rx, ry = px - ob.cx, py - ob.cy
    ax, ay = rx, ry
    d0 = math.hypot(ax, ay)
    worst = math.inf
    for k in range(n):
        bx, by = arc[k]
        ox, oy = disp[k]
        dx, dy = rx + c * bx - s * by - ox, ry + s * bx + c * by - oy
        ex, ey = dx - ax, dy - ay
        ee = ex * ex + ey * ey
        f = -(ax * ex + ay * ey) / ee if ee > 1e-12 else 0.0
        f = min(max(f, 0.0), 1.0)
        dist = math.hypot(ax + f * ex, ay + f * ey)
        ax, ay = dx, dy
        m = dist - need
        if m < worst and (m >= 0.0 or dist < d0 - 0.01):
            worst = m
    return worst


def scenario_movers(env: Any) -> Movers:
    """The ``Movers`` of ``env``'s current scenario at its clock (read at each call)."""

    def movers() -> tuple[float, list[tuple[Any, tuple[float, float]]]]:
        t = float(env.t)
        specs = [o for o in env.scenario.obstacles if o.moving]
        return t, [(o, o.motion.position_at(o.position, t)) for o in specs]

    return movers


class OracleRoverTeacher:
    """The expert rover with an ``OracleCheck``, run alongside the learner's base expert."""

    def __init__(self, env: Any, agent: str):
        self.expert = make_expert_team(env)[agent]
        self.expert._check = OracleCheck(self.expert._check, scenario_movers(env))
        self.expert.reset()
        self._action: np.ndarray | None = None

    def advance(self, obs: np.ndarray) -> None:
        """Decide this env step (every step: the expert's state follows the episode)."""
        self._action = np.asarray(self.expert.predict(obs)[0], np.float32)

    def corrected(self, obs: np.ndarray, base: np.ndarray) -> np.ndarray:
        """The teacher's action this step (``base`` itself where it agrees)."""
        if self._action is None:
            raise RuntimeError("OracleRoverTeacher.corrected before advance")
        return base if np.array_equal(self._action, base) else self._action
