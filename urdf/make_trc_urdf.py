"""Write ``hal/trc.urdf`` (``urdf/trc.urdf`` links to it), the TRC mobile robot of the paper's Figure 1.

The URDF is the one source of the robot's geometry and sensor placement: ``hal`` reads the
wheel radius, the wheel separation and every sonar and bumper pose from it. This script only
keeps the many sensor links consistent; the file it writes is committed and a test checks that
it is up to date.

Geometry (metres, base frame at the centre of the body box, x forward, y left, z up):

- body: 0.60 x 0.60 x 0.35 box, its bottom 0.05 above the floor, so the robot is 0.40 high;
- drive wheels: radius 0.075, width 0.04, on a common axle through the centre, 0.50 apart;
  their collision shape is a sphere of the wheel's radius, which touches the floor in one
  point, so the wheel rolls on exactly its nominal radius (a cylinder's rim contacts made the
  simulated robot run 1-2 % further than its wheels turned);
- casters: two frictionless spheres of radius 0.025 fore and aft (x = +-0.25), so the robot
  turns on the spot and drives true circles; they clear the floor by 2 mm when the robot is
  level, as a sprung caster would, so the drive wheels carry the weight and keep traction
  (with rigid casters touching the floor the wheels carried a tenth of it and spun when
  starting, so the encoders ran 40 mm ahead in the first period);
- sonars: ``per_region`` per region, 15 by default, spread evenly over the front half
  (yaw -84..+84 degrees), on the body's perimeter 0.30 above the floor, named
  ``sonar_<region>_<i>``;
- bumpers: five tactile panels 1 cm proud of the front periphery (front face in three, the
  front half of each side), 0.05..0.20 above the floor, named ``bumper_<region>``.

Usage: ``python urdf/make_trc_urdf.py [--per-region N] [--out PATH]``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

REGIONS = ("right_corner", "right", "front", "left", "left_corner")  # right to left
HALF = 0.30  # half the body's side [m]
BODY_H = 0.35  # body box height [m]
FLOOR_Z = -0.225  # the floor in the base frame [m] (body centre 0.225 above it)
WHEEL_R = 0.075  # drive wheel radius [m]
WHEEL_W = 0.04  # drive wheel width [m]
WHEEL_Y = 0.25  # half the wheel separation [m]
CASTER_R = 0.025  # caster sphere radius [m]
CASTER_X = 0.25  # caster distance fore and aft of the axle [m]
CASTER_GAP = 0.002  # caster clearance above the floor when level [m]
SONAR_Z = 0.30 + FLOOR_Z  # sonar height in the base frame [m]
BUMPER_T = 0.01  # bumper panel thickness [m]
BUMPER_Z0, BUMPER_Z1 = 0.05 + FLOOR_Z, 0.20 + FLOOR_Z  # bumper panel extent in z [m]
BODY_MASS = 30.0  # [kg]
WHEEL_MASS = 1.5  # [kg]
CASTER_MASS = 0.2  # [kg]
SENSOR_MASS = 0.001  # [kg]


def _box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    return m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12


def _inertial(m: float, ixx: float, iyy: float, izz: float) -> str:
    return (
        f'    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="{m:g}"/>\n'
        f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
        "    </inertial>\n"
    )


def _fixed_joint(name: str, child: str, xyz: tuple[float, float, float], yaw: float = 0.0) -> str:
    x, y, z = xyz
    return (
        f'  <joint name="{name}_joint" type="fixed">\n    <parent link="base_link"/>\n'
        f'    <child link="{child}"/>\n'
        f'    <origin xyz="{x:.6f} {y:.6f} {z:.6f}" rpy="0 0 {yaw:.6f}"/>\n  </joint>\n'
    )


def sonar_yaws(per_region: int) -> list[float]:
    """Sonar yaws [rad], right to left, evenly spread over (-90, 90) degrees."""
    n = 5 * per_region
    step = math.pi / n
    return [-math.pi / 2 + step * (i + 0.5) for i in range(n)]


def perimeter_point(yaw: float) -> tuple[float, float]:
    """Where a ray from the centre at ``yaw`` [rad] leaves the body's square [m]."""
    c, s = math.cos(yaw), math.sin(yaw)
    t = HALF / max(abs(c), abs(s))
    return t * c, t * s


