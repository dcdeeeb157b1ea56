"""Kalman-filtered dead reckoning: wheel encoders and gyro fused into a pose estimate.

An extended Kalman filter (filterpy's ``ExtendedKalmanFilter``) over the state

    s = (x [m], y [m], theta [rad], theta_prev [rad])

with theta_prev the heading one control period earlier.

Prediction, with the wheel travels u = (d_l, d_r) [m] of the period as the control input
(the differential-drive model of ``trc.method.odometry``), d = (d_l + d_r) / 2, dtheta = (d_r - d_l) / B,
m = theta + dtheta / 2:

    x' = x + d cos m,  y' = y + d sin m,  theta' = theta + dtheta,  theta_prev' = theta

    F = df/ds = [[1, 0, -d sin m, 0],        V = df/du = [[c/2 + d s / 2B,  c/2 - d s / 2B],
                 [0, 1,  d cos m, 0],                     [s/2 - d c / 2B,  s/2 + d c / 2B],
                 [0, 0,  1,       0],                     [-1/B,            1/B          ],
                 [0, 0,  1,       0]]                     [0,               0            ]]

(c = cos m, s = sin m) and the process noise Q = V M V^T, where M is diagonal with each wheel's
travel variance: the encoder quantization (two floors of a tick q: q^2 / 6) plus slip
proportional to the travel, (k_slip d_w)^2.

Update, with the gyro's mean yaw rate over the period g [rad/s] as the heading change it
measures, z = g dt [rad]:

    h(s) = wrap(theta - theta_prev),  H = [0, 0, 1, -1],  R = (sigma_g dt)^2

and the residual z - h(s) taken through ``wrap_angle`` (filterpy's ``residual`` hook), so a
heading change across +-pi is measured right. The heading in the state is wrapped after each
step. Wheel radius and base and the encoder resolution come from the ``RobotSpec``.

The gyro's bias is not a state: a constant-bias state soaks up the steady disagreement that a
wheel radius error makes between encoders and gyro (the two look alike), after which the
filter follows the drifting encoders; sigma_g covers what bias the gyro's calibration leaves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from filterpy.kalman import ExtendedKalmanFilter

from hal import Pose, Reading, RobotSpec, wrap_angle
from trc.method import odometry

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class EstimatorConfig:
    """Noise the filter assumes (standard deviations)."""

    slip_ratio: float = 0.01  # k_slip, wheel slip per metre of travel [1]
    gyro_sigma_rps: float = 0.002  # sigma_g, gyro error of one period's mean rate [rad/s]
    pose_prior_m: float = 0.001  # spread of the start position [m]
    heading_prior_rad: float = 0.001  # spread of the start heading [rad]

    def __post_init__(self) -> None:
        for name in ("slip_ratio", "gyro_sigma_rps", "pose_prior_m", "heading_prior_rad"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"EstimatorConfig.{name}: expected >= 0, got {getattr(self, name)!r}")
        if self.gyro_sigma_rps == 0:
            raise ValueError("EstimatorConfig.gyro_sigma_rps: expected > 0, got 0")


# -- the model, as pure functions ---------------------------------------------------------------
def motion_model(s: Array, u: tuple[float, float], wheel_base: float) -> Array:
    """State after wheel travels u = (d_l, d_r) [m]: ``trc.method.odometry``'s model, theta_prev = theta."""
    d_l, d_r = u
    p = odometry.motion_model(Pose(s[0], s[1], s[2]), (d_l + d_r) / 2, (d_r - d_l) / wheel_base)
    return np.array([p.x, p.y, p.theta, s[2]])


def jacobian_f(s: Array, u: tuple[float, float], wheel_base: float) -> Array:
    """F = df/ds (4, 4)."""
    d_l, d_r = u
    d, m = (d_l + d_r) / 2, s[2] + (d_r - d_l) / (2 * wheel_base)
    f = np.eye(4)
    f[0, 2] = -d * math.sin(m)
    f[1, 2] = d * math.cos(m)
    f[3, 2], f[3, 3] = 1.0, 0.0
    return f


def jacobian_u(s: Array, u: tuple[float, float], wheel_base: float) -> Array:
    """V = df/du (4, 2)."""
    d_l, d_r = u
    d, m = (d_l + d_r) / 2, s[2] + (d_r - d_l) / (2 * wheel_base)
    c, sn, k = math.cos(m), math.sin(m), d / (2 * wheel_base)
    return np.array(
        [
            [c / 2 + k * sn, c / 2 - k * sn],
            [sn / 2 - k * c, sn / 2 + k * c],
            [-1 / wheel_base, 1 / wheel_base],
            [0.0, 0.0],
        ]
    )


