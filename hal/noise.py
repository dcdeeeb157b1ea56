"""Sensor errors of the simulated robot, all off by default, all drawn from one seeded generator."""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import StrEnum


def check_seed(seed: object, what: str) -> int | None:
    """``seed`` as a seed of the sensor errors: ``None`` or an integer >= 0 (not a bool, which
    numpy would take for 0 or 1); a ``ValueError`` naming ``what`` otherwise."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ValueError(f"{what}: expected an integer >= 0, got {seed!r}")
    return seed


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

    @classmethod
    def realistic(cls) -> SensorNoise:
        """Errors of a TRC-class robot with its sensors as commonly fitted.

        - sonar: 1 cm, the Polaroid 6500 ranging module's +-1 % of reading at about 1 m;
        - gyro noise: 0.002 rad/s for the mean rate over a 0.5 s period, a MEMS rate gyro of
          the ADXRS family (0.015 deg/s/sqrt(Hz) noise density, about 4e-4 rad/s over 0.5 s)
          with margin for vibration of a wheeled base;
        - gyro bias: 0.001 rad/s, what stays of a MEMS gyro's turn-on bias after a still-stand
          calibration (the datasheets' bias stability is tens of deg/h, about 1e-4 rad/s);
        - wheel radius: 0.5 %, the order of the wheel diameter errors Borenstein and Feng's
          UMBmark found on uncalibrated differential-drive platforms (0.1-1 %).

        Encoder quantization (2048 ticks per turn) and wheel slip come from the simulation.
        """
        return cls(
            sonar_sigma_m=0.01,
            gyro_sigma_rps=0.002,
            gyro_bias_sigma_rps=0.001,
            wheel_radius_error_sigma=0.005,
        )


class NoiseLevel(StrEnum):
    """Named sensor-noise settings of the simulated robot (``--noise``)."""

    NONE = "none"  # exact sensors, up to the protocol's resolution
    REALISTIC = "realistic"  # ``SensorNoise.realistic()``

    def noise(self) -> SensorNoise:
        return SensorNoise.realistic() if self is NoiseLevel.REALISTIC else SensorNoise()
