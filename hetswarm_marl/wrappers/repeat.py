"""Action repeat (frame skip) for single-agent views.

``ActionRepeat(env, repeat=k)`` holds each learner action for ``k`` env steps, sums the rewards
and stops early at the end of an episode. Placed above a residual wrapper
(``agents.residual.ResidualActionWrapper``) the *delta* is held while the base policy still
reacts every step (env -> single agent -> residual -> repeat -> Monitor -> VecNormalize).
Policies loaded for deployment hold their decision the same way.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np


class ActionRepeat(gym.Wrapper):
    """Repeat every action ``repeat`` times; reward is the sum, info the last step's."""

    def __init__(self, env: gym.Env, repeat: int):
        super().__init__(env)
        self.repeat = checked_repeat(repeat)

    def step(self, action: np.ndarray):
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            steps += 1
            if terminated or truncated or steps == self.repeat:
                break
        info = dict(info)
        info["env_steps"] = steps
        return obs, total, terminated, truncated, info


def checked_repeat(repeat: Any) -> int:
    """``repeat`` as an int, ``ValueError`` unless a whole number >= 1 (an int, a numpy
    integer or an integral float; not a bool, a string, NaN or inf)."""
    ok = isinstance(repeat, int | float | np.integer | np.floating) and not isinstance(repeat, bool)
    if not ok or not math.isfinite(repeat) or int(repeat) != repeat or repeat < 1:
        raise ValueError(f"action repeat must be an integer >= 1, got {repeat!r}")
    return int(repeat)
