"""Sensor errors of the simulated robot, all off by default, all drawn from one seeded generator."""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the simulated sensors' errors.

    Per reading: sonar range noise and gyro noise. Per robot (drawn when the simulator is
    seeded): the gyro's bias and each wheel's radius calibration error, which scales that
    wheel's encoder counts against the nominal radius of the spec.
    """

    sonar_sigma_m: float = 0.0  # sonar range noise [m]
    gyro_sigma_rps: float = 0.0  # gyro white noise per reading [rad/s]
    gyro_bias_sigma_rps: float = 0.0  # spread of the constant gyro bias [rad/s]
    wheel_radius_error_sigma: float = 0.0  # relative wheel radius error [1]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not value >= 0.0:
                raise ValueError(f"SensorNoise.{f.name}: expected >= 0, got {value!r}")

    @property
    def enabled(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self))
