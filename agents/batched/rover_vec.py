"""VectorRover: ``ExpertRoverPolicy`` (path frame, paper-mode impedance) over rows of a batch.

Row ``i`` of ``act`` equals what an ``ExpertRoverPolicy`` fed row ``i``'s observations alone
returns, bit for bit: the same float64 operations in the same order. Vectorised (numpy over
rows, per-row state arrays): the obstacle table and the link radius, the leader's recorded
path (``RowPaths``: breadcrumbs, projection, lookups), the impedance link (eq. 2) with its
disconnection, coasting and reconnection, the goal capture, the tracker, the brake and turn
guard filters and the moving-obstacle relevance test. Per row, with the scalar code on
``Obstacle`` objects, only where it acts: obstacle links (rows linked or near a link radius:
matching, hysteresis, ``ObstacleLinks.steer``), the moving-obstacle check (rows with a
relevant mover: ``MovingObstacleCheck.choose``, one object per row keeps its commitment), and
the brake / turn guard entries the filters let through. ``math.hypot``, ``math.atan2`` and
``**`` go element by element (``hetswarm_marl.envs.vector.exact``).

The scalar expert's ``diagnostics`` and its ``planned`` link twin (which only feeds them in the
path frame) are not kept.
"""

from __future__ import annotations

import itertools

import numpy as np

from agents.batched.rover_path import RowPaths
from agents.batched.rover_rows import brake_row, guard_row, update_links
from agents.batched.rover_tables import (
    Table,
    brake_candidates,
    guard_candidates,
    link_candidates,
    mates_table,
    nominal_clear,
    read_table,
    relevant_moving,
)
from agents.expert.avoidance import MovingObstacleCheck
from agents.expert.expert import ExpertRoverPolicy
from agents.expert.follower import ObstacleLinks
from agents.expert.tracking import wrap_angle
from hetswarm_marl.envs.vector import exact as ex


def supported(expert: ExpertRoverPolicy) -> bool:
    """Whether ``VectorRover`` covers ``expert``'s configuration (path frame, paper mode)."""
    return expert.formation.frame == "path" and expert.impedance.mode == "paper"


def _pow(x: np.ndarray, e: float) -> np.ndarray:
    """Python's ``x ** e`` elementwise (libm ``pow``)."""
    return np.fromiter(map(pow, x.tolist(), itertools.repeat(e)), np.float64, x.size)


def _clip1(x: np.ndarray) -> np.ndarray:
    return np.where(x < -1.0, -1.0, np.where(x > 1.0, 1.0, x))


