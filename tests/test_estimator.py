"""The EKF: Jacobians, accuracy against the simulator, drift under noise, and consistency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from hal import Command, Pose, Reading, RobotSpec, SensorNoise, World
from hal.sim import SimRobot
from trc.method.estimator import (
    EstimatorConfig,
    PoseEstimator,
    angle_residual,
    jacobian_f,
    jacobian_u,
    motion_model,
    wheel_travel_variance,
)
from trc.method.odometry import Odometry

SPEC = RobotSpec.from_urdf()
B = SPEC.wheel_base_m


def numeric_jacobian(fn, x0: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    f0 = fn(x0)
    cols = []
    for i in range(len(x0)):
        dx = np.zeros_like(x0)
        dx[i] = eps
        cols.append((fn(x0 + dx) - f0) / eps)
    return np.array(cols).T


def test_jacobians_match_finite_differences() -> None:
    s = np.array([1.0, 2.0, 0.7, 0.6])
    u = np.array([0.14, 0.16])
    f = numeric_jacobian(lambda x: motion_model(x, tuple(u), B), s)
    v = numeric_jacobian(lambda uu: motion_model(s, tuple(uu), B), u)
    assert jacobian_f(s, tuple(u), B) == pytest.approx(f, abs=1e-5)
    assert jacobian_u(s, tuple(u), B) == pytest.approx(v, abs=1e-5)


def test_angle_residual_wraps() -> None:
    assert angle_residual(np.array([3.1]), np.array([-3.1])) == pytest.approx([6.2 - 2 * math.pi])


def drive(world: World, start: Pose, schedule, noise: SensorNoise | None = None, seed: int = 0):
    with SimRobot(world, noise=noise, seed=seed) as robot:
        reading = robot.reset(start, seed=seed)
        est, odo = PoseEstimator(robot.spec), Odometry(robot.spec, start, reading)
        est.reset(start, reading)
        collided = False
        for k in range(len(schedule)):
            reading = robot.step(Command(0.3, schedule[k]))
            est.update(reading)
            odo.update(reading)
            collided |= robot.touching
        return robot.true_pose(), est.pose, odo, collided


@pytest.mark.parametrize("turn_rate", [0.0, math.pi / 9], ids=["line", "circle"])
def test_noise_off_estimate_within_one_percent_of_the_distance(open_world: World, turn_rate: float) -> None:
    truth, est, odo, collided = drive(open_world, Pose(4.0, 3.0, 0.0), [turn_rate] * 36)
    assert not collided
    assert math.hypot(est.x - truth.x, est.y - truth.y) <= 0.01 * odo.distance


def turning_schedule(periods: int = 120) -> list[float]:
    """60 s of turns that stay in the arena: 12 and 4 deg/s to the left, 10 s each in turn."""
    return [math.radians(12.0 if (k // 20) % 2 == 0 else 4.0) for k in range(periods)]


def test_realistic_noise_filter_beats_plain_integration(open_world: World) -> None:
    schedule = turning_schedule()
    ekf_err, odo_err = [], []
    for seed in range(10):
        truth, est, odo, collided = drive(
            open_world, Pose(5.0, 1.8, 0.0), schedule, SensorNoise.realistic(), seed
        )
        assert not collided
        ekf_err.append(math.hypot(est.x - truth.x, est.y - truth.y))
        odo_err.append(math.hypot(odo.pose.x - truth.x, odo.pose.y - truth.y))
    wins = sum(e < o for e, o in zip(ekf_err, odo_err, strict=True))
    print(
        f"median final error: EKF {np.median(ekf_err):.3f} m, encoders {np.median(odo_err):.3f} m; {wins}/10"
    )
    assert wins >= 8, (ekf_err, odo_err)


def test_nees_is_consistent_on_a_kinematic_model() -> None:
    """Known Gaussian wheel and gyro noise, as the filter assumes: NEES ~ chi2(3)."""
    cfg = EstimatorConfig()
    dt, steps, runs = SPEC.control_period_s, 100, 50
    rng = np.random.default_rng(7)
    nees = np.zeros((runs, steps))
    for run in range(runs):
        truth = np.array([0.0, 0.0, 0.0, 0.0])
        est = PoseEstimator(SPEC, cfg)
        est.reset(Pose(0.0, 0.0, 0.0), None)
        p0 = est.ekf.P.copy()
        truth[:2] += rng.normal(0.0, cfg.pose_prior_m, 2)
        truth[2] = truth[3] = rng.normal(0.0, cfg.heading_prior_rad)
        for k in range(steps):
            omega = 0.25 * math.sin(0.05 * k + run)
            nominal = (0.15 - omega * dt * B / 2, 0.15 + omega * dt * B / 2)  # wheel travels [m]
            true_u = tuple(
                n + rng.normal(0.0, math.sqrt(wheel_travel_variance(SPEC, n, cfg))) for n in nominal
            )
            truth = motion_model(truth, true_u, B)
            gyro_dtheta = (truth[2] - truth[3]) + rng.normal(0.0, cfg.gyro_sigma_rps * dt)
            est.predict(nominal, dt)
            est.correct(gyro_dtheta, dt)
            e = est.ekf.x[:3] - truth[:3]
            e[2] = angle_residual(np.array([e[2]]), np.zeros(1))[0]
            nees[run, k] = e @ np.linalg.solve(est.covariance, e)
        # the filter starts with the prior the truth was drawn from (theta and theta_prev as one)
        h2 = cfg.heading_prior_rad**2
        assert p0 == pytest.approx(
            np.array(
                [
                    [cfg.pose_prior_m**2, 0, 0, 0],
                    [0, cfg.pose_prior_m**2, 0, 0],
                    [0, 0, h2, h2],
                    [0, 0, h2, h2],
                ]
            )
        )
    lo, hi = chi2.ppf(0.025, 3 * runs) / runs, chi2.ppf(0.975, 3 * runs) / runs
    mean_per_step = nees.mean(axis=0)
    assert lo <= mean_per_step.mean() <= hi
    assert np.mean((mean_per_step >= lo) & (mean_per_step <= hi)) >= 0.9


def test_update_reads_ticks_and_stamp_from_readings() -> None:
    est = PoseEstimator(SPEC)
    zero = Reading(0.0, np.full(15, 2.0), np.zeros(5, bool), np.array([100, 100], dtype=np.int64), 0.0)
    est.reset(Pose(1.0, 1.0, 0.0), zero)
    ticks = round(0.15 / SPEC.meters_per_tick)
    one = Reading(0.5, np.full(15, 2.0), np.zeros(5, bool), np.array([100 + ticks, 100 + ticks]), 0.0)
    pose = est.update(one)
    assert pose.x == pytest.approx(1.15, abs=1e-3) and pose.y == pytest.approx(1.0, abs=1e-6)
    assert est.covariance[0, 0] > 0
