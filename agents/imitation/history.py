"""Observation history (frame stack) of a learner that imitates a stateful expert.

The expert keeps state (link hysteresis, escape timers), so a memoryless policy cannot copy it
from one observation; the learner sees ``k`` of its decision observations instead, taken
``stride`` decisions apart: frames ``t - (k-1)*stride, ..., t - stride, t`` (in decisions),
oldest first, flattened to one vector of ``k * n`` values. A frame older than the episode
start is the episode's first observation (at an episode start every slot is the first
observation). With ``stride`` 1 (the default) the frames are the last ``k`` decisions
(gymnasium's ``FrameStackObservation`` with ``padding_type="reset"`` followed by
``FlattenObservation`` gives the same vectors); a larger stride makes a ``k``-frame stack span
``(k-1) * stride`` decisions, e.g. the seconds of a leader's flown path rather than 83 ms.

One convention serves the three places that stack:

- ``HistoryObservation``: a gymnasium wrapper, placed *above* ``ActionRepeat``, so one step of
  it is one learner decision (``action_repeat`` env steps);
- ``FrameHistory``: the deployed policy's stacker (``agents.sb3.SB3Policy`` pushes one frame
  per decision);
- ``stack_episode``: an offline loader's stacker for an episode recorded at every env step,
  with ``stride = action_repeat * history_stride`` env steps (frame ``t - j * stride``,
  clamped to the first).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np

MAX_COUNT = 4096
"""Upper bound of a frame count, stride or repeat: an episode (60 s at 48 Hz) has 2,880 env
steps, so more holds nothing more, and a model folder's ``env.history: 1000000000`` (untrusted
input) would otherwise ask for hundreds of GiB."""


def check_history(k: Any, name: str = "history") -> int:
    """``k`` as an int in [1, ``MAX_COUNT``]; ValueError naming ``name`` otherwise."""
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 1 <= k <= MAX_COUNT:
        raise ValueError(f"{name} must be an integer in [1, {MAX_COUNT}], got {k!r:.40}")
    return int(k)


def stacked_space(space: gym.spaces.Box, k: int) -> gym.spaces.Box:
    """The Box of ``k`` flattened copies of a 1-D ``space`` (oldest first)."""
    k = check_history(k)
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"a history needs a 1-D Box observation space, got {space}")
    low = np.tile(space.low, k).astype(np.float32)
    high = np.tile(space.high, k).astype(np.float32)
    return gym.spaces.Box(low, high, dtype=np.float32)


class FrameHistory:
    """``k`` pushed observations ``stride`` pushes apart, the newest last, flattened (see the
    module docstring); it keeps the last ``(k-1) * stride + 1`` observations."""

    def __init__(self, k: int, stride: int = 1):
        self.k = check_history(k)
        self.stride = check_history(stride, "history_stride")
        self.size = (self.k - 1) * self.stride + 1  # observations kept: the stack's span
        self._frames: deque[np.ndarray] = deque(maxlen=self.size)

    def reset(self) -> None:
        self._frames.clear()

    def push(self, observation: np.ndarray) -> np.ndarray:
        """Add one observation; returns the stacked vector (float32, ``k * n``)."""
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim != 1:
            raise ValueError(f"expected one observation of shape (n,), got shape {obs.shape}")
        if self._frames and self._frames[-1].shape != obs.shape:
            raise ValueError(
                f"observation has {obs.size} values; the history holds {self._frames[-1].size}"
            )
        if not self._frames:
            self._frames.extend(obs.copy() for _ in range(self.size))
        else:
            self._frames.append(obs.copy())
        return np.concatenate([self._frames[i] for i in range(0, len(self._frames), self.stride)])


class HistoryObservation(gym.ObservationWrapper):
    """A 1-D Box env whose observation is ``k`` of its observations ``stride`` steps apart
    (``FrameHistory``)."""

    def __init__(self, env: gym.Env, k: int, stride: int = 1):
        super().__init__(env)
        self.history = FrameHistory(k, stride)
        self.observation_space = stacked_space(env.observation_space, k)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.history.reset()
        return super().reset(seed=seed, options=options)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.history.push(observation)


def stack_episode(observations: np.ndarray, k: int, stride: int = 1) -> np.ndarray:
    """Row ``t``: frames ``t - (k-1)*stride, ..., t - stride, t`` (clamped to frame 0) of an
    episode's ``(T, n)`` observations, flattened to ``(T, k * n)``. For an episode recorded at
    every env step, ``stride`` is ``action_repeat * history_stride`` env steps."""
    k, stride = check_history(k), check_history(stride, "stride")
    obs = np.asarray(observations, dtype=np.float32)
    if obs.ndim != 2:
        raise ValueError(f"expected observations of shape (T, n), got {obs.shape}")
    t = np.arange(len(obs))
    offsets = stride * np.arange(k - 1, -1, -1)
    index = np.maximum(t[:, None] - offsets[None, :], 0)
    return obs[index].reshape(len(obs), k * obs.shape[1])
