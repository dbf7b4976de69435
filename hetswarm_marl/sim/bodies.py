"""Vehicle bodies built from their parameters: ``QuadrotorParams`` / ``RoverParams`` are the one
source of truth for mass, inertia and collision geometry.

Each body is written as URDF text (explicit inertials, so PyBullet stays silent) and loaded once
per world; resets only re-pose it. With the default parameters the text carries exactly the
values of the original hand-written URDFs, so the default physics is unchanged.

Rover layout (base frame = chassis centre, ``CHASSIS_HEIGHT_M`` above the ground at rest): a
``length x width x CHASSIS_BOX_HEIGHT_M`` box; two driven sphere wheels at ``y = +-track / 2``
whose axles sit ``wheel_radius`` above the ground; two passive sphere casters on the chassis
link, ``CASTER_INSET_M`` inside the front and rear faces, touching the ground.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

from hetswarm_marl.config import QuadrotorParams, RoverParams
from hetswarm_marl.sim.bullet import p
from hetswarm_marl.sim.world import BulletWorld

DRONE_COLLISION_LENGTH_M = 0.025
"""Length of the quadrotor's collision cylinder (its radius is ``collision_radius``)."""
CHASSIS_HEIGHT_M = 0.10
"""Height of the rover's chassis frame above the ground when resting on its wheels."""
CHASSIS_BOX_HEIGHT_M = 0.08
WHEEL_MASS_KG = 0.2
"""Mass of each driven wheel (``RoverParams.mass`` is the chassis alone)."""
WHEEL_WIDTH_M = 0.03
"""Visual width of a wheel (wheels collide as spheres)."""
CASTER_RADIUS_M = 0.025
CASTER_INSET_M = 0.04
"""Caster centres sit this far inside the chassis' front and rear faces."""


def _num(x: float) -> str:
    """URDF number: 12 significant digits (exact for the parameters people type; drops the
    last-bit noise of derived values such as 3 / 12 * (0.26^2 + 0.08^2))."""
    return f"{float(x):.12g}"


def _vec(*xs: float) -> str:
    return " ".join(_num(x) for x in xs)


def _inertial(mass: float, ixx: float, iyy: float, izz: float) -> str:
    return (
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{_num(mass)}"/>\n'
        f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0"'
        f' izz="{_num(izz)}"/>\n'
        "    </inertial>\n"
    )


def quadrotor_urdf(params: QuadrotorParams) -> str:
    """URDF text of the quadrotor: one rigid link with the params' mass and principal inertias,
    colliding as a cylinder of radius ``collision_radius`` (rotors are forces, not links)."""
    cyl = (
        f'<cylinder radius="{_num(params.collision_radius)}"'
        f' length="{_num(DRONE_COLLISION_LENGTH_M)}"/>'
    )
    return (
        '<?xml version="1.0"?>\n'
        '<robot name="hetswarm_quadrotor">\n'
        '  <link name="base_link">\n'
        + _inertial(params.mass, params.ixx, params.iyy, params.izz)
        + "    <visual>\n"
        f"      <geometry>{cyl}</geometry>\n"
        '      <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>\n'
        "    </visual>\n"
        f"    <collision><geometry>{cyl}</geometry></collision>\n"
        "  </link>\n"
        "</robot>\n"
    )


@dataclass(frozen=True)
class RoverGeometry:
    """Where the rover's parts sit in its base frame (m), derived from ``RoverParams``."""

    wheel_y: float
    """Lateral offset of each driven wheel's centre (half the track)."""
    axle_z: float
    """Height of the wheel axles relative to the chassis centre (negative: below it)."""
    caster_x: float
    """Longitudinal offset of each caster's centre."""
    caster_z: float
    """Height of the caster centres relative to the chassis centre."""
    chassis_inertia: tuple[float, float, float]
    """Principal inertias of the chassis box (kg m^2)."""
    wheel_inertia: tuple[float, float, float]
    """Principal inertias of a wheel (kg m^2): 0.4 m r^2 transverse, m r^2 / 2 about the axle."""


