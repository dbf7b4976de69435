"""Vehicle parameters reach the simulated bodies: what the config says is what Bullet simulates.

Each parameter is set, read back from Bullet, and the vehicle is checked to still do its job
(hover in place, drive straight at the commanded speed, turn at the commanded yaw rate)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

import hetswarm_marl
from hetswarm_marl.config import EnvConfig, QuadrotorParams, RoverParams
from hetswarm_marl.sim.quadrotor import Quadrotor
from hetswarm_marl.sim.rover import CHASSIS_HEIGHT_M, Rover
from hetswarm_marl.sim.world import BulletWorld

CTRL_HZ = 48
START = (1.0, 0.0, 1.0)  # the open_field drone start at the default flight height


# ------------------------------------------------------------------ helpers
def _env(scenario, **kwargs):
    env = hetswarm_marl.parallel_env(scenario=scenario, **kwargs)
    obs, _ = env.reset(seed=0)
    return env, obs


def _dynamics(env_or_world, body: int, link: int = -1):
    """(mass, local inertia diagonal) as Bullet has them."""
    c = getattr(env_or_world, "world", env_or_world).client
    info = p.getDynamicsInfo(body, link, physicsClientId=c)
    return info[0], info[2]


def _joint_offsets(env, body: int) -> dict[str, tuple[float, float, float]]:
    c = env.world.client
    out = {}
    for j in range(p.getNumJoints(body, physicsClientId=c)):
        info = p.getJointInfo(body, j, physicsClientId=c)
        out[info[1].decode()] = info[14]
    return out


def _sphere_radius(env, body: int, link: int) -> float:
    (shape,) = p.getCollisionShapeData(body, link, physicsClientId=env.world.client)
    assert shape[2] == p.GEOM_SPHERE
    return shape[3][0]


def _wheel_links(env, body: int) -> list[int]:
    c = env.world.client
    return [
        j
        for j in range(p.getNumJoints(body, physicsClientId=c))
        if p.getJointInfo(body, j, physicsClientId=c)[1].decode().endswith("wheel_joint")
    ]


def _hover_error(env, steps: int) -> float:
    """Largest distance (m) of the drone from its start under a zero action."""
    zero = {a: np.zeros(env.action_space(a).shape) for a in env.agents}
    worst = 0.0
    for _ in range(steps):
        _, _, _, _, infos = env.step(zero)
        worst = max(worst, float(np.linalg.norm(np.asarray(infos["drone_0"]["position"]) - START)))
    return worst


def _rover_rates(env, action, steps: int = 144, tail: int = 48) -> tuple[float, float, float]:
    """Mean forward speed, yaw rate (from the rover's observation) and heading change over the
    last ``tail`` steps of ``steps`` with a constant rover action."""
    layout = env.obs_layout("rover_0")
    drone = np.zeros(env.action_space("drone_0").shape)
    speeds, rates, headings = [], [], []
    for _ in range(steps):
        obs, *_ = env.step({"drone_0": drone, "rover_0": np.asarray(action, float)})
        f = layout.unpack(obs["rover_0"])
        speeds.append(f["speed"][0])
        rates.append(f["yaw_rate"][0])
        headings.append(math.atan2(f["heading"][1], f["heading"][0]))
    return float(np.mean(speeds[-tail:])), float(np.mean(rates[-tail:])), headings[-1]


def _assert_rover_does_its_job(scenario, rover: dict) -> None:
    """Velocity mode: straight at the commanded speed, then a turn at the commanded yaw rate
    (within a few %). Low-level mode: wheel speeds in units of max_speed / wheel_radius give
    that ground speed, and opposite wheel speeds give the yaw rate 2 v / track."""
    rp = RoverParams(**rover)
    env, _ = _env(scenario, rover=rover)
    speed, rate, heading = _rover_rates(env, (0.5, 0.0))
    assert speed == pytest.approx(0.5 * rp.max_speed, rel=0.03)
    assert abs(rate) < 0.01 and abs(heading) < 0.02  # straight
    speed, rate, _ = _rover_rates(env, (0.25, 0.4))
    assert speed == pytest.approx(0.25 * rp.max_speed, rel=0.03)
    assert rate == pytest.approx(0.4 * rp.max_yaw_rate, rel=0.04)
    env.close()
    env, _ = _env(scenario, rover=rover, action_mode="low_level")
    speed, _, _ = _rover_rates(env, (0.5, 0.5), steps=96)
    assert speed == pytest.approx(0.5 * rp.max_speed, rel=0.02)
    _, rate, _ = _rover_rates(env, (-0.25, 0.25), steps=96)
    assert rate == pytest.approx(2 * 0.25 * rp.max_speed / rp.track, rel=0.02)
    env.close()


# ------------------------------------------------------------------ drone
@pytest.mark.parametrize("mass", [0.05, 0.02])
def test_drone_mass_is_the_bodys_and_a_zero_action_still_hovers(open_field, mass):
    env, _ = _env(open_field, drone={"mass": mass})
    assert _dynamics(env, env.drones[0].body)[0] == pytest.approx(mass, rel=1e-9)
    assert _hover_error(env, 2 * CTRL_HZ) < 0.03
    env.close()


def test_drone_inertia_is_the_bodys_and_it_still_hovers_and_tracks(open_field):
    inertia = {"ixx": 2.5e-5, "iyy": 3.0e-5, "izz": 4.5e-5}
    env, _ = _env(open_field, drone=inertia)
    got = _dynamics(env, env.drones[0].body)[1]
    assert got == pytest.approx(tuple(inertia.values()), rel=1e-9)
    assert _hover_error(env, CTRL_HZ) < 0.03
    vx = []
    for _ in range(3 * CTRL_HZ):
        _, _, _, _, infos = env.step({"drone_0": np.array([0.5, 0.0, 0.0]), "rover_0": np.zeros(2)})
        vx.append(infos["drone_0"]["velocity"][0])
    assert np.mean(vx[-CTRL_HZ:]) == pytest.approx(0.5, rel=0.03)
    env.close()


@pytest.mark.parametrize("radius", [0.06, 0.12])
def test_drone_collision_radius_is_the_bodys(radius):
    """A thin pole 0.2 m from the drone's centre is 0.2 - radius away from its surface, at
    every heading (the cylinder is a convex hull in Bullet: ~1 mm of margin)."""
    world = BulletWorld()
    drone = Quadrotor(world, QuadrotorParams(collision_radius=radius))
    c = world.client
    pole_shape = p.createCollisionShape(
        p.GEOM_CYLINDER, radius=0.001, height=2.0, physicsClientId=c
    )
    pole = p.createMultiBody(0, pole_shape, basePosition=(0.2, 0.0, 1.0), physicsClientId=c)
    for yaw in np.linspace(0.0, math.pi / 2, 7):
        drone.reset((0.0, 0.0, 1.0), float(yaw))
        pts = p.getClosestPoints(drone.body, pole, 1.0, physicsClientId=c)
        assert min(pt[8] for pt in pts) == pytest.approx(0.2 - 0.001 - radius, abs=0.003)
    world.close()


# ------------------------------------------------------------------ rover
@pytest.mark.parametrize("mass", [6.0, 1.5])
def test_rover_chassis_mass_is_the_bodys_and_it_drives_and_turns(open_field, mass):
    env, _ = _env(open_field, rover={"mass": mass})
    got_mass, got_inertia = _dynamics(env, env.rovers[0].body)
    assert got_mass == pytest.approx(mass, rel=1e-9)
    lx, ly, lz = 0.36, 0.26, 0.08  # a box of the default footprint
    box = (ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2)
    assert got_inertia == pytest.approx(tuple(mass / 12 * s for s in box), rel=1e-6)
    env.close()
    _assert_rover_does_its_job(open_field, {"mass": mass})


@pytest.mark.parametrize("radius", [0.08, 0.035])
def test_rover_wheel_radius_is_the_bodys_and_it_drives_and_turns(open_field, radius):
    env, _ = _env(open_field, rover={"wheel_radius": radius})
    body = env.rovers[0].body
    wheels = _wheel_links(env, body)
    assert len(wheels) == 2
    for link in wheels:
        assert _sphere_radius(env, body, link) == pytest.approx(radius, rel=1e-9)
    for offset in _joint_offsets(env, body).values():  # the wheels reach the ground
        assert CHASSIS_HEIGHT_M + offset[2] == pytest.approx(radius, abs=1e-9)
    _rover_rates(env, (0.0, 0.0), steps=48)  # settle: the chassis rides at its height
    assert env.rovers[0].read_state()[0][2] == pytest.approx(CHASSIS_HEIGHT_M, abs=0.003)
    env.close()
    _assert_rover_does_its_job(open_field, {"wheel_radius": radius})


@pytest.mark.parametrize("track", [0.40, 0.24])
def test_rover_track_is_the_bodys_and_it_drives_and_turns(open_field, track):
    env, _ = _env(open_field, rover={"track": track})
    offsets = _joint_offsets(env, env.rovers[0].body)
    assert offsets["left_wheel_joint"][1] == pytest.approx(track / 2, abs=1e-9)
    assert offsets["right_wheel_joint"][1] == pytest.approx(-track / 2, abs=1e-9)
    env.close()
    _assert_rover_does_its_job(open_field, {"track": track})


def test_rover_footprint_is_the_bodys_and_it_drives_and_turns(open_field):
    rover = {"length": 0.5, "width": 0.4}
    env, _ = _env(open_field, rover=rover)
    shapes = p.getCollisionShapeData(env.rovers[0].body, -1, physicsClientId=env.world.client)
    boxes = [s for s in shapes if s[2] == p.GEOM_BOX]
    casters = sorted(s[5][0] for s in shapes if s[2] == p.GEOM_SPHERE)
    assert len(boxes) == 1
    assert boxes[0][3] == pytest.approx((0.5, 0.4, 0.08), abs=1e-9)
    assert casters == pytest.approx([-0.21, 0.21], abs=1e-9)  # 0.04 m inside the ends
    env.close()
    _assert_rover_does_its_job(open_field, rover)


@pytest.mark.parametrize(
    "rover",
    [{}, {"length": 0.5, "width": 0.4}, {"track": 0.5}, {"wheel_radius": 0.09, "track": 0.36}],
    ids=["default", "large-footprint", "wide-track", "big-wheels"],
)
def test_rover_body_radius_is_the_reach_of_the_built_body(rover):
    """Scenario clearances use ``body_radius``: a thin pole just outside it never touches the
    rover at any bearing, and at the farthest bearing it is only just outside."""
    params = RoverParams(**rover)
    world = BulletWorld()
    body = Rover(world, params).body
    c = world.client
    gap, pole_r = 0.005, 0.001
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=pole_r, height=1.0, physicsClientId=c)
    pole = p.createMultiBody(0, shape, basePosition=(5.0, 5.0, 0.5), physicsClientId=c)
    dists = []
    for bearing in np.linspace(0.0, 2 * math.pi, 360, endpoint=False):
        d = params.body_radius + gap
        xy = (d * math.cos(bearing), d * math.sin(bearing), 0.5)
        p.resetBasePositionAndOrientation(pole, xy, (0, 0, 0, 1), physicsClientId=c)
        pts = p.getClosestPoints(body, pole, 1.0, physicsClientId=c)
        dists.append(min(pt[8] for pt in pts))
    world.close()
    # never inside body_radius; at most 1 mm farther (Bullet rounds box corners by ~0.4 mm,
    # and the bearings step by 1 degree)
    assert gap - pole_r - 1e-4 <= min(dists) <= gap - pole_r + 1e-3


# ------------------------------------------------------------------ building the bodies
def test_default_bodies_carry_exactly_the_original_urdf_values(open_field):
    """The defaults build the bodies the hand-written URDFs described, to the last bit (the
    default physics, and every result measured with it, stays the same)."""
    env, _ = _env(open_field)
    c = env.world.client
    drone, rover = env.drones[0].body, env.rovers[0].body
    assert _dynamics(env, drone) == (0.027, (1.4e-5, 1.4e-5, 2.17e-5))
    assert _dynamics(env, rover) == (3.0, (0.0185, 0.034, 0.0493))
    for link in _wheel_links(env, rover):
        assert _dynamics(env, rover, link) == (0.2, (2.0e-4, 2.5e-4, 2.0e-4))
        assert _sphere_radius(env, rover, link) == 0.05
    assert _joint_offsets(env, rover) == {
        "left_wheel_joint": (0.0, 0.15, -0.05),
        "right_wheel_joint": (0.0, -0.15, -0.05),
    }
    shapes = p.getCollisionShapeData(rover, -1, physicsClientId=c)
    assert [(s[2], s[3], s[5]) for s in shapes] == [
        (p.GEOM_BOX, (0.36, 0.26, 0.08), (0.0, 0.0, 0.0)),
        (p.GEOM_SPHERE, (0.025, 0.025, 0.025), (0.14, 0.0, -0.075)),
        (p.GEOM_SPHERE, (0.025, 0.025, 0.025), (-0.14, 0.0, -0.075)),
    ]
    env.close()


def test_bodies_are_built_silently_once_per_world_not_per_reset(open_field, capfd):
    env = hetswarm_marl.parallel_env(
        scenario=open_field,
        drone={"mass": 0.04, "collision_radius": 0.08},
        rover={"wheel_radius": 0.07, "track": 0.34, "length": 0.4},
    )
    env.reset(seed=0)
    c = env.world.client
    bodies = (env.drones[0].body, env.rovers[0].body, p.getNumBodies(physicsClientId=c))
    for seed in range(1, 4):
        env.reset(seed=seed)
    assert (env.drones[0].body, env.rovers[0].body, p.getNumBodies(physicsClientId=c)) == bodies
    env.close()
    out, err = capfd.readouterr()
    assert out == "" and "b3Warning" not in err


@pytest.mark.parametrize(
    "part,values,field",
    [
        ("drone", {"collision_radius": 0.0}, "drone.collision_radius"),
        ("drone", {"collision_radius": -0.1}, "drone.collision_radius"),
        ("drone", {"izz": 1.0e-4}, "drone.izz"),
        ("drone", {"ixx": 4.0e-5}, "drone.ixx"),
        ("rover", {"length": 0.1}, "rover.length"),
    ],
)
def test_params_no_body_can_have_are_refused_naming_the_field(part, values, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        EnvConfig.from_kwargs(**{part: values})


def test_a_scenario_start_too_close_for_a_large_rover_is_refused():
    """Scenario files give starts 0.3 m of room; a rover whose footprint needs more must not
    start inside an obstacle: the env refuses the scenario, naming the field."""
    from dataclasses import replace

    from hetswarm_marl.scenarios.builtin import load_builtin
    from hetswarm_marl.scenarios.spec import ObstacleSpec

    base = load_builtin("paper-static-a")
    sx, sy = base.rovers[0].start
    near = ObstacleSpec(kind="low", position=(sx + 0.6, sy), radius=0.15)  # 0.45 m of room
    spec = replace(base, obstacles=(*base.obstacles, near))
    big = {"length": 0.9, "width": 0.6}  # body radius 0.54 m
    env = hetswarm_marl.parallel_env(scenario=spec, rover=big)
    with pytest.raises(ValueError, match=r"overlaps rovers\[0\]\.start"):
        env.reset(seed=0)
    env.close()
    ok = hetswarm_marl.parallel_env(scenario=spec)  # the default rover fits
    ok.reset(seed=0)
    ok.close()
