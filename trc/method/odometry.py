"""Dead reckoning by plain integration of the wheel encoders.

The differential-drive motion model over one interval, as pure functions. With wheel travels
d_l and d_r [m] and wheel base b [m], the robot moves d = (d_l + d_r) / 2 along an arc and
turns by dtheta = (d_r - d_l) / b. Integrating at the arc's mid-heading,

    x' = x + d cos(theta + dtheta / 2)
    y' = y + d sin(theta + dtheta / 2)
    theta' = theta + dtheta

is exact to second order in dtheta (the chord of the arc is 2 R sin(dtheta / 2), against
d = R dtheta, a relative error of dtheta^2 / 24).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hal import Pose, Reading, RobotSpec, wrap_angle


def wheel_travel(spec: RobotSpec, d_ticks: npt.NDArray[np.int64]) -> tuple[float, float]:
    """Travel [m] of the left and right wheels for a change of ``d_ticks`` (2,)."""
    m = spec.meters_per_tick
    return float(d_ticks[0]) * m, float(d_ticks[1]) * m


def motion_model(pose: Pose, distance: float, dtheta: float) -> Pose:
    """``pose`` advanced by ``distance`` [m] along an arc turning by ``dtheta`` [rad]."""
    mid = pose.theta + dtheta / 2
    return Pose(
        pose.x + distance * math.cos(mid), pose.y + distance * math.sin(mid), wrap_angle(pose.theta + dtheta)
    )


class Odometry:
    """Pose by encoder integration alone, from a known start."""

    def __init__(self, spec: RobotSpec, pose: Pose, reading: Reading) -> None:
        self.spec = spec
        self.pose = pose
        self._ticks = reading.encoder_ticks.copy()
        self.distance = 0.0  # path length integrated so far [m]

    def update(self, reading: Reading) -> Pose:
        d_left, d_right = wheel_travel(self.spec, reading.encoder_ticks - self._ticks)
        self._ticks = reading.encoder_ticks.copy()
        d = (d_left + d_right) / 2
        self.distance += abs(d)
        self.pose = motion_model(self.pose, d, (d_right - d_left) / self.spec.wheel_base_m)
        return self.pose