def rover_geometry(params: RoverParams) -> RoverGeometry:
    m, lx, ly, lz = params.mass, params.length, params.width, CHASSIS_BOX_HEIGHT_M
    r = params.wheel_radius
    transverse, axial = 0.4 * WHEEL_MASS_KG * r * r, 0.5 * WHEEL_MASS_KG * r * r
    return RoverGeometry(
        wheel_y=0.5 * params.track,
        axle_z=r - CHASSIS_HEIGHT_M,
        caster_x=0.5 * lx - CASTER_INSET_M,
        caster_z=CASTER_RADIUS_M - CHASSIS_HEIGHT_M,
        chassis_inertia=(
            m / 12 * (ly * ly + lz * lz),
            m / 12 * (lx * lx + lz * lz),
            m / 12 * (lx * lx + ly * ly),
        ),
        wheel_inertia=(transverse, axial, transverse),
    )


def rover_urdf(params: RoverParams) -> str:
    """URDF text of the differential-drive rover (see the module docstring for the layout)."""
    g = rover_geometry(params)
    sides = (("left", g.wheel_y), ("right", -g.wheel_y))
    return (
        '<?xml version="1.0"?>\n<robot name="hetswarm_rover">\n'
        + _chassis_link(params, g)
        + "".join(_wheel_link(side, params.wheel_radius, g) for side, _ in sides)
        + "".join(_wheel_joint(side, y, g) for side, y in sides)
        + "</robot>\n"
    )


def _chassis_link(params: RoverParams, g: RoverGeometry) -> str:
    box = f'<box size="{_vec(params.length, params.width, CHASSIS_BOX_HEIGHT_M)}"/>'
    casters = "".join(
        "    <collision>\n"
        f'      <origin xyz="{_vec(x, 0.0, g.caster_z)}" rpy="0 0 0"/>\n'
        f'      <geometry><sphere radius="{_num(CASTER_RADIUS_M)}"/></geometry>\n'
        "    </collision>\n"
        for x in (g.caster_x, -g.caster_x)
    )
    return (
        '  <link name="chassis">\n' + _inertial(params.mass, *g.chassis_inertia) + "    <visual>\n"
        f"      <geometry>{box}</geometry>\n"
        '      <material name="blue"><color rgba="0.1 0.3 0.9 1"/></material>\n'
        "    </visual>\n"
        f"    <collision><geometry>{box}</geometry></collision>\n" + casters + "  </link>\n"
    )


def _wheel_link(side: str, radius: float, g: RoverGeometry) -> str:
    r = _num(radius)
    return (
        f'  <link name="{side}_wheel">\n'
        + _inertial(WHEEL_MASS_KG, *g.wheel_inertia)
        + "    <visual>\n"
        '      <origin xyz="0 0 0" rpy="1.5708 0 0"/>\n'
        f'      <geometry><cylinder radius="{r}" length="{_num(WHEEL_WIDTH_M)}"/></geometry>\n'
        '      <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>\n'
        "    </visual>\n"
        f'    <collision><geometry><sphere radius="{r}"/></geometry></collision>\n'
        "  </link>\n"
    )


def _wheel_joint(side: str, y: float, g: RoverGeometry) -> str:
    return (
        f'  <joint name="{side}_wheel_joint" type="continuous">\n'
        '    <parent link="chassis"/>\n'
        f'    <child link="{side}_wheel"/>\n'
        f'    <origin xyz="{_vec(0.0, y, g.axle_z)}" rpy="0 0 0"/>\n'
        '    <axis xyz="0 1 0"/>\n'
        "  </joint>\n"
    )


def load_body(world: BulletWorld, urdf_text: str, position=(0.0, 0.0, 0.0)) -> int:
    """Load a generated URDF into ``world`` (explicit inertials taken as written). Called once
    per body and world, never per reset.

    PyBullet reads URDF only from files: the text goes to a private temporary file (``mkstemp``:
    mode 0600, random name), removed as soon as Bullet has parsed it."""
    fd, name = tempfile.mkstemp(suffix=".urdf", prefix="hetswarm_marl-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as file:
            file.write(urdf_text)
        return p.loadURDF(
            name, position, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=world.client
        )
    finally:
        os.unlink(name)
