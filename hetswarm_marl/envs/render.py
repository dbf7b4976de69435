"""Camera images of a world (PyBullet's software renderer: works headless)."""

from __future__ import annotations

import numpy as np

from hetswarm_marl.scenarios.spec import ScenarioSpec
from hetswarm_marl.sim.bullet import p

WIDTH, HEIGHT = 480, 320


def render_frame(
    client: int, spec: ScenarioSpec, width: int = WIDTH, height: int = HEIGHT
) -> np.ndarray:
    """An (H, W, 3) uint8 oblique top-down view of the arena."""
    a = spec.arena
    target = ((a.x_min + a.x_max) / 2, (a.y_min + a.y_max) / 2, 0.0)
    span = max(a.x_max - a.x_min, a.y_max - a.y_min)
    view = p.computeViewMatrixFromYawPitchRoll(
        target, 0.9 * span, 0.0, -65.0, 0.0, 2, physicsClientId=client
    )
    proj = p.computeProjectionMatrixFOV(60.0, width / height, 0.1, 100.0, physicsClientId=client)
    _, _, rgba, _, _ = p.getCameraImage(
        width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=client
    )
    return np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3].copy()
