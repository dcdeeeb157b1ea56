"""Helpers for the CAN tests: a mock controller on a private virtual channel."""

from __future__ import annotations

import itertools
import os

import can

from hal import World
from hal.canbus import CanRobot
from hal.mock import MockController

_channels = itertools.count()


def virtual_channel() -> str:
    """A channel name no other test uses (python-can's virtual buses meet by name)."""
    return f"trc-test-{os.getpid()}-{next(_channels)}"


def can_robot(
    world: World, interface: str = "virtual", channel: str | None = None, **mock_kwargs
) -> CanRobot:
    """A CanRobot whose controller is a MockController in a thread; closing it stops both."""
    channel = channel or virtual_channel()
    mock_bus = can.Bus(interface=interface, channel=channel)
    mock = MockController(world, mock_bus, **mock_kwargs).start()

    def stop() -> None:
        mock.stop()
        mock_bus.shutdown()

    robot = CanRobot(interface=interface, channel=channel, on_close=stop)
    robot.mock = mock  # type: ignore[attr-defined]  (for the tests' eyes only)
    robot.channel_name = channel  # type: ignore[attr-defined]
    return robot


def socketcan_available(channel: str = "vcan0") -> bool:
    return os.path.exists(f"/sys/class/net/{channel}")
