"""``trc drive``: drive open loop at a constant speed and turn rate."""

from __future__ import annotations

import argparse
import math
from typing import Any

from hal import Command, NoiseLevel, Pose, Robot, SensorNoise, SimConfig, World, load_world
from trc.cli.arguments import add_choice_argument, add_json_argument, add_place_arguments
from trc.cli.backends import RobotFactory, add_backend_arguments, robot_factory, sim_of
from trc.cli.output import print_json
from trc.method.odometry import Odometry


def register(sub: Any) -> None:
    parser = sub.add_parser("drive", help="drive open loop; print truth and odometry")
    add_place_arguments(parser, "start pose [m, m, deg]; default the world's home")
    parser.add_argument(
        "--turn-rate",
        type=float,
        default=0.0,
        metavar="DEG_PER_S",
        help="turn rate [deg/s], positive to the left (limit 20)",
    )
    parser.add_argument("--seconds", type=float, default=10.0, help="how long [s]")
    parser.add_argument("--speed", type=float, default=0.3, metavar="M_PER_S", help="speed [m/s]")
    add_choice_argument(
        parser, "--noise", NoiseLevel, NoiseLevel.NONE, "simulated sensor errors (default none)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor errors")
    add_backend_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def drive(
    world: World,
    pose: Pose,
    turn_rate_deg: float,
    seconds: float,
    speed: float = 0.3,
    noise: SensorNoise | None = None,
    seed: int = 0,
    factory: RobotFactory | None = None,
    sim: SimConfig | None = None,
) -> dict[str, Any]:
    """Drive for ``seconds`` (rounded up to whole control periods).

    Returns the truth (``None`` on hardware), plain encoder odometry and the EKF's estimate at
    the end. ``noise`` and the physics ``sim`` apply to the default simulated robot; ``factory``
    makes another.
    """
    if not seconds >= 0:
        raise ValueError(f"drive: --seconds: expected >= 0, got {seconds}")
    if factory is None:
        from hal.sim import SimRobot

        def factory(w: World) -> Robot:
            return SimRobot(w, config=sim, noise=noise, seed=seed)

    with factory(world) as robot:
        reading = robot.reset(pose, seed=seed)
        odometry = Odometry(robot.spec, pose, reading)
        from trc.method.estimator import PoseEstimator  # filterpy (scipy.stats): only where it drives

        estimator = PoseEstimator(robot.spec)
        estimator.reset(pose, reading)
        command = Command(speed, math.radians(turn_rate_deg))
        collided = False
        periods = math.ceil(seconds / robot.spec.control_period_s - 1e-9)
        for _ in range(periods):
            reading = robot.step(command)
            odometry.update(reading)
            estimator.update(reading)
            collided = collided or reading.bumped or getattr(robot, "touching", False)
        truth = robot.true_pose()
        return {
            "truth": truth.as_dict() if truth is not None else None,
            "odometry": odometry.pose.as_dict(),
            "estimate": {**estimator.pose.as_dict(), "cov_xy_m2": estimator.covariance[:2, :2].tolist()},
            "collided": collided,
            "time_s": reading.stamp,
        }


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    if args.pose:
        x, y, heading = args.pose
        pose = world.pose(x, y, heading, start=True)
    else:
        pose = world.home
    factory = robot_factory(args) if args.backend != "sim" else None
    out = drive(
        world,
        pose,
        args.turn_rate,
        args.seconds,
        args.speed,
        args.noise.noise(),
        args.seed,
        factory,
        sim_of(args),
    )
    if args.json:
        print_json(out)
        return 0
    t, o = out["truth"], out["odometry"]
    print(f"after {out['time_s']:.1f} s{' (collided)' if out['collided'] else ''}:")
    if t is not None:
        print(f"  truth     x={t['x']:.3f} m  y={t['y']:.3f} m  heading {t['heading_deg']:.1f} deg")
    print(f"  odometry  x={o['x']:.3f} m  y={o['y']:.3f} m  heading {o['heading_deg']:.1f} deg")
    e = out["estimate"]
    print(f"  estimate  x={e['x']:.3f} m  y={e['y']:.3f} m  heading {e['heading_deg']:.1f} deg")
    return 0