class VectorRover:
    """``batch_size`` rover experts configured as ``template`` (see the module docstring)."""

    def __init__(self, template: ExpertRoverPolicy, batch_size: int):
        if not supported(template):
            raise ValueError("VectorRover needs formation.frame='path' and impedance.mode='paper'")
        e = template
        self.size, self.batch_size = e.size, batch_size
        self.links_p, self.tracker, self.formation = e.links_params, e.tracker, e.formation
        self.avoid, self.brake = e.avoid, e.brake
        self._i, self._k, self._t, self._mcols = e._i, e._k, e._t, e._mcols
        self._ocols = e._obstacles.cols
        self._vmax, self._wmax, self._dt, self._trail = e._vmax, e._wmax, e._dt, e._trail
        self._ad, self._bd = e._link._ad, e._link._bd
        self._damping = e.impedance.damping
        self._alpha = e._obstacles._alpha
        bounds = e._check.bounds
        self._bounds = e._obstacles.bounds
        self._links = [
            ObstacleLinks(self.links_p, self._dt, bounds, self._ocols) for _ in range(batch_size)
        ]
        self._checks = [MovingObstacleCheck(self.avoid) for _ in range(batch_size)]
        for check in self._checks:
            check.bounds = bounds
        self._check_vmax = self._checks[0]._vmax
        self._times = np.array(self._checks[0]._times)
        self.path = RowPaths(batch_size)
        z = np.zeros(batch_size)
        self.st = {
            name: z.copy()
            for name in ("link_x", "link_vx", "coast_s", "coast_v", "s_rover", "avg_speed")
        }
        self.flags = {name: np.zeros(batch_size, bool) for name in ("started", "disc", "linked")}
        self.reset(np.arange(batch_size))

    def reset(self, g: np.ndarray) -> None:
        """Fresh episodes for rows ``g`` (int array)."""
        self.path.reset(g)
        for arr in self.st.values():
            arr[g] = 0.0
        self.st["avg_speed"][g] = self.links_p.speed_ref
        for arr in self.flags.values():
            arr[g] = False
        for k in g.tolist():
            self._links[k].reset()
            self._checks[k].reset()

    @property
    def linked(self) -> np.ndarray:
        """(B,) bool: rows linked to an obstacle."""
        return self.flags["linked"]

    @property
    def disconnected(self) -> np.ndarray:
        """(B,) bool: rows disconnected from the leader."""
        return self.flags["disc"]

    @property
    def evading(self) -> np.ndarray:
        """(B,) bool: rows whose moving-obstacle check replaced the command."""
        return np.array([c.active for c in self._checks])

    # ------------------------------------------------------------------ one step
    def act(self, vals: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Actions (n, 2) float64 for float64 observations ``vals`` of rows ``g``."""
        i = self._i
        px, py = vals[:, i["position"]], vals[:, i["position"] + 1]
        c, s = vals[:, i["heading"]], vals[:, i["heading"] + 1]
        vx, vy = vals[:, i["velocity"]], vals[:, i["velocity"] + 1]
        seen, defl = self._update_links(vals, g, px, py, vx, vy)
        linked = self.flags["linked"][g]
        ax, ay, speed, has_speed = self._aim(vals, g, px, py, vx, vy, linked)
        ax, ay, reverse = self._steer(g, px, py, ax, ay, linked, defl)
        v, w = self._track(ax - px, ay - py, c, s, speed, has_speed, reverse)
        others = seen
        if self._t:
            mates = mates_table(
                vals,
                i["teammates"],
                self._t,
                self._mcols,
                px,
                py,
                self.formation.mate_radius,
                self.formation.mate_range,
            )
            others = seen.join(mates)
        v = self._brake(others, px, py, c, s, v)
        v, w, active = self._choose(g, others, px, py, c, s, v, w, ax, ay)
        v, w = self._guard(seen, px, py, c, s, v, w, ~active)
        out = np.empty((len(g), 2))
        out[:, 0], out[:, 1] = _clip1(v / self._vmax), _clip1(w / self._wmax)
        return out

    def _update_links(self, vals, g, px, py, vx, vy) -> tuple[Table, np.ndarray]:
        """``ObstacleLinks.update``: running speed and deflection, table, links."""
        p, i = self.links_p, self._i
        avg = self.st["avg_speed"][g]
        avg = avg + self._alpha * (np.abs(vals[:, i["speed"]]) - avg)
        self.st["avg_speed"][g] = avg
        lo, hi = p.k_scale_range
        scale = ex.py_min(ex.py_max(avg / p.speed_ref, lo), hi)
        defl = ex.py_max(p.k_impf * scale * p.r_imp, p.min_clearance)
        seen = read_table(
            vals, i["obstacles"], self._k, self._ocols, px, py, p.static_range, p.moving_range
        )
        linked = self.flags["linked"]
        todo = linked[g] | link_candidates(seen, p, px, py, vx, vy)
        for k in np.flatnonzero(todo).tolist():
            row = int(g[k])
            links = self._links[row]
            update_links(
                links, seen.objects(k), float(px[k]), float(py[k]), float(vx[k]), float(vy[k])
            )
            linked[row] = bool(links.links)
        return seen, defl

    def _aim(self, vals, g, px, py, vx, vy, linked) -> tuple[np.ndarray, ...]:
        """``_aim`` with ``_aim_on_path``: aim point, desired speed and whether it is given."""
        i, tr, path, st = self._i, self.tracker, self.path, self.st
        lr, lv = i["leader_rel"], i["leader_vel"]
        path.add(g, px + vals[:, lr], py + vals[:, lr + 1])
        gx, gy = vals[:, i["goal_rel"]], vals[:, i["goal_rel"] + 1]
        n = len(g)
        hyp = ex.hypot(np.concatenate((vals[:, lv], gx)), np.concatenate((vals[:, lv + 1], gy)))
        leader_speed, goal_d = hyp[:n], hyp[n:]
        length = path.length(g)
        s_d = length - self._trail
        v_d = np.where(s_d > 0.0, leader_speed, 0.0)
        s_d = ex.py_max(s_d, 0.0)
        s_rover = st["s_rover"][g]
        s_rov = path.project(g, px, py, s_rover - 0.3, ex.py_min(s_rover + 1.0, length), length)
        st["s_rover"][g] = s_rov
        now = linked if self.links_p.disconnect else np.zeros(n, bool)
        s_ref, v_ref, disc = self._reference(g, vx, vy, s_d, v_d, s_rov, length, now)
        s_aim = s_ref + tr.lookahead_s * v_ref
        q = np.where(
            disc,
            ex.py_max(s_aim, s_rov + tr.path_lookahead_m),
            ex.py_max(ex.py_min(s_rov + tr.path_lookahead_m, s_aim), s_rov),
        )
        ax, ay, _, _ = path.point(g, q, length)
        speed = (s_aim - s_rov) / tr.tau
        cap = goal_d < self.formation.goal_capture_radius
        ax, ay = np.where(cap, px + gx, ax), np.where(cap, py + gy, ay)
        return ax, ay, speed, ~(disc | cap)

    def _reference(self, g, vx, vy, s_d, v_d, s_rov, length, now) -> tuple[np.ndarray, ...]:
        """The reference's arc length and speed: coasting while disconnected (``now``), else
        the link's step (restarted from the rover on reconnection)."""
        st, fl = self.st, self.flags
        x, xv, cs, cv = st["link_x"][g], st["link_vx"][g], st["coast_s"][g], st["coast_v"][g]
        disc, started = fl["disc"][g], fl["started"][g]
        begin = now & ~disc
        cs = np.where(begin, x, cs)
        cv = np.where(begin, ex.py_max(xv, self.links_p.coast_min_speed), cv)
        nxt = cs + cv * self._dt
        hit = nxt >= length
        coast_s = np.where(hit, ex.py_max(cs, length), nxt)
        cs = np.where(now, coast_s, cs)
        back = ~now & disc
        if back.any():
            rows = g[back]
            _, _, ux, uy = self.path.point(rows, s_rov[back], length[back])
            x[back], xv[back] = s_rov[back], vx[back] * ux + vy[back] * uy
            started[back] = True
        a11, a12, a21, a22 = self._ad
        b1, b2 = self._bd
        e, ev = np.where(started, x, s_d) - s_d, np.where(started, xv, 0.0) - v_d
        f = -self._damping * v_d
        e, ev = a11 * e + a12 * ev + b1 * f, a21 * e + a22 * ev + b2 * f
        x = np.where(now, x, s_d + v_d * self._dt + e)
        xv = np.where(now, xv, v_d + ev)
        st["link_x"][g], st["link_vx"][g] = x, xv
        st["coast_s"][g], st["coast_v"][g] = cs, cv
        fl["started"][g] = started | ~now
        fl["disc"][g] = now
        s_ref = np.where(now, coast_s, ex.py_min(x, length))
        v_ref = np.where(now, np.where(hit, 0.0, cv), xv)
        return s_ref, v_ref, now

    def _steer(self, g, px, py, ax, ay, linked, defl) -> tuple[np.ndarray, ...]:
        """``ObstacleLinks.steer`` (linked rows, per row; else the arena clip alone) and
        whether the tracker may reverse (linked to a mover)."""
        tr = self.tracker
        reverse = np.zeros(len(g), bool)
        bx, by = ax, ay
        if self._bounds is not None:
            x0, x1, y0, y1 = self._bounds
            m = self.links_p.boundary_margin
            bx = ex.py_min(ex.py_max(ax, x0 + m), x1 - m)
            by = ex.py_min(ex.py_max(ay, y0 + m), y1 - m)
        rows = np.flatnonzero(linked)
        if not rows.size:
            return bx, by, reverse
        bx, by = bx.copy(), by.copy()
        for k in rows.tolist():
            links = self._links[int(g[k])]
            links.deflection = float(defl[k])
            bx[k], by[k] = links.steer(
                float(px[k]), float(py[k]), float(ax[k]), float(ay[k]), tr.tau, tr.cruise_speed
            )
            reverse[k] = tr.reverse_from_movers and links.moving_linked
        return bx, by, reverse

    def _track(self, ex_, ey_, c, s, speed, has_speed, reverse) -> tuple[np.ndarray, ...]:
        """``tracking.track_point`` over rows."""
        p = self.tracker
        rho = ex.hypot(ex_, ey_)
        with np.errstate(divide="ignore", invalid="ignore"):
            fwd = (ex_ * c + ey_ * s) / rho
            u = np.where(has_speed, ex.py_max(speed, 0.0), rho / p.tau)
        alpha = ex.atan2(c * ey_ - s * ex_, c * ex_ + s * ey_)
        u = ex.py_min(u, p.cruise_speed)
        stop = rho < p.stop_radius
        rev = ~stop & (fwd < 0.0) & (reverse | (rho < p.reverse_radius))
        turn = ~stop & ~rev & (np.abs(alpha) > p.turn_in_place_rad)
        ahead = ~(stop | rev | turn)
        v = np.zeros_like(rho)
        w = np.where(stop, 0.0, p.k_heading * alpha)
        if ahead.any():
            v[ahead] = u[ahead] * _pow(ex.py_max(fwd[ahead], 0.0), p.heading_exp)
        for k in np.flatnonzero(rev).tolist():
            v[k] = -float(u[k]) * (-float(fwd[k])) ** p.heading_exp
            w[k] = p.k_heading * wrap_angle(float(alpha[k]) + np.pi)
        return v, w

    def _brake(self, tab: Table, px, py, c, s, v) -> np.ndarray:
        """``avoidance.brake`` over rows (candidate entries per row)."""
        p = self.brake
        if not p.enabled:
            return v
        cand = brake_candidates(tab, p, px, py, c, s, v) & (v != 0.0)[:, None]
        rows = np.flatnonzero(cand.any(axis=1))
        if not rows.size:
            return v
        v = v.copy()
        for k in rows.tolist():
            obs = _entries(tab, k, cand[k])
            v[k] = brake_row(obs, float(px[k]), float(py[k]), float(c[k]), float(s[k]), v[k], p)
        return v

    def _choose(self, g, tab: Table, px, py, c, s, v, w, ax, ay) -> tuple[np.ndarray, ...]:
        """``MovingObstacleCheck.choose`` per row with a relevant mover (else inactive)."""
        n = len(g)
        if not self.avoid.enabled:
            return v, w, np.zeros(n, bool)
        movers = relevant_moving(tab, self.avoid, self._check_vmax, px, py)
        near = movers.any(axis=1)
        if near.any():
            near[near] = ~nominal_clear(
                _take(tab, near),
                movers[near],
                self.avoid,
                self._times,
                px[near],
                py[near],
                c[near],
                s[near],
                v[near],
                w[near],
            )
        active = np.zeros(n, bool)
        for k in np.flatnonzero(~near).tolist():
            self._checks[int(g[k])].active = False
        rows = np.flatnonzero(near)
        if not rows.size:
            return v, w, active
        v, w = v.copy(), w.copy()
        for k in rows.tolist():
            check = self._checks[int(g[k])]
            v[k], w[k] = check.choose(
                tab.objects(k),
                float(px[k]),
                float(py[k]),
                float(c[k]),
                float(s[k]),
                float(v[k]),
                float(w[k]),
                (float(ax[k]), float(ay[k])),
            )
            active[k] = check.active
        return v, w, active

    def _guard(self, seen: Table, px, py, c, s, v, w, free) -> tuple[np.ndarray, ...]:
        """``avoidance.turn_guard`` for the rows not evading (``free``)."""
        p = self.brake
        if not p.turn_guard:
            return v, w
        cand = guard_candidates(seen, p, px, py) & (free & (w != 0.0))[:, None]
        rows = np.flatnonzero(cand.any(axis=1))
        if not rows.size:
            return v, w
        v, w = v.copy(), w.copy()
        for k in rows.tolist():
            obs = _entries(seen, k, cand[k])
            v[k], w[k] = guard_row(
                obs, float(px[k]), float(py[k]), float(c[k]), float(s[k]), v[k], w[k], p
            )
        return v, w


def _entries(tab: Table, k: int, mask: np.ndarray) -> list[tuple[float, float, float]]:
    """``(cx, cy, radius)`` of row ``k``'s entries under ``mask``, in order."""
    cols = np.flatnonzero(mask)
    cx, cy, r = (a[k, cols].tolist() for a in (tab.cx, tab.cy, tab.r))
    return list(zip(cx, cy, r, strict=True))


def _take(tab: Table, rows: np.ndarray) -> Table:
    """The entries of ``rows`` (mask or indices) only."""
    return Table(*(a[rows] for a in tab.fields()))