def make_urdf(per_region: int = 3) -> str:
    parts = ['<?xml version="1.0"?>\n', '<robot name="trc">\n']
    parts.append(
        "  <!-- TRC mobile robot (Hailu and Sommer, 'Learning by Biasing', Fig. 1).\n"
        "       Written by urdf/make_trc_urdf.py; edit that and regenerate. -->\n"
    )
    parts.append(
        '  <material name="body"><color rgba="0.75 0.75 0.70 1"/></material>\n'
        '  <material name="rubber"><color rgba="0.1 0.1 0.1 1"/></material>\n'
        '  <material name="sonar"><color rgba="0.9 0.7 0.1 1"/></material>\n'
        '  <material name="bumper"><color rgba="0.8 0.1 0.1 1"/></material>\n'
    )
    body = f"{2 * HALF:g} {2 * HALF:g} {BODY_H:g}"
    parts.append(
        '  <link name="base_link">\n'
        + _inertial(BODY_MASS, *_box_inertia(BODY_MASS, 2 * HALF, 2 * HALF, BODY_H))
        + f'    <visual><geometry><box size="{body}"/></geometry><material name="body"/></visual>\n'
        + f'    <collision><geometry><box size="{body}"/></geometry></collision>\n'
        + "  </link>\n"
    )
    # Drive wheels: continuous joints about +y, so a positive rate drives forward.
    wheel_ixx = WHEEL_MASS * (3 * WHEEL_R**2 + WHEEL_W**2) / 12
    wheel_iyy = WHEEL_MASS * WHEEL_R**2 / 2
    for side, y in (("left", WHEEL_Y), ("right", -WHEEL_Y)):
        parts.append(
            f'  <link name="{side}_wheel">\n'
            + _inertial(WHEEL_MASS, wheel_ixx, wheel_iyy, wheel_ixx)
            + '    <visual><origin xyz="0 0 0" rpy="1.570796 0 0"/>'
            f'<geometry><cylinder radius="{WHEEL_R:g}" length="{WHEEL_W:g}"/></geometry>'
            '<material name="rubber"/></visual>\n'
            f'    <collision><geometry><sphere radius="{WHEEL_R:g}"/></geometry></collision>\n'
            '    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>'
            '<spinning_friction value="0.0"/></contact>\n'
            "  </link>\n"
            f'  <joint name="{side}_wheel_joint" type="continuous">\n'
            '    <parent link="base_link"/>\n'
            f'    <child link="{side}_wheel"/>\n'
            f'    <origin xyz="0 {y:g} {FLOOR_Z + WHEEL_R:g}" rpy="0 0 0"/>\n'
            '    <axis xyz="0 1 0"/>\n'
            '    <limit effort="20" velocity="20"/>\n'
            '    <dynamics damping="0.0" friction="0.0"/>\n'
            "  </joint>\n"
        )
    caster_i = 2 * CASTER_MASS * CASTER_R**2 / 5
    for name, x in (("front_caster", CASTER_X), ("rear_caster", -CASTER_X)):
        parts.append(
            f'  <link name="{name}">\n'
            + _inertial(CASTER_MASS, caster_i, caster_i, caster_i)
            + f'    <visual><geometry><sphere radius="{CASTER_R:g}"/></geometry>'
            '<material name="rubber"/></visual>\n'
            f'    <collision><geometry><sphere radius="{CASTER_R:g}"/></geometry></collision>\n'
            '    <contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/>'
            '<spinning_friction value="0.0"/></contact>\n'
            "  </link>\n" + _fixed_joint(name, name, (x, 0.0, FLOOR_Z + CASTER_R + CASTER_GAP))
        )
    sensor_i = 1e-6
    yaws = sonar_yaws(per_region)
    for k, yaw in enumerate(yaws):
        region = REGIONS[k // per_region]
        name = f"sonar_{region}_{k % per_region}"
        x, y = perimeter_point(yaw)
        parts.append(
            f'  <link name="{name}">\n'
            + _inertial(SENSOR_MASS, sensor_i, sensor_i, sensor_i)
            + '    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/>'
            '<geometry><cylinder radius="0.02" length="0.01"/></geometry>'
            '<material name="sonar"/></visual>\n'
            "  </link>\n" + _fixed_joint(name, name, (x, y, SONAR_Z), yaw)
        )
    # Bumper panels: (region, centre x, centre y, size x, size y).
    third = 2 * HALF / 3
    front_x = HALF + BUMPER_T / 2
    side_len = HALF + BUMPER_T
    panels = [
        ("right_corner", side_len / 2, -(HALF + BUMPER_T / 2), side_len, BUMPER_T),
        ("right", front_x, -third, BUMPER_T, third),
        ("front", front_x, 0.0, BUMPER_T, third),
        ("left", front_x, third, BUMPER_T, third),
        ("left_corner", side_len / 2, HALF + BUMPER_T / 2, side_len, BUMPER_T),
    ]
    bz = (BUMPER_Z0 + BUMPER_Z1) / 2
    bh = BUMPER_Z1 - BUMPER_Z0
    for region, cx, cy, sx, sy in panels:
        name = f"bumper_{region}"
        size = f"{sx:.6g} {sy:.6g} {bh:.6g}"
        parts.append(
            f'  <link name="{name}">\n'
            + _inertial(SENSOR_MASS, *_box_inertia(SENSOR_MASS, sx, sy, bh))
            + f'    <visual><geometry><box size="{size}"/></geometry>'
            '<material name="bumper"/></visual>\n'
            f'    <collision><geometry><box size="{size}"/></geometry></collision>\n'
            "  </link>\n" + _fixed_joint(name, name, (cx, cy, bz))
        )
    parts.append("</robot>\n")
    return "".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-region", type=int, default=3, help="sonars per region")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parent.parent / "hal" / "trc.urdf"
    )
    args = parser.parse_args()
    if args.per_region < 1:
        parser.error("--per-region: expected a positive integer")
    args.out.write_text(make_urdf(args.per_region))


if __name__ == "__main__":
    main()
