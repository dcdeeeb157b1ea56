"""``trc sense``: what the robot senses at a pose."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hal import Backend, Pose, SimConfig, World, load_world
from hal.simconfig import SonarMode, SonarModel
from trc.cli.arguments import add_json_argument, add_place_arguments
from trc.cli.backends import RobotFactory, add_backend_arguments, robot_factory, sim_factory, sim_of
from trc.cli.output import print_json
from trc.method.regions import region_depths, region_dict, region_masks


def register(sub: Any) -> None:
    parser = sub.add_parser("sense", help="sonars, region depths and bumpers at a pose")
    add_place_arguments(parser, "robot pose [m, m, deg]; default the world's home")
    add_json_argument(parser)
    picture = "draw every sonar ray beside the ideal sonar's: which echoed, which a smooth surface sent "
    parser.add_argument(
        "--out",
        type=Path,
        metavar="FILE",
        help=picture + "away, which came back from a second surface (the simulator; .png, .svg, .pdf)",
    )
    add_backend_arguments(parser)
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


def draw(world: World, pose: Pose, out: Path, sim: SimConfig) -> Path:
    """The rays of a reading at ``pose``, as the ideal and the specular sonar hear them, side by
    side, around the robot (the specular sonar ``sim``'s own, else ``SonarModel``'s defaults)."""
    from hal.sim import SimRobot
    from trc.experiment.run.figures import save_figure
    from trc.worlds.drawing import draw_robot, draw_sonar_rays, draw_world, plt

    with SimRobot(world, config=sim) as robot:
        robot.reset(pose)
        model = sim.sonar if not sim.sonar.ideal else SonarModel(mode=SonarMode.SPECULAR)
        trace = robot.sonar_trace(model)
        reach = robot.spec.sonar_max_range_m + 0.5
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    titles = ("the ideal sonar", f"the specular sonar (critical angle {model.critical_angle_deg:g} deg)")
    for ax, title, ideal in zip(axes, titles, (True, False), strict=True):
        draw_world(ax, world)
        draw_robot(ax, pose)
        draw_sonar_rays(ax, trace, ideal=ideal)
        ax.set_xlim(pose.x - reach, pose.x + reach)
        ax.set_ylim(pose.y - reach, pose.y + reach)
        ax.set_title(title)
        ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(f"{world.name}: robot at ({pose.x:g} m, {pose.y:g} m, {pose.heading_deg:.0f} deg)")
    return save_figure(fig, out)


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    pose = world.pose(*args.pose) if args.pose else world.home
    if args.out is not None and getattr(args, "backend", Backend.SIM) != Backend.SIM:
        raise ValueError("sense: --out draws the simulator's rays; it goes with --backend sim")
    out = sense(world, pose, robot_factory(args))
    if args.out is not None:
        out["figure"] = str(draw(world, pose, args.out, sim_of(args)))
    if args.json:
        print_json(out)
        return 0
    print(f"{world.name}: robot at x={pose.x:.2f} m, y={pose.y:.2f} m, heading {pose.heading_deg:.1f} deg")
    for name, depth in out["regions"].items():
        print(f"  {name:<13} {depth:5.3f} m")
    pressed = [n for n, v in out["bumpers"].items() if v]
    print(f"  bumpers      {', '.join(pressed) or 'none pressed'}; collision: {out['collision']}")
    if "figure" in out:
        print(f"  the rays: {out['figure']}")
    return 0
