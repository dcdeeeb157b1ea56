"""Errors raised by ``hal``."""


class HalError(Exception):
    """Base of the errors of the robot interface."""


class RobotClosedError(HalError):
    """The robot was used after ``close()``."""


class SpecError(HalError, ValueError):
    """A robot description (URDF) lacks what the robot interface needs."""


class WorldError(HalError, ValueError):
    """A world file is malformed; the message names the file and the field."""


class HardwareTimeout(HalError):
    """The controller did not answer in time (no heartbeat, or a period's frames missing).

    The robot interface has commanded a stop before raising it.
    """


class CanBusError(HalError):
    """The CAN bus failed (python-can's ``CanError``, bus off, interface gone)."""


class SecondHost(CanBusError):
    """Another host drives the controller on this bus: its requests are there, or the controller
    says so (``STATUS.errors`` bit 3). One controller answers one host; the trials of two are
    neither's."""


class ProtocolError(HalError, ValueError):
    """A frame that does not decode as its ID says."""
