"""``trc show``: a top-down picture of a world with the robot (at home or a given pose) and its
sonar cones."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from hal import REGIONS, Pose, SimConfig, World, load_world
from trc.cli.arguments import add_place_arguments
from trc.cli.backends import add_sim_arguments, sim_of

REGION_COLORS = ("tab:red", "tab:orange", "tab:olive", "tab:cyan", "tab:blue")


def register(sub: Any) -> None:
    parser = sub.add_parser("show", help="draw a world with the robot and its sonar cones")
    add_place_arguments(parser, "robot pose [m, m, deg]; default the world's home")
    parser.add_argument("--out", required=True, type=Path, help="output picture (.png)")
    parser.add_argument(
        "--shortest",
        action="store_true",
        help="draw the shortest collision-free path from the pose to the goal, and the obstacles "
        "and walls grown by the robot's clearance (one line says so where there is no path)",
    )
    add_sim_arguments(parser)
    parser.set_defaults(func=run)


def show(
    world: World, out: Path, pose: Pose | None = None, shortest: bool = False, sim: SimConfig | None = None
) -> Path:
    """Draw ``world`` with the robot at ``pose`` (home) and every sonar ray as cast; with
    ``shortest``, the shortest path from there to the goal over the grown obstacles."""
    from hal.sim import RAY_START_OFFSET_M, SimRobot
    from trc.experiment.run.figures import save_figure
    from trc.worlds.drawing import draw_robot, draw_shortest, world_axes

    at_home = pose is None or pose == world.home
    pose = pose or world.home
    with SimRobot(world, config=sim) as robot:
        robot.reset(pose)
        ranges = robot.sonar_ray_ranges()  # (n_sonars, rays) [m], from the sensor face
        spec, k = robot.spec, robot.config.rays_per_sonar
        ray_from, ray_to = robot.ray_from, robot.ray_to  # base frame [m]
    where = (
        "robot at home" if at_home else f"robot at ({pose.x:g} m, {pose.y:g} m, {pose.heading_deg:.0f} deg)"
    )
    fig, ax = world_axes(world, f"{world.name}: {where}, sonar cones as cast")
    draw_robot(ax, pose, color="tab:blue")
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    rot = np.array([[c, -s], [s, c]])
    start = ray_from[:, :2] @ rot.T + (pose.x, pose.y)  # (n_rays, 2) in the world [m]
    direction = (ray_to[:, :2] - ray_from[:, :2]) @ rot.T
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    end = start + direction * (ranges.reshape(-1) - RAY_START_OFFSET_M)[:, None]
    seen = set()
    for i, sonar in enumerate(spec.sonars):
        color = REGION_COLORS[REGIONS.index(sonar.region)]
        label = None if sonar.region in seen else sonar.region.value
        seen.add(sonar.region)
        for j in range(i * k, (i + 1) * k):
            ax.plot(
                [start[j, 0], end[j, 0]],
                [start[j, 1], end[j, 1]],
                color=color,
                lw=0.7,
                alpha=0.8,
                label=label if j == i * k else None,
            )
    if shortest:
        draw_shortest(ax, world, pose)
    ax.legend(loc="upper left", fontsize=7, title="sonar region", title_fontsize=7)
    return save_figure(fig, out)


def run(args: argparse.Namespace) -> int:
    sim = sim_of(args)
    if not sim.sonar.ideal:  # the cones as cast are the same for every sonar; what it hears is sense's
        raise ValueError(
            "--sonar: trc show draws the rays as cast; expected ideal, got specular "
            "(what the specular sonar hears: trc sense --out FILE --sonar specular)"
        )
    world = load_world(args.world)
    pose = world.pose(*args.pose) if args.pose else None
    path = show(world, args.out, pose, shortest=args.shortest, sim=sim)
    print(f"wrote {path}")
    if args.shortest:
        from trc.worlds.planning import shortest_path

        at = pose or world.home
        if not shortest_path(world, at).exists:
            print(f"no collision-free path from ({at.x:g}, {at.y:g}) to the goal: none drawn")
    return 0
