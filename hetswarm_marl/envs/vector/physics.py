"""The PyBullet pass of a vector env step: one loop over worlds, PyBullet calls only.

Per world, in the scalar env's order: wheel motor targets, moving obstacles re-posed (at the
control step's mid-time, or every substep), then ``substeps`` times the drones' rotor force
and torque and ``stepSimulation``; then, still in the same world, the vehicles' states and
contacts. Everything these calls take was computed before the loop (batched), everything they
return is gathered into arrays after it. Calls on different clients are independent, so each
world sees exactly the calls a scalar env would make.
"""

from __future__ import annotations

import numpy as np

from hetswarm_marl.envs.vector.worlds import WorldTables
from hetswarm_marl.sim.bullet import p

GROUND = 5
"""``collided_with`` code of the ground (``hetswarm_marl.COLLISION_KINDS``)."""


def advance(
    tables: WorldTables,
    worlds: list[int],
    thrust: np.ndarray,
    torque: np.ndarray,
    wheels: np.ndarray,
    wheel_force: float,
    poses: np.ndarray | None,
    substeps: int,
) -> tuple[np.ndarray, ...]:
    """Command and step the worlds ``worlds`` by one control step, each world's states read
    right after its steps (while its data is still in the CPU caches).

    ``thrust`` (W', D) and ``torque`` (W', D, 3): rotor net force and world torque of those
    worlds; ``wheels`` (W', R, 2): wheel-speed targets; ``poses``: every moving obstacle's
    centre (``tables.motion`` order), (M, 2) for one pose per control step or
    (substeps, M, 2) for one per substep, or None without moving obstacles.

    Returns positions (W', A, 3), quaternions (W', A, 4), velocities and angular velocities
    (W', A, 3) of every vehicle (drones first) and ``collided_with`` codes (W', A)."""
    thrust_l, torque_l, wheels_l = thrust.tolist(), torque.tolist(), wheels.tolist()
    poses_l = poses.tolist() if poses is not None else None
    per_substep = poses is not None and poses.ndim == 3
    flat: list[float] = []
    hit: list[int] = []
    for row, w in enumerate(worlds):
        span = tables.motion.spans.get(w, (0, 0))
        drones = [
            (body, (0.0, 0.0, f), tau)
            for body, f, tau in zip(
                tables.drone_bodies[w], thrust_l[row], torque_l[row], strict=True
            )
        ]
        _prepare(tables, w, wheels_l[row], wheel_force, poses_l, span, per_substep)
        _substeps(tables, w, drones, poses_l, span, per_substep, substeps)
        _read(tables, w, flat, hit)
    shape = (len(worlds), tables.n_drones + tables.n_rovers)
    raw = np.array(flat).reshape(*shape, 13)
    codes = np.array(hit, np.int64).reshape(shape)
    return raw[..., 0:3], raw[..., 3:7], raw[..., 7:10], raw[..., 10:13], codes


def _prepare(tables, w, wheels, wheel_force, poses, span, per_substep) -> None:
    """World ``w``'s wheel motor targets and (once per control step) moving obstacle poses."""
    c = tables.clients[w]
    forces = (wheel_force, wheel_force)
    for (body, joints), target in zip(tables.rover_bodies[w], wheels, strict=True):
        p.setJointMotorControlArray(
            body,
            joints,
            p.VELOCITY_CONTROL,
            targetVelocities=target,
            forces=forces,
            physicsClientId=c,
        )
    if tables.moving_bodies[w] and not per_substep:
        _pose(tables.moving_bodies[w], poses[span[0] : span[1]], c)


def _substeps(tables, w, drones, poses, span, per_substep, substeps) -> None:
    """World ``w``'s physics steps, the rotors' force and torque applied before each."""
    c, moving = tables.clients[w], tables.moving_bodies[w]
    force_fn, torque_fn, step_fn = p.applyExternalForce, p.applyExternalTorque, p.stepSimulation
    link_frame, world_frame, origin = p.LINK_FRAME, p.WORLD_FRAME, (0.0, 0.0, 0.0)
    # positional arguments (the documented order, physicsClientId last) parse faster
    for k in range(substeps):
        if moving and per_substep:
            _pose(moving, poses[k][span[0] : span[1]], c)
        for body, f, tau in drones:
            force_fn(body, -1, f, origin, link_frame, c)
            torque_fn(body, -1, tau, world_frame, c)
        step_fn(c)


def _pose(moving: list[tuple[int, float]], xy: list, client: int) -> None:
    for (body, z), (x, y) in zip(moving, xy, strict=True):
        p.resetBasePositionAndOrientation(body, (x, y, z), (0, 0, 0, 1), client)


def _read(tables: WorldTables, w: int, flat: list[float], hit: list[int]) -> None:
    """World ``w``'s vehicle states (13 floats each, onto ``flat``) and the ``collided_with``
    code of each (onto ``hit``): its first contact with something known, as
    ``HetSwarmParallelEnv._collisions`` (rovers drive on the ground)."""
    c, codes, nd = tables.clients[w], tables.codes[w], tables.n_drones
    for i, body in enumerate(tables.vehicle_bodies[w]):
        xyz, q = p.getBasePositionAndOrientation(body, c)
        v, om = p.getBaseVelocity(body, c)
        flat.extend(xyz + q + v + om)
        code = 0
        for pt in p.getContactPoints(bodyA=body, physicsClientId=c):
            k = codes.get(pt[2], 0)
            if k and not (k == GROUND and i >= nd):
                code = k
                break
        hit.append(code)
