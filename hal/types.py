"""Plain values that cross the robot interface: poses, commands, readings."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import numpy.typing as npt


class Region(StrEnum):
    """The five sonar regions of the paper's section 2, right to left."""

    RIGHT_CORNER = "right_corner"
    RIGHT = "right"
    FRONT = "front"
    LEFT = "left"
    LEFT_CORNER = "left_corner"


REGIONS: tuple[Region, ...] = tuple(Region)


def wrap_angle(a: float) -> float:
    """``a`` [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose in the world frame."""

    x: float  # [m]
    y: float  # [m]
    theta: float  # heading, counter-clockwise from +x [rad]

    @classmethod
    def from_degrees(cls, x: float, y: float, heading_deg: float) -> Pose:
        return cls(float(x), float(y), math.radians(heading_deg))

    @property
    def heading_deg(self) -> float:
        return math.degrees(self.theta)

    def as_dict(self) -> dict[str, float]:
        return {"x": self.x, "y": self.y, "heading_deg": math.degrees(wrap_angle(self.theta))}


@dataclass(frozen=True, slots=True)
class Command:
    """What the robot is told to do for the next control period.

    The base class of the robot interface clamps it to the spec's limits.
    """

    speed: float  # forward speed v [m/s]
    turn_rate: float  # yaw rate omega, positive to the left [rad/s]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and math.isfinite(self.turn_rate)):
            raise ValueError(
                f"Command: expected finite speed and turn_rate, got {self.speed!r}, {self.turn_rate!r}"
            )


STOP = Command(0.0, 0.0)


@dataclass(frozen=True, slots=True, eq=False)
class Reading:
    """What the robot senses at the end of a control period.

    Only what a real TRC robot has: no pose. Arrays are read-only.
    """

    stamp: float  # controller time [s]
    sonar_ranges: npt.NDArray[np.float64]  # (n_sonars,) [m], the spec's max range for no echo
    bumpers: npt.NDArray[np.bool_]  # (n_bumpers,) True where pressed
    encoder_ticks: npt.NDArray[np.int64]  # (2,) cumulative ticks, [left, right]
    gyro_z: float  # yaw rate [rad/s]

    def __post_init__(self) -> None:
        for name in ("sonar_ranges", "bumpers", "encoder_ticks"):
            getattr(self, name).flags.writeable = False

    @property
    def bumped(self) -> bool:
        """True when any tactile sensor is pressed."""
        return bool(self.bumpers.any())

    def equals(self, other: Reading) -> bool:
        """Exact equality of every field (for determinism checks)."""
        return (
            self.stamp == other.stamp
            and self.gyro_z == other.gyro_z
            and np.array_equal(self.sonar_ranges, other.sonar_ranges)
            and np.array_equal(self.bumpers, other.bumpers)
            and np.array_equal(self.encoder_ticks, other.encoder_ticks)
        )
