"""The moving obstacles of every world, evaluated in one pass: ``Motion.position_at`` and
``velocity_at`` (``hetswarm_marl.sim.motion``) as numpy over all moving obstacles, grouped by
motion kind, each at its own world's time. Same operations as the scalar functions (segment
lengths and loop totals are computed once, by the same Python expressions); the circle's
``cos``/``sin`` go element by element through ``math`` (see ``exact``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.scenarios.spec import ObstacleSpec


@dataclass(frozen=True)
class MovingRef:
    """Where a moving obstacle lives: world, slot in that world's obstacle arrays, spec."""

    world: int
    slot: int
    spec: ObstacleSpec


class MotionBatch:
    """All moving obstacles of all worlds; ``at(t)`` gives positions and velocities."""

    def __init__(self, refs: list[MovingRef]):
        self.refs = refs
        self.world = np.array([r.world for r in refs], np.intp)
        self.slot = np.array([r.slot for r in refs], np.intp)
        self.spans: dict[int, tuple[int, int]] = {}
        """Per world with moving obstacles: its (start, stop) in ``refs`` (grouped by world)."""
        for i, r in enumerate(refs):
            start, _ = self.spans.get(r.world, (i, i))
            self.spans[r.world] = (start, i + 1)
        groups = (
            ("linear", _linear_table, _linear_at),
            ("circular", _circle_table, _circle_at),
            ("waypoints", _loop_table, _loop_at),
        )
        self._groups = []
        for kind, table, fn in groups:
            idx = np.array([i for i, r in enumerate(refs) if r.spec.motion.kind == kind], np.intp)
            if idx.size:
                self._groups.append((idx, table([refs[i].spec for i in idx]), fn))

    def __len__(self) -> int:
        return len(self.refs)

    def at(self, t_world: np.ndarray, velocity: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Positions (..., M, 2) and velocities (..., M, 2; zeros without ``velocity``) of
        every moving obstacle at its world's time: ``t_world`` is (W,) or (K, W) for K time
        sets at once."""
        t = t_world[..., self.world]
        pos = np.zeros((*t.shape, 2))
        vel = np.zeros((*t.shape, 2))
        for idx, table, fn in self._groups:
            p, v = fn(table, t[..., idx], velocity)
            pos[..., idx, :] = p
            if velocity:
                vel[..., idx, :] = v
        return pos, vel


def _s(table: dict, t: np.ndarray) -> np.ndarray:
    return table["speed"] * (t + table["phase"])


def _linear_table(specs: list[ObstacleSpec]) -> dict:
    a = np.array([s.motion.points[0] for s in specs], np.float64).reshape(-1, 2)
    b = np.array([s.motion.points[1] for s in specs], np.float64).reshape(-1, 2)
    length = np.array(
        [math.hypot(bb[0] - aa[0], bb[1] - aa[1]) for aa, bb in zip(a, b, strict=True)]
    )
    zero = length == 0.0
    return {
        "speed": np.array([s.motion.speed for s in specs], np.float64),
        "phase": np.array([s.motion.phase_s for s in specs], np.float64),
        "a": a,
        "d": b - a,
        "length": np.where(zero, 1.0, length),
        "zero": zero[:, None],
        "any_zero": bool(zero.any()),
    }


def _linear_at(tb: dict, t: np.ndarray, velocity: bool) -> tuple[np.ndarray, np.ndarray]:
    """``_ping_pong`` and the linear branch of ``velocity_at`` (a zero-length segment rests
    at its start; its length stands in as 1 so nothing divides by zero)."""
    s, length, a, d = _s(tb, t), tb["length"], tb["a"], tb["d"]
    twice = 2 * length
    u = np.mod(s, twice)
    f = np.where(u > length, twice - u, u) / length
    pos = a + f[..., None] * d
    if tb["any_zero"]:
        pos = np.where(tb["zero"], a, pos)
    if not velocity:
        return pos, None
    k = np.where(u <= length, 1.0, -1.0) * tb["speed"] / length
    vel = k[..., None] * d
    if tb["any_zero"]:
        vel = np.where(tb["zero"], 0.0, vel)
    return pos, vel


def _circle_table(specs: list[ObstacleSpec]) -> dict:
    return {
        "speed": np.array([s.motion.speed for s in specs], np.float64),
        "phase": np.array([s.motion.phase_s for s in specs], np.float64),
        "c": np.array([s.motion.points[0] for s in specs], np.float64).reshape(-1, 2),
        "radius": np.array([s.motion.radius for s in specs], np.float64),
    }


def _circle_at(tb: dict, t: np.ndarray, velocity: bool) -> tuple[np.ndarray, np.ndarray]:
    ang = _s(tb, t) / tb["radius"]
    c, sn, r = ex.cos(ang), ex.sin(ang), tb["radius"]
    pos = np.stack([tb["c"][:, 0] + r * c, tb["c"][:, 1] + r * sn], axis=-1)
    if not velocity:
        return pos, None
    v = tb["speed"]
    return pos, np.stack([-v * sn, v * c], axis=-1)


def _loop_table(specs: list[ObstacleSpec]) -> dict:
    n_max = max((len(s.motion.points) for s in specs), default=0)
    m = len(specs)
    a, b = np.zeros((m, n_max, 2)), np.zeros((m, n_max, 2))
    lengths = np.zeros((m, n_max))
    total = np.zeros(m)
    count = np.zeros(m, np.intp)
    for i, s in enumerate(specs):
        pts = s.motion.points
        segs = [(pts[k], pts[(k + 1) % len(pts)]) for k in range(len(pts))]
        seg_len = [math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in segs]
        n = len(pts)
        a[i, :n], b[i, :n] = [p for p, _ in segs], [q for _, q in segs]
        lengths[i, :n] = seg_len
        total[i] = sum(seg_len)
        count[i] = n
    first = a[:, 0] if n_max else np.zeros((m, 2))
    return {
        "speed": np.array([s.motion.speed for s in specs], np.float64),
        "phase": np.array([s.motion.phase_s for s in specs], np.float64),
        "a": a,
        "d": b - a,
        "length": lengths,
        "total": total,
        "count": count,
        "first": first,
    }


def _loop_at(tb: dict, t: np.ndarray, velocity: bool) -> tuple[np.ndarray, np.ndarray]:
    """``_loop`` and ``_loop_velocity``: walk the segments, subtracting each length in turn."""
    speed, total, length, d = tb["speed"], tb["total"], tb["length"], tb["d"]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.mod(_s(tb, t), total)
        pos = np.broadcast_to(tb["first"], (*u.shape, 2))
        vel = np.zeros((*u.shape, 2))
        found = np.broadcast_to(total == 0.0, u.shape)
        for k in range(length.shape[1]):
            seg = length[:, k]
            live = ~found & (k < tb["count"])
            hit = live & (u <= seg) & (seg > 0)
            f = (u / seg)[..., None]
            pos = np.where(hit[..., None], tb["a"][:, k] + f * d[:, k], pos)
            vel = np.where(hit[..., None], speed[:, None] * d[:, k] / seg[:, None], vel)
            found = found | hit
            u = np.where(live & ~hit, u - seg, u)
    return pos, (vel if velocity else None)
