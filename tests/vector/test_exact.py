"""The elementwise pieces the vector env relies on for bit-identity with the scalar code."""

from __future__ import annotations

import itertools
import math

import numpy as np

from hetswarm_marl.envs.vector import exact as ex
from hetswarm_marl.envs.vector.motion import MotionBatch, MovingRef
from hetswarm_marl.scenarios import ObstacleSpec
from hetswarm_marl.sim.bullet import p
from hetswarm_marl.sim.motion import Motion


def _same(a, b) -> bool:
    return np.asarray(a, np.float64).tobytes() == np.asarray(b, np.float64).tobytes()


def test_matrix_of_is_pybullets():
    rng = np.random.default_rng(0)
    q = rng.standard_normal((4000, 4))
    q[:3000] /= np.linalg.norm(q[:3000], axis=1, keepdims=True)
    want = [p.getMatrixFromQuaternion(row) for row in q.tolist()]
    assert _same(ex.matrix_of(q.reshape(40, 100, 4)).reshape(-1, 9), want)


def test_min_max_follow_python_on_signed_zeros():
    vals = [0.0, -0.0, 1.5, -1.5]
    for n in (1, 3, 16, 33):
        for a, b in itertools.product(vals, vals):
            xa, xb = np.full(n, a), np.full(n, b)
            assert _same(ex.py_max(xa, xb), [max(a, b)] * n), (a, b)
            assert _same(ex.py_min(xa, xb), [min(a, b)] * n), (a, b)
            assert _same(ex.py_max(a, xb), [max(a, b)] * n)
            assert _same(ex.py_min(xa, b), [min(a, b)] * n)


def test_library_calls_are_maths():
    rng = np.random.default_rng(1)
    x, y = rng.standard_normal((2, 7, 5)) * 3.0
    xs, ys = x.ravel().tolist(), y.ravel().tolist()
    assert _same(ex.hypot(x, y).ravel(), [math.hypot(a, b) for a, b in zip(xs, ys, strict=True)])
    assert _same(ex.atan2(y, x).ravel(), [math.atan2(b, a) for a, b in zip(xs, ys, strict=True)])
    assert _same(ex.square(x).ravel(), [a**2 for a in xs])
    cs = ex.cos_sin(x).reshape(-1, 2)
    assert _same(cs[:, 0], [math.cos(a) for a in xs]) and _same(cs[:, 1], [math.sin(a) for a in xs])


def test_motion_batch_is_motion():
    specs = [
        Motion("linear", 0.7, 0.4, ((1.0, 2.0), (3.0, -1.0))),
        Motion("linear", 0.5, 0.0, ((2.0, 2.0), (2.0, 2.0))),
        Motion("circular", 1.1, 2.0, ((0.0, 1.0),), 0.8),
        Motion("waypoints", 0.9, 1.0, ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 1.0))),
        Motion("waypoints", 0.3, 0.0, ((5.0, 5.0), (6.0, 4.0), (5.5, 6.5))),
    ]
    obstacles = [ObstacleSpec(kind="tall", position=(0.0, 0.0), motion=m) for m in specs]
    refs = [MovingRef(i % 2, i, ob) for i, ob in enumerate(obstacles)]
    batch = MotionBatch(refs)
    for t0, t1 in [(0.0, 0.35), (1.0 / 48, 7.3), (19.87, 123.4)]:
        pos, vel = batch.at(np.array([t0, t1]))
        for i, ob in enumerate(obstacles):
            t = (t0, t1)[i % 2]
            assert _same(pos[i], ob.motion.position_at(ob.position, t)), (i, t)
            assert _same(vel[i], ob.motion.velocity_at(ob.position, t)), (i, t)
