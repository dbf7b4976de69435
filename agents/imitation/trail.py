"""The leader's flown path as a learner-side observation feature of a rover.

The rover expert follows the drone's *path* (``agents.expert.path.LeaderPath``): its aim point
lies on the breadcrumbs the drone left, metres and seconds back, so it passes tall obstacles
where the drone did. No frame stack of a few seconds holds that path, and neither a stack nor an
LSTM cloned the rover (``models/replace-rover/README.md``). ``LeaderTrail`` gives a learner the
path itself: it records the leader's planar positions from the rover's observations (position +
``leader_rel``) and appends, in the rover's body frame,

- the path points at arc lengths ``s + d`` for ``d`` in ``offsets`` (``s``: the path point
  nearest the rover, searched near the last one as the expert does), ``(x, y)`` each;
- the arc length from that point to the leader (how far behind the rover is, along the path).

It is a memory of what the rover observed, not the expert's controller: no impedance link, no
obstacle links, no action. It is pushed **every env step** (``push``), in the deployed policy
(``agents.sb3.SB3Policy``), in DAgger rollouts and in training envs (``TrailObservation``, below
the action repeat), and over a recorded episode offline (``trail_episode``): the same frames in,
the same features out, so a clone sees at deployment what it was trained on.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from agents.expert.path import LeaderPath
from hetswarm_marl.envs.layout import ObsLayout

OFFSETS = (0.0, 0.2, 0.4, 0.7, 1.0, 1.5)
"""Arc lengths (m) ahead of the rover's path point at which the path is sampled."""
BACK_WINDOW, AHEAD_WINDOW = 0.3, 1.0
"""The nearest-point search spans ``[s - 0.3, s + 1.0]`` m around the last one (as the
expert's): a path that doubles back is not short-cut."""
MAX_GAP = 20.0
"""Bound (m) of the arc-length feature."""


def trail_size(offsets: tuple[float, ...] = OFFSETS) -> int:
    """Values ``LeaderTrail`` appends: two per offset and the arc length to the leader."""
    return 2 * len(offsets) + 1


class LeaderTrail:
    """The leader's path from a rover's observations (see the module docstring). ``layout``:
    the rover's ``ObsLayout`` (fields ``position``, ``heading``, ``leader_rel``)."""

    def __init__(self, layout: ObsLayout, offsets: tuple[float, ...] = OFFSETS):
        missing = {"position", "heading", "leader_rel"} - set(layout.names)
        if missing:
            raise ValueError(
                f"a leader trail needs a rover observation; the layout lacks {sorted(missing)}"
            )
        if not offsets or any(not math.isfinite(d) or d < 0 for d in offsets):
            raise ValueError(f"trail offsets must be finite and >= 0, got {offsets!r}")
        self.offsets = tuple(float(d) for d in offsets)
        self.obs_size = layout.size
        self.size = trail_size(self.offsets)
        self._pos = layout.slices["position"].start
        self._head = layout.slices["heading"].start
        self._lead = layout.slices["leader_rel"].start
        self._reach = float(layout.space.high[self._pos])
        self._path = LeaderPath()
        self._s = 0.0

    def reset(self) -> None:
        self._path.reset()
        self._s = 0.0

    def space(self, base: gym.spaces.Box) -> gym.spaces.Box:
        """``base`` (the rover's observation space) with the trail's values appended."""
        r = self._reach
        low = np.concatenate([base.low, np.full(self.size - 1, -r), [0.0]]).astype(np.float32)
        high = np.concatenate([base.high, np.full(self.size - 1, r), [MAX_GAP]]).astype(np.float32)
        return gym.spaces.Box(low, high, dtype=np.float32)

    def features(self, observation: np.ndarray) -> np.ndarray:
        """Record this step's leader position; the trail's values (float32, ``size``)."""
        o = np.asarray(observation, dtype=np.float32)
        if o.shape != (self.obs_size,):
            raise ValueError(
                f"a leader trail reads rover observations of shape ({self.obs_size},), "
                f"got {o.shape}"
            )
        i, h, ld = self._pos, self._head, self._lead
        px, py, c, s = float(o[i]), float(o[i + 1]), float(o[h]), float(o[h + 1])
        path = self._path
        path.add(px + float(o[ld]), py + float(o[ld + 1]))
        length = path.length
        self._s = path.project(px, py, self._s - BACK_WINDOW, min(self._s + AHEAD_WINDOW, length))
        out = []
        for d in self.offsets:
            x, y, _, _ = path.point(min(self._s + d, length))
            dx, dy = x - px, y - py
            out += (c * dx + s * dy, -s * dx + c * dy)
        out.append(length - self._s)
        feats = np.asarray(out, dtype=np.float64)
        np.clip(feats[:-1], -self._reach, self._reach, out=feats[:-1])
        feats[-1] = min(max(feats[-1], 0.0), MAX_GAP)
        return feats.astype(np.float32)

    def push(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` with this step's trail values appended (float32)."""
        o = np.asarray(observation, dtype=np.float32)
        return np.concatenate([o, self.features(o)])


def trail_episode(layout: ObsLayout, observations: np.ndarray) -> np.ndarray:
    """A recorded episode's ``(T, n)`` observations (one per env step) with the trail
    appended, ``(T, n + trail_size())``: what ``LeaderTrail.push`` gives step by step."""
    obs = np.asarray(observations, dtype=np.float32)
    if obs.ndim != 2:
        raise ValueError(f"expected observations of shape (T, n), got {obs.shape}")
    trail = LeaderTrail(layout)
    if not len(obs):
        return np.empty((0, obs.shape[1] + trail.size), np.float32)
    return np.stack([trail.push(row) for row in obs])


class TrailObservation(gym.ObservationWrapper):
    """A rover's single-agent env whose observation carries the leader trail; place it below
    any action repeat, so every env step's observation is recorded."""

    def __init__(self, env: gym.Env, layout: ObsLayout):
        super().__init__(env)
        self.trail = LeaderTrail(layout)
        self.observation_space = self.trail.space(env.observation_space)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.trail.reset()
        return super().reset(seed=seed, options=options)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.trail.push(observation)
