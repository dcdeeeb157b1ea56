"""Choosing the robot from the command line: the simulator, or a controller on a CAN bus.

``add_backend_arguments`` and ``robot_factory`` pick the backend; ``add_noise_arguments`` and
``noise_of`` / ``sim_factory`` give the simulated robot (and the in-process mock controller)
its sensor errors.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from hal import Backend, NoiseLevel, Robot, World

RobotFactory = Callable[[World], Robot]


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("robot backend")
    group.add_argument(
        "--backend",
        type=Backend,
        choices=list(Backend),
        default=Backend.SIM,
        help="sim (PyBullet, default) or can (a controller on a CAN bus)",
    )
    group.add_argument(
        "--interface",
        help="python-can interface, e.g. socketcan or virtual "
        "(default: python-can's configuration; virtual with --mock)",
    )
    group.add_argument("--channel", help="CAN channel, e.g. vcan0 (default: python-can's configuration)")
    group.add_argument("--bitrate", type=int, help="CAN bitrate [bit/s]")
    group.add_argument("--mock", action="store_true", help="start a mock controller in this process")
    group.add_argument(
        "--can-log",
        type=Path,
        metavar="FILE",
        help="record all CAN traffic (.asc, .blf, .log); an existing FILE is kept and the "
        "recording goes to FILE's name numbered, e.g. run.1.asc",
    )


def add_noise_arguments(
    parser: argparse.ArgumentParser, *, from_run: bool = False, seed_default: str = "the run's --seed"
) -> None:
    """``--noise none|realistic`` and ``--noise-seed S``.

    With ``from_run`` both default to ``None``, for the caller to take a run's own setting;
    ``seed_default`` says in the help what a missing ``--noise-seed`` means.
    """
    group = parser.add_argument_group("sensor noise of the simulated robot")
    group.add_argument(
        "--noise",
        type=NoiseLevel,
        choices=list(NoiseLevel),
        default=None if from_run else NoiseLevel.NONE,
        help="none (default" + (": the run's" if from_run else "") + ") or realistic "
        "(hal.SensorNoise.realistic(): sonar, gyro noise and bias, wheel radii); for an external "
        "CAN controller, what it was started with (trc mock-controller --noise)",
    )
    group.add_argument(
        "--noise-seed",
        type=int,
        metavar="S",
        help=f"seed of the sensor errors; each trial's comes from (S, trial) (default: {seed_default})",
    )


def noise_of(args: argparse.Namespace) -> tuple[NoiseLevel, int | None]:
    """The sensor noise the arguments ask for, and its seed (``None``: the run's seed)."""
    from hal.noise import check_seed

    seed = check_seed(getattr(args, "noise_seed", None), "--noise-seed")
    return getattr(args, "noise", None) or NoiseLevel.NONE, seed


def sim_factory(
    gui: bool = False, noise: NoiseLevel = NoiseLevel.NONE, seed: int | None = None
) -> RobotFactory:
    """Simulated robots (in real time when watched in the GUI) with the sensor errors ``noise``.

    ``seed`` seeds the errors until a reset is seeded (training seeds every trial's).
    """

    def make_sim(world: World) -> Robot:
        from hal.sim import SimConfig, SimRobot

        return SimRobot(world, config=SimConfig(gui=gui, realtime=gui), noise=noise.noise(), seed=seed)

    return make_sim


def robot_factory(args: argparse.Namespace, gui: bool = False) -> RobotFactory:
    """A function making the robot the arguments ask for, in a given world."""
    noise, noise_seed = noise_of(args)
    if getattr(args, "backend", Backend.SIM) == Backend.SIM:
        return sim_factory(gui, noise, noise_seed)

    def make_can(world: World) -> Robot:
        from hal.canbus import CanRobot

        robot: CanRobot
        if args.mock:
            from hal.mock import mock_robot

            robot = mock_robot(
                world,
                args.interface or "virtual",
                args.channel or "vcan0",
                args.bitrate,
                robot_kwargs={"log": args.can_log},
                noise=noise.noise(),
                noise_seed=noise_seed,
            )
        else:
            robot = CanRobot(
                interface=args.interface, channel=args.channel, bitrate=args.bitrate, log=args.can_log
            )
        if robot.log_path is not None and robot.log_path != args.can_log:
            print(
                f"note: {args.can_log} exists; recording the CAN traffic in {robot.log_path}", file=sys.stderr
            )
        return robot

    return make_can
