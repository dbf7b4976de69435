"""A GIF of one episode, from the env's ``rgb_array`` renderer (frame stride keeps it short)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from eval.episode import play
from eval.tasks import EpisodeTask

log = logging.getLogger(__name__)


class FrameSampler:
    """Keeps every ``stride``-th frame; past ``max_frames`` it drops every other frame and
    doubles the stride, so any episode length fits."""

    def __init__(self, stride: int = 4, max_frames: int = 300):
        self.stride, self.max_frames = max(1, stride), max(2, max_frames)
        self.frames: list[np.ndarray] = []
        self._step = 0

    def __call__(self, env: Any) -> None:
        if self._step % self.stride == 0:
            self.frames.append(env.render())
            if len(self.frames) > self.max_frames:
                self.frames = self.frames[::2]
                self.stride *= 2
        self._step += 1


def write_gif(
    task: EpisodeTask,
    path: Path,
    n_drones: int = 1,
    n_rovers: int = 1,
    fps: int = 12,
    max_frames: int = 300,
    speedup: float = 2.0,
) -> Path:
    """Replay ``task`` with rendering and write ``path`` (GIF, played ``speedup`` x real time)."""
    import imageio.v3 as iio

    import hetswarm_marl

    env = hetswarm_marl.parallel_env(
        scenario=task.scenario, n_drones=n_drones, n_rovers=n_rovers, render_mode="rgb_array"
    )
    try:
        ctrl_hz = env.config.sim.ctrl_hz
        sampler = FrameSampler(max(1, round(ctrl_hz * speedup / fps)), max_frames)
        play(env, task, frame_hook=sampler)
    finally:
        env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    frame_ms = 1000.0 * sampler.stride / (ctrl_hz * speedup)
    iio.imwrite(path, np.stack(sampler.frames), duration=frame_ms, loop=0)
    log.info("wrote %s (%d frames)", path, len(sampler.frames))
    return path
