"""Per-world scenario data of a vector env, in arrays padded over obstacles.

Every world is a ``HetSwarmParallelEnv`` of its own (its own PyBullet DIRECT client, bodies,
scenario and RNG); its ``reset`` (scenario draw, body pool, re-posing) is the scalar env's own
code, so a world starts bit-identical to a scalar env. ``WorldTables.load`` then copies what
the batched step needs from the freshly reset env into row ``w``: goals, arena, time limit,
obstacle geometry (padded to the largest count, with a ``valid`` mask), moving obstacles and
the PyBullet ids (client, bodies, wheel joints, what each body is).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hetswarm_marl.envs.infos import collision_kind_code
from hetswarm_marl.envs.vector.motion import MotionBatch, MovingRef

ROW_FIELDS = (
    "goals",
    "arena",
    "goal_tol",
    "max_steps",
    "steps",
    "t",
    "centres",
    "velocities",
    "radius",
    "half",
    "is_box",
    "radius32",
    "low32",
    "must_avoid",
)
"""The arrays that snapshots and observations read (``WorldTables.rows``)."""


class TableRows:
    """Copies of some worlds' rows of a ``WorldTables``: the ``ROW_FIELDS`` arrays, as
    attributes of the same names."""

    def __init__(self, n_drones: int, n_rovers: int, arrays: dict[str, np.ndarray]):
        self.n_drones, self.n_rovers = n_drones, n_rovers
        self.n_worlds = len(arrays["goals"])
        for name, arr in arrays.items():
            setattr(self, name, arr)

    @property
    def n_obstacles(self) -> int:
        return self.centres.shape[1]


class WorldTables:
    """Scenario arrays of ``n_worlds`` worlds (agents drones first, then rovers)."""

    def __init__(self, n_worlds: int, n_drones: int, n_rovers: int):
        self.n_worlds, self.n_drones, self.n_rovers = n_worlds, n_drones, n_rovers
        a = n_drones + n_rovers
        self.goals = np.zeros((n_worlds, a, 3))
        self.arena = np.zeros((n_worlds, 5))
        """x_min, x_max, y_min, y_max, z_max per world (m)."""
        self.goal_tol = np.zeros(n_worlds)
        self.max_steps = np.ones(n_worlds, np.int64)
        self.steps = np.zeros(n_worlds, np.int64)
        self.t = np.zeros(n_worlds)
        self.prev_goal_dist = np.zeros((n_worlds, a))
        self.clients: list[int] = [-1] * n_worlds
        self.drone_bodies: list[list[int]] = [[] for _ in range(n_worlds)]
        self.rover_bodies: list[list[tuple[int, tuple[int, int]]]] = [[] for _ in range(n_worlds)]
        self.vehicle_bodies: list[list[int]] = [[] for _ in range(n_worlds)]
        """Per world: the vehicles' body ids, drones first."""
        self.codes: list[dict[int, int]] = [{} for _ in range(n_worlds)]
        """Per world: body id -> ``collided_with`` code of what it is."""
        self.moving: list[list[MovingRef]] = [[] for _ in range(n_worlds)]
        self.moving_bodies: list[list[tuple[int, float]]] = [[] for _ in range(n_worlds)]
        """Per world: (body id, centre height) of each moving obstacle, in ``moving`` order."""
        self._alloc_obstacles(0)
        self.rebuild_motion()

    # ------------------------------------------------------------------ obstacles
    def _alloc_obstacles(self, n: int) -> None:
        w = self.n_worlds
        old = getattr(self, "valid", None)
        fields = {
            "centres": np.zeros((w, n, 2)),
            "velocities": np.zeros((w, n, 2)),
            "radius": np.zeros((w, n)),
            "half": np.zeros((w, n, 2)),
            "is_box": np.zeros((w, n), bool),
            "is_low": np.zeros((w, n), bool),
            "valid": np.zeros((w, n), bool),
            "radius32": np.zeros((w, n), np.float32),
            "low32": np.zeros((w, n), np.float32),
        }
        if old is not None:
            k = old.shape[1]
            for name, arr in fields.items():
                arr[:, :k] = getattr(self, name)
        for name, arr in fields.items():
            setattr(self, name, arr)

    @property
    def n_obstacles(self) -> int:
        """Padded obstacle count (the largest of any world so far)."""
        return self.valid.shape[1]

    def _load_obstacles(self, w: int, field: Any) -> None:
        n = len(field.specs)
        if n > self.n_obstacles:
            self._alloc_obstacles(n)
        for name in ("centres", "velocities", "radius", "half", "is_box", "is_low"):
            arr = getattr(self, name)
            arr[w] = 0
            arr[w, :n] = getattr(field, name)
        self.valid[w] = False
        self.valid[w, :n] = True
        self.radius32[w] = 0
        self.radius32[w, :n] = field.bounding_radius.astype(np.float32)
        self.low32[w] = 0
        self.low32[w, :n] = field.is_low.astype(np.float32)

    # ------------------------------------------------------------------ worlds
    def load(self, w: int, env: Any) -> None:
        """Row ``w`` from ``env`` (a ``HetSwarmParallelEnv`` right after its ``reset``)."""
        spec, field = env.scenario, env.obstacles
        self.goals[w] = env._goals
        a = spec.arena
        self.arena[w] = (a.x_min, a.x_max, a.y_min, a.y_max, a.z_max)
        self.goal_tol[w] = spec.goal_tolerance_m
        self.max_steps[w] = env._max_steps
        self.steps[w] = env.steps
        self.t[w] = env.t
        self.prev_goal_dist[w] = env._ctx.goal_dist
        self.clients[w] = env.world.client
        self.drone_bodies[w] = [d.body for d in env.drones]
        self.rover_bodies[w] = [(r.body, r.wheels) for r in env.rovers]
        self.vehicle_bodies[w] = self.drone_bodies[w] + [r.body for r in env.rovers]
        codes = {b: collision_kind_code(k) for b, k in env._body_kind.items()}
        codes.update({b: collision_kind_code(k) for b, k in field.kind_of_body.items()})
        self.codes[w] = codes
        self._load_obstacles(w, field)
        moving = [i for i, ob in enumerate(field.specs) if ob.moving]
        self.moving[w] = [MovingRef(w, i, field.specs[i]) for i in moving]
        self.moving_bodies[w] = [(field.bodies[i], field.specs[i].height_m / 2) for i in moving]

    def rows(self, idx: np.ndarray) -> TableRows:
        """The worlds ``idx`` (an index array) as a ``TableRows``."""
        arrays = {name: getattr(self, name)[idx] for name in ROW_FIELDS}
        return TableRows(self.n_drones, self.n_rovers, arrays)

    def rebuild_motion(self) -> None:
        """Re-gather the moving obstacles of all worlds and the (W, A, O) mask of what each
        agent avoids (drones: tall obstacles; rovers: both kinds), after any world's reset."""
        self.motion = MotionBatch([ref for refs in self.moving for ref in refs])
        nd = self.n_drones
        self.must_avoid = np.repeat(self.valid[:, None, :], nd + self.n_rovers, axis=1)
        self.must_avoid[:, :nd] &= ~self.is_low[:, None, :]
