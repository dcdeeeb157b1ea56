"""``trc sense``: what the robot senses at a pose."""

from __future__ import annotations

import argparse
from typing import Any

from hal import Pose, World, load_world
from trc.cli.arguments import add_json_argument, add_pose_argument, add_world_argument
from trc.cli.backends import RobotFactory, add_backend_arguments, robot_factory, sim_factory
from trc.cli.output import print_json
from trc.method.regions import region_depths, region_dict, region_masks


def register(sub: Any) -> None:
    parser = sub.add_parser("sense", help="sonars, region depths and bumpers at a pose")
    add_world_argument(parser)
    add_pose_argument(parser, "robot pose [m, m, deg]; default the world's home")
    add_backend_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def sense(world: World, pose: Pose, factory: RobotFactory | None = None) -> dict[str, Any]:
    """The readings at ``pose``: per sonar, per region (eq. 1), bumpers, collision.

    ``collision`` is a pressed bumper, or, in the simulator, any contact of the robot.
    """
    with (factory or sim_factory())(world) as robot:
        reading = robot.reset(pose)
        spec = robot.spec
        return {
            "sonars": [
                {"name": s.name, "region": s.region.value, "range_m": float(r)}
                for s, r in zip(spec.sonars, reading.sonar_ranges, strict=True)
            ],
            "regions": region_dict(region_depths(reading.sonar_ranges, region_masks(spec))),
            "bumpers": {b.name: bool(v) for b, v in zip(spec.bumpers, reading.bumpers, strict=True)},
            "collision": bool(reading.bumped or getattr(robot, "touching", False)),
        }


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    pose = world.pose(*args.pose) if args.pose else world.home
    out = sense(world, pose, robot_factory(args))
    if args.json:
        print_json(out)
        return 0
    print(f"{world.name}: robot at x={pose.x:.2f} m, y={pose.y:.2f} m, heading {pose.heading_deg:.1f} deg")
    for name, depth in out["regions"].items():
        print(f"  {name:<13} {depth:5.3f} m")
    pressed = [n for n, v in out["bumpers"].items() if v]
    print(f"  bumpers      {', '.join(pressed) or 'none pressed'}; collision: {out['collision']}")
    return 0