def gyro_h(s: Array) -> Array:
    """Predicted heading change over the period [rad], (1,)."""
    return np.array([wrap_angle(s[2] - s[3])])


GYRO_H = np.array([[0.0, 0.0, 1.0, -1.0]])


def gyro_jacobian(s: Array) -> Array:
    """H = dh/ds (1, 4)."""
    return GYRO_H


def angle_residual(a: Array, b: Array) -> Array:
    """a - b for angles [rad], wrapped to [-pi, pi)."""
    return np.array([wrap_angle(float(v)) for v in np.subtract(a, b).ravel()]).reshape(np.shape(a))


def wheel_travel_variance(spec: RobotSpec, d_wheel: float, cfg: EstimatorConfig) -> float:
    """Variance [m^2] of one wheel's travel over a period: quantization plus slip."""
    q = spec.meters_per_tick
    return q * q / 6 + (cfg.slip_ratio * d_wheel) ** 2


# -- the filter -----------------------------------------------------------------------------------
class PoseEstimator:
    """EKF dead reckoning fed by readings only; runs the same on every backend.

    ``reset(pose, reading)`` at a known pose, then ``update(reading)`` once per control period.
    The last innovation ``y``, its covariance ``S`` and the Mahalanobis distance stay on
    ``self.ekf`` for inspection.
    """

    def __init__(self, spec: RobotSpec, cfg: EstimatorConfig | None = None) -> None:
        self.spec = spec
        self.cfg = cfg or EstimatorConfig()
        self.ekf = ExtendedKalmanFilter(dim_x=4, dim_z=1)
        self.ekf.R = np.array([[(self.cfg.gyro_sigma_rps * spec.control_period_s) ** 2]])
        self._ticks = np.zeros(2, dtype=np.int64)
        self._stamp = 0.0
        self.reset(Pose(0.0, 0.0, 0.0), None)

    def reset(self, pose: Pose, reading: Reading | None) -> None:
        """Start from a known ``pose``; ``reading`` gives the encoder counts there."""
        c = self.cfg
        theta = wrap_angle(pose.theta)
        self.ekf.x = np.array([pose.x, pose.y, theta, theta])
        p = np.diag([c.pose_prior_m**2, c.pose_prior_m**2, c.heading_prior_rad**2, c.heading_prior_rad**2])
        p[2, 3] = p[3, 2] = c.heading_prior_rad**2
        self.ekf.P = p
        if reading is not None:
            self._ticks = reading.encoder_ticks.copy()
            self._stamp = reading.stamp

    def update(self, reading: Reading) -> Pose:
        """Predict from the encoders, correct with the gyro; the new pose estimate."""
        spec = self.spec
        dt = reading.stamp - self._stamp if reading.stamp > self._stamp else spec.control_period_s
        d_ticks = reading.encoder_ticks - self._ticks
        self._ticks = reading.encoder_ticks.copy()
        self._stamp = reading.stamp
        u = odometry.wheel_travel(spec, d_ticks)
        self.predict(u, dt)
        self.correct(reading.gyro_z * dt, dt)
        return self.pose

    def predict(self, u: tuple[float, float], dt: float) -> None:
        """Prediction step for wheel travels ``u`` [m] over ``dt`` [s]."""
        ekf, b = self.ekf, self.spec.wheel_base_m
        s = ekf.x
        f = jacobian_f(s, u, b)
        v = jacobian_u(s, u, b)
        m = np.diag(
            [
                wheel_travel_variance(self.spec, u[0], self.cfg),
                wheel_travel_variance(self.spec, u[1], self.cfg),
            ]
        )
        q = v @ m @ v.T
        ekf.x = motion_model(s, u, b)
        ekf.P = f @ ekf.P @ f.T + q
        ekf.F, ekf.Q = f, q

    def correct(self, dtheta_gyro: float, dt: float) -> None:
        """Update with the gyro's heading change ``dtheta_gyro`` [rad] over ``dt`` [s]."""
        ekf = self.ekf
        ekf.R = np.array([[(self.cfg.gyro_sigma_rps * dt) ** 2]])
        ekf.update(np.array([dtheta_gyro]), gyro_jacobian, gyro_h, residual=angle_residual)
        ekf.x[2] = wrap_angle(float(ekf.x[2]))
        ekf.x[3] = wrap_angle(float(ekf.x[3]))

    @property
    def pose(self) -> Pose:
        x = self.ekf.x
        return Pose(float(x[0]), float(x[1]), float(x[2]))

    @property
    def covariance(self) -> Array:
        """(3, 3) covariance of (x, y, theta)."""
        return self.ekf.P[:3, :3].copy()  # type: ignore[no-any-return]
