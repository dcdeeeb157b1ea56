"""Errors raised by ``hal``."""


class HalError(Exception):
    """Base of the errors of the robot interface."""


class RobotClosedError(HalError):
    """The robot was used after ``close()``."""


class SpecError(HalError, ValueError):
    """A robot description (URDF) lacks what the robot interface needs."""


class WorldError(HalError, ValueError):
    """A world file is malformed; the message names the file and the field."""
