"""The PyBullet backend: sonars, bumpers, driving, encoders, noise and determinism, in both of its
modes (``mode``: the dynamic mode's physics and the kinematic mode's motion)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hal import REGIONS, Command, Pose, SensorNoise, World
from hal.sim import PhysicsMode, SimConfig, SimRobot
from trc.method.odometry import Odometry
from trc.method.regions import region_depths, region_masks


@pytest.fixture(params=list(PhysicsMode))
def mode(request: pytest.FixtureRequest) -> SimConfig:
    """The simulator's settings in each of its modes."""
    return SimConfig(mode=request.param)


def test_front_sonar_sees_a_wall_at_a_known_distance(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        for x in (1.0, 1.5, 2.0):  # facing the west wall at x = 0; the front sonars 0.30 ahead
            reading = robot.reset(Pose(x, 4.0, math.pi))
            front = robot.spec.sonar_names.index("sonar_front_1")
            assert reading.sonar_ranges[front] == pytest.approx(x - 0.30, abs=0.02)


def test_nothing_within_range_reads_the_time_out(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        reading = robot.reset(Pose(5.0, 4.0, 0.0))  # 4.7 m to the east wall, 3.7 m to the sides
        assert np.all(reading.sonar_ranges == robot.spec.sonar_max_range_m)


def test_region_depths_are_the_minima_of_their_sonars(paper_world: World, mode: SimConfig) -> None:
    with SimRobot(paper_world, config=mode) as robot:
        reading = robot.reset(Pose(3.6, 4.0, math.radians(30)))  # cylinder ahead-left, box ahead
        masks = region_masks(robot.spec)
        depths = region_depths(reading.sonar_ranges, masks)
        for j, region in enumerate(REGIONS):
            mine = [
                r for s, r in zip(robot.spec.sonars, reading.sonar_ranges, strict=True) if s.region == region
            ]
            assert len(mine) == 3 and depths[j] == min(mine)
        assert depths.min() < 2.0  # something is seen


def test_bumpers_press_when_pushed_into_a_wall(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        reading = robot.reset(Pose(1.0, 4.0, math.pi))  # 0.7 m from the west wall, facing it
        assert not reading.bumped and not robot.touching
        for _ in range(8):  # 4 s at 0.3 m/s: 1.2 m against 0.7 m of room
            reading = robot.step(Command(0.3, 0.0))
        front = robot.spec.bumper_names.index("bumper_front")
        assert reading.bumpers[front] and robot.touching
        assert robot.true_pose().x == pytest.approx(0.31, abs=0.02)  # stopped by the wall


def test_side_bumper_presses_on_a_wall_to_the_left(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        robot.reset(Pose(2.0, 7.2, math.radians(80)))  # nearly along the north wall, turning into it
        hit = set()
        for _ in range(10):
            reading = robot.step(Command(0.3, 0.0))
            hit |= {n for n, b in zip(robot.spec.bumper_names, reading.bumpers, strict=True) if b}
        assert hit & {"bumper_left_corner", "bumper_left", "bumper_front"}


def test_straight_line_and_odometry(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        start = Pose(1.0, 2.0, 0.0)
        odometry = Odometry(robot.spec, start, robot.reset(start))
        for _ in range(20):  # 10 s
            odometry.update(robot.step(Command(0.3, 0.0)))
        truth = robot.true_pose()
        travelled = math.hypot(truth.x - start.x, truth.y - start.y)
        assert travelled == pytest.approx(3.0, abs=0.1)
        err = math.hypot(odometry.pose.x - truth.x, odometry.pose.y - truth.y)
        assert err <= 0.02 * travelled


def test_constant_turn_rate_drives_a_circle_of_radius_v_over_omega(open_world: World, mode: SimConfig) -> None:
    v, w = 0.3, math.pi / 9
    with SimRobot(open_world, config=mode) as robot:
        start = Pose(4.0, 3.0, 0.0)
        odometry = Odometry(robot.spec, start, robot.reset(start))
        points = []
        for _ in range(36):  # one full turn: 2 pi / omega = 18 s
            odometry.update(robot.step(Command(v, w)))
            t = robot.true_pose()
            points.append((t.x, t.y))
        xy = np.array(points)
        # least-squares circle fit: x^2 + y^2 = 2 a x + 2 b y + c
        a_mat = np.column_stack([2 * xy[:, 0], 2 * xy[:, 1], np.ones(len(xy))])
        (a, b, c), *_ = np.linalg.lstsq(a_mat, (xy**2).sum(axis=1), rcond=None)
        radius = math.sqrt(c + a * a + b * b)
        assert radius == pytest.approx(v / w, rel=0.05)
        truth = robot.true_pose()
        err = math.hypot(odometry.pose.x - truth.x, odometry.pose.y - truth.y)
        assert err <= 0.02 * odometry.distance


def test_gyro_reads_the_turn_rate(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        robot.reset(Pose(4.0, 3.0, 0.0))
        for _ in range(3):
            reading = robot.step(Command(0.3, 0.2))
        assert reading.gyro_z == pytest.approx(0.2, abs=0.005)


def test_command_is_clamped_to_the_limits(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        robot.reset(open_world.home)
        w = robot.write(Command(0.3, 1.0)).turn_rate
        assert math.pi / 9 - robot.spec.turn_rate_resolution_rps <= w <= math.pi / 9
        for _ in range(2):
            reading = robot.read()
        assert reading.gyro_z == pytest.approx(math.pi / 9, abs=0.005)


def drive_log(world: World, noise: SensorNoise, seed: int, config: SimConfig) -> list:
    with SimRobot(world, config=config, noise=noise, seed=seed) as robot:
        readings = [robot.reset(world.home)]
        for k in range(12):
            readings.append(robot.step(Command(0.3, 0.3 * math.sin(k))))
        readings.append(robot.reset(world.home, seed=seed + 1))
        readings.append(robot.step(Command(0.3, 0.0)))
        return readings


NOISY = SensorNoise(
    sonar_sigma_m=0.01, gyro_sigma_rps=0.01, gyro_bias_sigma_rps=0.005, wheel_radius_error_sigma=0.01
)


def test_same_seed_same_readings_step_by_step(paper_world: World, mode: SimConfig) -> None:
    a = drive_log(paper_world, NOISY, seed=3, config=mode)
    b = drive_log(paper_world, NOISY, seed=3, config=mode)
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra.equals(rb)
    c = drive_log(paper_world, NOISY, seed=4, config=mode)
    assert not all(ra.equals(rc) for ra, rc in zip(a, c, strict=True))


def test_noise_is_off_by_default_and_history_does_not_matter(paper_world: World, mode: SimConfig) -> None:
    a = drive_log(paper_world, SensorNoise(), seed=1, config=mode)
    b = drive_log(paper_world, SensorNoise(), seed=2, config=mode)
    assert all(ra.equals(rb) for ra, rb in zip(a, b, strict=True))
    with SimRobot(paper_world, config=mode) as robot:  # a reset after driving equals a fresh start
        robot.reset(Pose(2.0, 2.0, 1.0))
        for _ in range(5):
            robot.step(Command(0.3, 0.2))
        again = robot.reset(paper_world.home)
        first = robot.step(Command(0.3, 0.0))
    with SimRobot(paper_world, config=mode) as fresh:
        start = fresh.reset(paper_world.home)
        first_fresh = fresh.step(Command(0.3, 0.0))
    assert np.array_equal(again.sonar_ranges, start.sonar_ranges)
    assert np.array_equal(
        np.diff([again.encoder_ticks, first.encoder_ticks], axis=0),
        np.diff([start.encoder_ticks, first_fresh.encoder_ticks], axis=0),
    )


def test_encoders_are_cumulative_across_resets(open_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as robot:
        robot.reset(open_world.home)
        for _ in range(4):
            reading = robot.step(Command(0.3, 0.0))
        after = robot.reset(open_world.home)
        assert np.all(after.encoder_ticks >= reading.encoder_ticks - 1)
        assert np.all(after.encoder_ticks > 1000)


def test_two_simulators_in_one_process(open_world: World, paper_world: World, mode: SimConfig) -> None:
    with SimRobot(open_world, config=mode) as a, SimRobot(paper_world, config=mode) as b:
        assert a.client != b.client
        ra = a.reset(Pose(1.0, 4.0, math.pi))
        rb = b.reset(Pose(1.0, 4.0, math.pi))
        a.step(Command(0.3, 0.0))
        assert b.true_pose().x == pytest.approx(1.0, abs=0.01)  # b did not move
        assert np.array_equal(ra.sonar_ranges, rb.sonar_ranges)  # both see the west wall


def test_control_period_must_be_whole_physics_steps(open_world: World) -> None:
    from hal import RobotSpec

    with pytest.raises(ValueError, match="whole number of physics steps"):
        SimRobot(open_world, spec=RobotSpec.from_urdf(control_period_s=0.3031))
    with SimRobot(open_world, spec=RobotSpec.from_urdf(control_period_s=0.25)) as robot:
        assert robot.substeps == round(0.25 * SimConfig().physics_hz)
    with pytest.raises(ValueError, match="rays_per_sonar"):
        SimConfig(rays_per_sonar=0)


def _drive(robot: SimRobot, pose: Pose, seed: int | None = None) -> list[tuple[object, ...]]:
    """A relocation to ``pose``, then 30 periods that turn into the box and push against it."""
    out: list[tuple[object, ...]] = []
    reading = robot.reset(pose, seed=seed)
    for k in range(30):
        out.append(
            (reading.sonar_ranges.tobytes(), reading.bumpers.tobytes(), reading.gyro_z, robot.true_pose())
        )
        reading = robot.step(Command(0.3, 0.2 * math.sin(k / 4)))
    return out


@pytest.mark.parametrize(
    "config",
    [
        SimConfig(),
        SimConfig(physics_hz=240.0, solver_iterations=50),
        SimConfig(solver_iterations=5),
        SimConfig(mode=PhysicsMode.KINEMATIC),
    ],
    ids=["default", "240-50", "120-5", "kinematic"],
)
def test_a_relocation_restores_the_scene_a_fresh_build_gives(paper_world: World, config: SimConfig) -> None:
    """Relocating to the pose built at last restores the state saved after the build and settles
    the robot again: every reading and true pose after it is, bit for bit, what a new simulator
    built at that pose gives, with contacts and sensor noise, however few the solver's iterations
    (a saved state does not hold all its warm start); a relocation to another pose builds afresh."""
    home, start = paper_world.home, Pose(3.4, 4.0, 0.0)  # start: 1.1 m before the box, facing it
    noise = SensorNoise.realistic()
    with SimRobot(paper_world, config=config, noise=noise) as robot:
        first = _drive(robot, start, seed=7)
        again = _drive(robot, start, seed=7)  # restored
        _drive(robot, home, seed=1)  # built afresh at home
        third = _drive(robot, start, seed=7)  # built afresh at the start again
    with SimRobot(paper_world, config=config, noise=noise) as fresh:
        reference = _drive(fresh, start, seed=7)
    assert any(robot_touched for robot_touched in (np.frombuffer(r[1], dtype=bool).any() for r in first))
    assert first == again == third == reference
