"""The robot interface's contract, run against every backend (python-can back2back style).

Each backend is a factory in ``BACKENDS``; a backend that needs hardware skips itself where
that hardware is absent.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from hal import Command, Pose, Reading, Robot, RobotClosedError, SimConfig, World, load_world, make_robot
from hal.simconfig import PhysicsMode
from hal.world import WORLDS_DIR
from tests.canfixtures import can_robot, socketcan_available

WORLD = load_world(WORLDS_DIR / "open.toml")


def sim_robot(world: World) -> Robot:
    return make_robot("sim", world=world)


def kinematic_robot(world: World) -> Robot:
    return make_robot("sim", world=world, config=SimConfig(mode=PhysicsMode.KINEMATIC))


def socketcan_robot(world: World) -> Robot:
    if not socketcan_available("vcan0"):
        pytest.skip("SocketCAN vcan0 is not available on this host")
    return can_robot(world, interface="socketcan", channel="vcan0")


BACKENDS: dict[str, Callable[[World], Robot]] = {
    "sim": sim_robot,
    "sim-kinematic": kinematic_robot,  # the simulator's kinematic mode
    "can-virtual": can_robot,  # the CAN backend with the mock controller in a thread
    "can-socketcan": socketcan_robot,
}


@pytest.fixture(params=sorted(BACKENDS))
def robot(request: pytest.FixtureRequest) -> Iterator[Robot]:
    if request.param == "can-socketcan":
        request.applymarker(pytest.mark.socketcan)
    with BACKENDS[request.param](WORLD) as r:
        yield r


def check_reading(robot: Robot, reading: Reading) -> None:
    spec = robot.spec
    assert reading.sonar_ranges.shape == (spec.n_sonars,) and reading.sonar_ranges.dtype == np.float64
    assert np.all((reading.sonar_ranges >= 0) & (reading.sonar_ranges <= spec.sonar_max_range_m))
    assert reading.bumpers.shape == (len(spec.bumpers),) and reading.bumpers.dtype == bool
    assert reading.encoder_ticks.shape == (2,) and reading.encoder_ticks.dtype == np.int64
    assert math.isfinite(reading.gyro_z)
    with pytest.raises(ValueError):
        reading.sonar_ranges[0] = 0.0


def test_reset_gives_a_reading_at_rest(robot: Robot) -> None:
    reading = robot.reset(Pose(2.0, 2.0, 0.0))
    check_reading(robot, reading)
    assert not reading.bumped
    assert abs(reading.gyro_z) < 1e-3


def test_each_read_is_one_control_period(robot: Robot) -> None:
    first = robot.reset(Pose(2.0, 2.0, 0.0))
    robot.write(Command(0.3, 0.0))
    stamps = [first.stamp]
    for _ in range(3):
        reading = robot.read()
        check_reading(robot, reading)
        stamps.append(reading.stamp)
    assert np.diff(stamps) == pytest.approx([robot.spec.control_period_s] * 3, abs=1e-6)


def test_forward_command_turns_both_wheels_forward(robot: Robot) -> None:
    start = robot.reset(Pose(2.0, 2.0, 0.0))
    reading = start
    for _ in range(4):
        reading = robot.step(Command(0.3, 0.0))
    d = (reading.encoder_ticks - start.encoder_ticks) * robot.spec.meters_per_tick
    assert d == pytest.approx([0.6, 0.6], abs=0.03)


def test_stop_stops(robot: Robot) -> None:
    robot.reset(Pose(2.0, 2.0, 0.0))
    robot.step(Command(0.3, 0.1))
    robot.step(Command(0.0, 0.0))
    a = robot.read()
    b = robot.read()
    assert np.abs(b.encoder_ticks - a.encoder_ticks).max() <= 1  # at rest, up to a tick of jitter


def test_commands_are_clamped_and_checked(robot: Robot) -> None:
    robot.reset(Pose(2.0, 2.0, 0.0))
    clamped = robot.write(Command(10.0, -10.0))
    spec = robot.spec
    assert clamped.speed == spec.max_speed_mps
    assert (
        -spec.max_turn_rate_rps
        <= clamped.turn_rate
        <= -spec.max_turn_rate_rps + spec.turn_rate_resolution_rps
    )
    assert robot.command == clamped
    with pytest.raises(TypeError, match="expected a hal.Command"):
        robot.write((0.3, 0.0))  # type: ignore[arg-type]


def test_closed_robot_refuses_and_close_is_idempotent(robot: Robot) -> None:
    robot.close()
    robot.close()
    assert robot.closed
    with pytest.raises(RobotClosedError):
        robot.read()
    with pytest.raises(RobotClosedError):
        robot.reset(Pose(2.0, 2.0, 0.0))


def test_unknown_backend() -> None:
    with pytest.raises(ValueError, match="expected a backend in"):
        make_robot("teleport")
