"""Helpers for the CAN tests: a mock controller on a private virtual channel."""

from __future__ import annotations

import itertools
import os
from typing import Any

import can

from hal import World
from hal.mock import MockController, MockedRobot, mock_robot

_channels = itertools.count()


def virtual_channel() -> str:
    """A channel name no other test uses (python-can's virtual buses meet by name)."""
    return f"trc-test-{os.getpid()}-{next(_channels)}"


def can_robot(
    world: World,
    interface: str = "virtual",
    channel: str | None = None,
    *,
    controller: type[MockController] = MockController,
    robot_kwargs: dict[str, Any] | None = None,
    **mock_kwargs: Any,
) -> MockedRobot:
    """``hal.mock.mock_robot`` on a channel of its own (by default); the robot's
    ``channel_name`` says which."""
    channel = channel or virtual_channel()
    robot = mock_robot(
        world, interface, channel, controller=controller, robot_kwargs=robot_kwargs, **mock_kwargs
    )
    robot.channel_name = channel  # type: ignore[attr-defined]  (for the tests' eyes only)
    return robot


def socketcan_available(channel: str = "vcan0") -> bool:
    return os.path.exists(f"/sys/class/net/{channel}")


class DroppingController(MockController):
    """A mock controller whose answers to the requests numbered ``drop`` are lost on the bus.

    Every answer to such a request is lost, the repeats for the host's retries too, until the
    controller answers another request; with ``once`` only the first answer is lost (a retry
    gets through). The controller itself acts on the requests as usual.
    """

    def __init__(self, *args: Any, drop: set[int], once: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.drop = set(drop)
        self.once = once
        self._dropping: int | None = None

    def _send(self, frames: list[can.Message]) -> None:
        decoded = self.codec.decode(frames[-1])  # STATUS, tagged like the whole answer
        seq = int(decoded[1]["seq"]) if decoded else None
        if self._dropping is not None and seq != self._dropping:
            self._dropping = None
        if seq in self.drop:
            self.drop.discard(seq)
            self._dropping = None if self.once else seq
            self.counters["answers_lost"] += 1
            return
        if seq is not None and seq == self._dropping:
            self.counters["answers_lost"] += 1
            return
        super()._send(frames)
