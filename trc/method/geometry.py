"""Small planar geometry shared by the trainer, the bias and the learner."""

from __future__ import annotations

import math

from hal import Pose, wrap_angle


def goal_angle(pose: Pose, goal: tuple[float, float]) -> float:
    """Angle theta [rad] from the heading to the vector from the robot to the goal.

    In [-pi, pi), positive when the goal lies to the left.
    """
    return wrap_angle(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.theta)


def goal_distance(pose: Pose, goal: tuple[float, float]) -> float:
    """Distance [m] from the robot to the goal."""
    return math.hypot(goal[0] - pose.x, goal[1] - pose.y)
