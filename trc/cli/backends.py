"""Choosing the robot from the command line: the simulator, or a controller on a CAN bus."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from hal import Backend, Robot, World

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


def sim_factory(gui: bool = False) -> RobotFactory:
    """Simulated robots (in real time when watched in the GUI)."""

    def make_sim(world: World) -> Robot:
        from hal.sim import SimConfig, SimRobot

        return SimRobot(world, config=SimConfig(gui=gui, realtime=gui))

    return make_sim


def robot_factory(args: argparse.Namespace, gui: bool = False) -> RobotFactory:
    """A function making the robot the arguments ask for, in a given world."""
    if getattr(args, "backend", Backend.SIM) == Backend.SIM:
        return sim_factory(gui)

    def make_can(world: World) -> Robot:
        from hal.canbus import CanRobot, open_bus

        interface = args.interface or ("virtual" if args.mock else None)
        channel = args.channel or ("vcan0" if args.mock else None)
        on_close = None
        if args.mock:
            from hal.mock import MockController

            mock_bus = open_bus(interface, channel, args.bitrate)
            mock = MockController(world, mock_bus).start()

            def on_close() -> None:
                mock.stop()
                mock_bus.shutdown()

        robot = CanRobot(
            interface=interface, channel=channel, bitrate=args.bitrate, log=args.can_log, on_close=on_close
        )
        if robot.log_path is not None and robot.log_path != args.can_log:
            print(
                f"note: {args.can_log} exists; recording the CAN traffic in {robot.log_path}", file=sys.stderr
            )
        return robot

    return make_can
