"""``trc show``: a top-down picture of a world with the robot at home and its sonar cones."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from hal import REGIONS, Pose, World, load_world
from trc.cli import add_world_argument

REGION_COLORS = ("tab:red", "tab:orange", "tab:olive", "tab:cyan", "tab:blue")


def register(sub: Any) -> None:
    parser = sub.add_parser("show", help="draw a world with the robot and its sonar cones")
    add_world_argument(parser)
    parser.add_argument(
        "--pose",
        nargs=3,
        type=float,
        metavar=("X", "Y", "HEADING_DEG"),
        help="robot pose [m, m, deg]; default the world's home",
    )
    parser.add_argument("--out", required=True, type=Path, help="output picture (.png)")
    parser.set_defaults(func=run)


def show(world: World, out: Path, pose: Pose | None = None) -> Path:
    """Draw ``world`` with the robot at ``pose`` (home) and every sonar ray as cast."""
    from hal.sim import SimRobot
    from trc.plotting import draw_robot, save_figure, world_axes

    pose = pose or world.home
    with SimRobot(world) as robot:
        robot.reset(pose)
        ranges = robot.sonar_ray_ranges()  # (n_sonars, rays) [m]
        spec, k = robot.spec, robot.config.rays_per_sonar
    fig, ax = world_axes(world, f"{world.name}: robot at home, sonar cones as cast")
    draw_robot(ax, pose, color="tab:blue")
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    half = spec.sonar_cone_half_angle
    offsets = np.linspace(-half, half, k) if k > 1 else np.zeros(1)
    seen = set()
    for i, sonar in enumerate(spec.sonars):
        ox = pose.x + c * sonar.x - s * sonar.y
        oy = pose.y + s * sonar.x + c * sonar.y
        color = REGION_COLORS[REGIONS.index(sonar.region)]
        label = None if sonar.region in seen else sonar.region.value
        seen.add(sonar.region)
        for j, off in enumerate(offsets):
            a = pose.theta + sonar.yaw + off
            r = ranges[i, j]
            ax.plot(
                [ox, ox + r * math.cos(a)],
                [oy, oy + r * math.sin(a)],
                color=color,
                lw=0.7,
                alpha=0.8,
                label=label if j == 0 else None,
            )
    ax.legend(loc="upper left", fontsize=7, title="sonar region", title_fontsize=7)
    return save_figure(fig, out)


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    pose = Pose.from_degrees(*args.pose) if args.pose else None
    path = show(world, args.out, pose)
    print(f"wrote {path}")
    return 0
