"""The robot interface: a small abstract surface, the shared work written once here.

Modelled on python-can's ``BusABC``: backends implement the private ``_reset``, ``_write``,
``_read`` and ``_close``; the public methods add clamping, validation, the closed check and
the context manager. Nothing here assumes a simulator: a reading is what a real controller
reports at the end of a control period, and ``reset`` is a relocation that on a real robot an
operator or the controller carries out.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from types import TracebackType
from typing import Self

from hal.errors import RobotClosedError
from hal.spec import RobotSpec
from hal.types import STOP, Command, Pose, Reading


class Robot(ABC):
    """A TRC robot behind one interface, simulated or real.

    The cycle is ``write(command)`` then ``read()``: ``read`` returns the reading at the end of
    the next control period, during which the last command written is applied (a real
    controller holds it; the simulator steps its physics). ``step`` does both.
    """

    def __init__(self, spec: RobotSpec) -> None:
        self._spec = spec
        self._closed = False
        self._command = STOP

    @property
    def spec(self) -> RobotSpec:
        return self._spec

    @property
    def command(self) -> Command:
        """The command in force (after clamping)."""
        return self._command

    @property
    def closed(self) -> bool:
        return self._closed

    # -- public API ---------------------------------------------------------------------------
    def reset(self, pose: Pose, *, seed: int | None = None) -> Reading:
        """Stop, relocate the robot to ``pose`` and return the reading there, at rest.

        ``seed`` reseeds the backend's own random draws (simulated sensor noise), Gymnasium
        style; ``None`` keeps the current generator.
        """
        self._check_open()
        self._command = STOP
        return self._reset(pose, seed)

    def write(self, command: Command) -> Command:
        """Set the command for the following control periods; returns it clamped."""
        self._check_open()
        if not isinstance(command, Command):
            raise TypeError(f"write: expected a hal.Command, got {type(command).__name__}")
        self._command = self._spec.clamp(command)
        self._write(self._command)
        return self._command

    def read(self, timeout: float | None = None) -> Reading:
        """The reading at the end of the next control period.

        ``timeout`` [s] bounds the wait on hardware; ``None`` is the backend's default.
        """
        self._check_open()
        return self._read(timeout)

    def step(self, command: Command, timeout: float | None = None) -> Reading:
        """``write(command)`` then ``read(timeout)``."""
        self.write(command)
        return self.read(timeout)

    def true_pose(self) -> Pose | None:
        """The pose as the world knows it, for evaluation only; ``None`` on hardware."""
        return None

    def true_contact(self) -> bool | None:
        """Whether any part of the robot touched an obstacle or a wall at the last reading, as
        the world knows it (bumpers or not), for evaluation only; ``None`` on hardware."""
        return None

    def close(self) -> None:
        """Stop and release the backend; idempotent."""
        if self._closed:
            return
        try:
            self._close()
        finally:
            self._closed = True

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RobotClosedError(f"{type(self).__name__}: the robot is closed")

    # -- backend hooks ------------------------------------------------------------------------
    @abstractmethod
    def _reset(self, pose: Pose, seed: int | None) -> Reading: ...

    @abstractmethod
    def _write(self, command: Command) -> None: ...

    @abstractmethod
    def _read(self, timeout: float | None) -> Reading: ...

    @abstractmethod
    def _close(self) -> None: ...
