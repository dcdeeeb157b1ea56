"""Settings of the PyBullet simulation, apart from ``hal.sim`` so that a run's configuration can
hold them without importing PyBullet (the CAN side never does)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: The physics rate of the simulation by default [Hz]: the lowest rate whose outcomes, path
#: lengths and contacts agreed with 240 Hz within what sensor-noise seeds vary by (docs/physics.md).
DEFAULT_PHYSICS_HZ = 120.0
#: PyBullet's solver iterations per step by default: the fewest that agreed likewise at 120 Hz.
DEFAULT_SOLVER_ITERATIONS = 20


@dataclass(frozen=True)
class SimConfig:
    """Settings of the simulation (the robot's own figures are in ``RobotSpec``).

    ``physics_hz``, ``solver_iterations`` and ``cone_friction`` are the solver's figures, chosen
    by measurement (``experiments/physics_rate.py``, ``docs/physics.md``): at 120 Hz with 20
    iterations the bias alone and the learner do on the generated worlds what they do at 240 Hz
    with PyBullet's 50, within what sensor-noise seeds vary by, no bumper press missed, in about
    0.45 of the physics time. 240 Hz and 50 iterations remain settings (``--physics-hz 240
    --solver-iterations 50``).
    """

    physics_hz: float = DEFAULT_PHYSICS_HZ  # physics steps per second [Hz]
    solver_iterations: int = DEFAULT_SOLVER_ITERATIONS  # PyBullet's numSolverIterations per step [1]
    cone_friction: bool = True  # PyBullet's friction cone (else its cheaper pyramid approximation)
    rays_per_sonar: int = 5  # rays in each sonar's horizontal fan over +-cone half angle
    motor_force_nm: float = 20.0  # wheel motor torque limit [N m]
    contact_margin_m: float = 0.002  # a contact point closer than this counts as touching [m]
    gui: bool = False  # open PyBullet's GUI instead of DIRECT
    realtime: bool = False  # pace the GUI at wall-clock speed

    def __post_init__(self) -> None:
        hz = self.physics_hz
        if isinstance(hz, bool) or not isinstance(hz, int | float) or not (math.isfinite(hz) and hz > 0):
            raise ValueError(f"SimConfig.physics_hz: expected a finite number > 0 [Hz], got {hz!r}")
        if not isinstance(self.cone_friction, bool):
            raise ValueError(f"SimConfig.cone_friction: expected true or false, got {self.cone_friction!r}")
        iters = self.solver_iterations
        if isinstance(iters, bool) or not isinstance(iters, int) or iters < 1:
            raise ValueError(f"SimConfig.solver_iterations: expected an integer >= 1, got {iters!r}")
        if (
            isinstance(self.rays_per_sonar, bool)
            or not isinstance(self.rays_per_sonar, int)
            or (self.rays_per_sonar < 1)
        ):
            raise ValueError(
                f"SimConfig.rays_per_sonar: expected an integer >= 1, got {self.rays_per_sonar!r}"
            )
        if not (math.isfinite(self.motor_force_nm) and self.motor_force_nm > 0):
            raise ValueError(f"SimConfig.motor_force_nm: expected > 0 [N m], got {self.motor_force_nm!r}")
        if not (math.isfinite(self.contact_margin_m) and self.contact_margin_m >= 0):
            raise ValueError(f"SimConfig.contact_margin_m: expected >= 0 [m], got {self.contact_margin_m!r}")

    def physics(self) -> dict[str, Any]:
        """The settings that shape what the simulated robot senses (not the GUI's), as a run
        records them."""
        return {
            "physics_hz": float(self.physics_hz),
            "solver_iterations": self.solver_iterations,
            "cone_friction": self.cone_friction,
            "rays_per_sonar": self.rays_per_sonar,
            "motor_force_nm": self.motor_force_nm,
            "contact_margin_m": self.contact_margin_m,
        }

    def substeps(self, control_period_s: float) -> int:
        """Physics steps per control period; a ``ValueError`` unless the period is a whole
        number of them."""
        n = control_period_s * self.physics_hz
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ValueError(
                f"SimConfig.physics_hz: the control period {control_period_s} s is not a whole number "
                f"of physics steps at {self.physics_hz} Hz"
            )
        return int(round(n))
