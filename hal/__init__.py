"""hal: the TRC robot behind one interface, simulated (PyBullet) or real (CAN).

Backends are chosen by name and imported lazily, so the CAN side never imports PyBullet::

    with hal.make_robot("sim", world="paper") as robot:
        reading = robot.reset(robot.world.home)
        reading = robot.step(hal.Command(0.3, 0.0))
"""

from __future__ import annotations

import importlib
from enum import StrEnum
from typing import Any

from hal.errors import (
    CanBusError,
    HalError,
    HardwareTimeout,
    ProtocolError,
    RobotClosedError,
    SecondHost,
    SpecError,
    WorldError,
)
from hal.noise import NoiseLevel, SensorNoise
from hal.robot import Robot
from hal.simconfig import DEFAULT_PHYSICS_HZ, DEFAULT_SOLVER_ITERATIONS, PhysicsMode, SimConfig
from hal.spec import DEFAULT_URDF, BumperSpec, RobotSpec, SonarSpec
from hal.types import REGIONS, STOP, Command, Pose, Reading, Region, wrap_angle
from hal.world import DEFAULT_WORLD, WORLDS_DIR, Obstacle, World, load_world


class Backend(StrEnum):
    """Names of the robot interface's backends."""

    SIM = "sim"
    CAN = "can"


BACKENDS: dict[str, tuple[str, str]] = {
    Backend.SIM: ("hal.sim", "SimRobot"),
    Backend.CAN: ("hal.canbus", "CanRobot"),
}


def make_robot(backend: str, **kwargs: Any) -> Robot:
    """Create the robot of the backend named ``backend`` (see ``BACKENDS``)."""
    try:
        module_name, class_name = BACKENDS[backend]
    except KeyError:
        raise ValueError(f"make_robot: expected a backend in {sorted(BACKENDS)}, got {backend!r}") from None
    cls = getattr(importlib.import_module(module_name), class_name)
    robot: Robot = cls(**kwargs)
    return robot


__all__ = [
    "BACKENDS",
    "DEFAULT_PHYSICS_HZ",
    "DEFAULT_SOLVER_ITERATIONS",
    "DEFAULT_URDF",
    "DEFAULT_WORLD",
    "REGIONS",
    "STOP",
    "WORLDS_DIR",
    "Backend",
    "BumperSpec",
    "CanBusError",
    "HardwareTimeout",
    "ProtocolError",
    "Command",
    "HalError",
    "NoiseLevel",
    "Obstacle",
    "PhysicsMode",
    "Pose",
    "Reading",
    "Region",
    "Robot",
    "RobotClosedError",
    "RobotSpec",
    "SecondHost",
    "SensorNoise",
    "SimConfig",
    "SonarSpec",
    "SpecError",
    "World",
    "WorldError",
    "load_world",
    "make_robot",
    "wrap_angle",
]
