"""``trc mock-controller``: play the TRC's controller on a CAN bus, with the simulation behind it."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from typing import Any

from trc.cli.arguments import add_world_argument
from trc.cli.backends import add_noise_arguments, add_sim_arguments, noise_of, sim_of


def register(sub: Any) -> None:
    parser = sub.add_parser("mock-controller", help="answer on a CAN bus as the robot's controller would")
    add_world_argument(parser)
    parser.add_argument(
        "--interface",
        help="python-can interface, e.g. socketcan or udp_multicast (default: its configuration)",
    )
    parser.add_argument(
        "--channel",
        help="CAN channel, e.g. vcan0, or a udp_multicast group (default: its configuration; "
        "udp_multicast: a group on this machine only)",
    )
    parser.add_argument("--bitrate", type=int, help="CAN bitrate [bit/s]")
    parser.add_argument(
        "--lockstep",
        action="store_true",
        help="one control period per command (deterministic); default real time",
    )
    add_noise_arguments(parser, seed_default="unseeded until the host seeds a relocation")
    add_sim_arguments(parser)
    parser.add_argument("--seconds", type=float, help="stop after this long (default: until interrupted)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import signal
    import threading

    seconds = args.seconds
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(
            f"mock-controller: --seconds: expected a finite number of seconds > 0 (or none: until "
            f"interrupted), got {seconds}"
        )
    from hal import load_world
    from hal.canbus import describe_bus, open_bus
    from hal.mock import MockController

    # Ctrl-C (SIGINT) stops it even where it was started with SIGINT ignored, as a shell
    # without job control starts a background command (signals reach only the main thread)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    noise, noise_seed = noise_of(args)
    sim = sim_of(args)
    world = load_world(args.world)
    bus = open_bus(args.interface, args.channel, args.bitrate)
    stop = threading.Event()
    try:
        mock = MockController(
            world, bus, lockstep=args.lockstep, noise=noise.noise(), noise_seed=noise_seed, sim_config=sim
        )
        mode = "lockstep" if args.lockstep else f"real time, {mock.period_s} s periods"
        mode += f", noise {noise}, physics {sim.describe()}"
        print(
            f"mock controller on {describe_bus(bus)} ({mode}), world {world.name}; Ctrl-C stops",
            file=sys.stderr,
        )
        timer = None
        if seconds is not None:
            timer = threading.Timer(seconds, stop.set)
            timer.daemon = True  # Ctrl-C ends the process, not only the serving
            timer.start()
        try:
            with contextlib.suppress(KeyboardInterrupt):
                mock.serve(stop)
        finally:
            if timer is not None:
                timer.cancel()
        print(f"served: {dict(mock.counters)}", file=sys.stderr)
        mock.stop()
    finally:
        bus.shutdown()
    return 0
