"""Settings of the PyBullet simulation, apart from ``hal.sim`` so that a run's configuration can
hold them without importing PyBullet (the CAN side never does)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

#: The physics rate of the simulation by default [Hz]: the lowest rate whose outcomes, path
#: lengths and contacts agreed with 240 Hz within what sensor-noise seeds vary by (docs/physics.md).
DEFAULT_PHYSICS_HZ = 120.0
#: PyBullet's solver iterations per step by default: the fewest that agreed likewise at 120 Hz.
DEFAULT_SOLVER_ITERATIONS = 20
#: The most physics steps per second and solver iterations per step the simulator takes: 1,000 Hz
#: and 1,000 iterations already cost some 50 and 100 times the default's physics time.
MAX_PHYSICS_HZ = 1000.0
MAX_SOLVER_ITERATIONS = 1000


class PhysicsMode(StrEnum):
    """How the simulator moves the robot (``--physics``)."""

    DYNAMIC = "dynamic"  # PyBullet's physics: wheels as velocity motors, contacts by the solver
    KINEMATIC = "kinematic"  # the pose advanced from the commanded wheel speeds (``hal.sim.kinematic``)


def _not_number(value: object) -> bool:
    return isinstance(value, bool) or not isinstance(value, int | float)


def _as_enum(config: object, name: str, enum: type[StrEnum]) -> None:
    """The field ``name`` of the frozen ``config`` as a member of ``enum`` (a run records it as its
    string); a ``ValueError`` naming the choices otherwise."""
    value = getattr(config, name)
    try:
        object.__setattr__(config, name, enum(value))
    except ValueError:
        raise ValueError(
            f"{type(config).__name__}.{name}: expected one of {', '.join(enum)}, got {value!r}"
        ) from None


class SonarMode(StrEnum):
    """How the simulated sonars hear (``--sonar``)."""

    IDEAL = "ideal"  # the nearest hit of each sonar's rays, whatever the surface's angle
    SPECULAR = "specular"  # smooth surfaces reflect away what meets them at a glancing angle


@dataclass(frozen=True)
class SonarModel:
    """What a sonar hears, beyond the nearest hit of its rays (``hal.sim.sonar``).

    The specular model follows each ray as Kuc and Siegel's physical model of the Polaroid-type
    transducer has a smooth surface answer it: a ray meeting a surface within
    ``critical_angle_deg`` of its normal is echoed back; beyond it the surface reflects the pulse
    away like a mirror, and the sonar hears it only where the reflected ray meets a second
    surface within the critical angle (one bounce: the echo comes back the way it went, from
    the sum of the two legs' lengths, as in the ray-following model of Wilkes, Dudek, Jenkin and
    Milios), or not at all. A corner and the side of a cylinder facing the sonar echo from any
    angle (``edges``: a convex corner diffracts, a concave one returns the pulse off both faces as
    a corner reflector does, a cylinder has a normal towards every direction), where the sonar's
    beam holds them and nothing stands between. A sonar reads its
    nearest echo, the time-out exactly where there is none.

    The critical angle: a smooth plane returns a Polaroid transducer's pulse only where the
    plane's normal lies within the transducer's main lobe, whose first null at 49.4 kHz (a
    piston of 19 mm radius) is 12.7 degrees off its axis (Kuc and Siegel 1987); Leonard and
    Durrant-Whyte (1992) see smooth walls from within about 15 degrees of their normal. Those are
    the beam's: the wall is heard while its normal lies within the beam. The angle here is each
    ray's, and a sonar's rays span its 20 degree beam (5 degrees apart with five), so the default,
    5 degrees per ray, hears a smooth wall until the sonar's axis is 15 degrees off its normal,
    from the ray nearest the normal (a range within 1 % of the perpendicular distance).
    """

    mode: SonarMode = SonarMode.IDEAL
    critical_angle_deg: float = 5.0  # beyond it a smooth surface sends a ray away [deg] (per ray)
    bounce: bool = True  # follow a ray sent away once, to a second surface that echoes it
    edges: bool = True  # corners (convex and concave) and cylinders echo from any angle

    def __post_init__(self) -> None:
        _as_enum(self, "mode", SonarMode)
        angle = self.critical_angle_deg
        if _not_number(angle) or not (math.isfinite(angle) and 0 <= angle <= 90):
            raise ValueError(
                f"SonarModel.critical_angle_deg: expected a number from 0 to 90 [deg], got {angle!r}"
            )
        for name in ("bounce", "edges"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"SonarModel.{name}: expected true or false, got {getattr(self, name)!r}")

    @property
    def ideal(self) -> bool:
        return self.mode is SonarMode.IDEAL


#: The settings that only the dynamic mode has (the solver's), and only the kinematic mode has.
DYNAMIC_FIELDS = ("physics_hz", "solver_iterations", "cone_friction", "motor_force_nm")
KINEMATIC_FIELDS = (
    "speed_lag_s",
    "speed_gain",
    "turn_lag_s",
    "turn_gain",
    "wheel_lag_s",
    "wheel_slip",
    "collision_step_m",
)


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

    mode: PhysicsMode = PhysicsMode.DYNAMIC  # how the robot is moved
    physics_hz: float = DEFAULT_PHYSICS_HZ  # physics steps per second [Hz]
    solver_iterations: int = DEFAULT_SOLVER_ITERATIONS  # PyBullet's numSolverIterations per step [1]
    cone_friction: bool = True  # PyBullet's friction cone (else its cheaper pyramid approximation)
    rays_per_sonar: int = 5  # rays in each sonar's horizontal fan over +-cone half angle
    motor_force_nm: float = 20.0  # wheel motor torque limit [N m]
    contact_margin_m: float = 0.002  # a contact point closer than this counts as touching [m]
    # the kinematic mode's model of the wheel motors, fitted to the dynamic mode at 120 Hz / 20
    # iterations (experiments/wheel_response.py, docs/physics.md): the body's speed and turn rate
    # follow the command's times a gain, each with a first-order lag (where the speed changes, a
    # start from a stand or a stop, the turn rate lags as the speed does), and the wheels' rates
    # follow those that drive the body so, with a lag of their own (they spin up faster than the
    # body: they slip)
    speed_lag_s: float = 0.0277  # time constant of the forward speed's response, tau_v [s]
    speed_gain: float = 1.0066  # forward speed reached per commanded, g_v [1]
    turn_lag_s: float = 0.0043  # time constant of the turn rate's response at a steady speed, tau_omega [s]
    turn_gain: float = 1.0008  # turn rate reached per commanded, g_omega [1]
    wheel_lag_s: float = 0.0026  # time constant of the wheels' rates' response, tau_w [s]
    wheel_slip: float = 1.0020  # the wheels' turns per those that would drive the body so, s_w [1]
    collision_step_m: float = 0.02  # the most any point of the robot moves between contact checks [m]
    sonar: SonarModel = SonarModel()  # what the sonars hear: ideal by default
    gui: bool = False  # open PyBullet's GUI instead of DIRECT
    realtime: bool = False  # pace the GUI at wall-clock speed

    def __post_init__(self) -> None:
        if isinstance(self.sonar, dict):  # as a run records it
            try:
                object.__setattr__(self, "sonar", SonarModel(**self.sonar))
            except TypeError as exc:
                raise ValueError(f"SimConfig.sonar: {exc}") from None
        if not isinstance(self.sonar, SonarModel):
            raise ValueError(f"SimConfig.sonar: expected a SonarModel, got {self.sonar!r}")
        _as_enum(self, "mode", PhysicsMode)
        hz = self.physics_hz
        if _not_number(hz) or not (math.isfinite(hz) and 0 < hz <= MAX_PHYSICS_HZ):
            raise ValueError(
                "SimConfig.physics_hz: expected a finite number > 0 and <= "
                f"{MAX_PHYSICS_HZ:g} [Hz], got {hz!r}"
            )
        if not isinstance(self.cone_friction, bool):
            raise ValueError(f"SimConfig.cone_friction: expected true or false, got {self.cone_friction!r}")
        iters = self.solver_iterations
        if isinstance(iters, bool) or not isinstance(iters, int) or not 1 <= iters <= MAX_SOLVER_ITERATIONS:
            raise ValueError(
                f"SimConfig.solver_iterations: expected an integer from 1 to {MAX_SOLVER_ITERATIONS}, "
                f"got {iters!r}"
            )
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
        for name, low, unit in (
            ("speed_lag_s", 0.0, "s"),
            ("speed_gain", 0.0, "1"),
            ("turn_lag_s", 0.0, "s"),
            ("turn_gain", 0.0, "1"),
            ("wheel_lag_s", 0.0, "s"),
            ("wheel_slip", 0.0, "1"),
        ):
            value = getattr(self, name)
            if _not_number(value) or not (math.isfinite(value) and value >= low):
                raise ValueError(
                    f"SimConfig.{name}: expected a finite number >= {low:g} [{unit}], got {value!r}"
                )
        step = self.collision_step_m
        if _not_number(step) or not (math.isfinite(step) and step > 0):
            raise ValueError(f"SimConfig.collision_step_m: expected a finite number > 0 [m], got {step!r}")

    @property
    def kinematic(self) -> bool:
        return self.mode is PhysicsMode.KINEMATIC

    def physics(self) -> dict[str, Any]:
        """The settings that shape what the simulated robot senses (not the GUI's), as a run
        records them: the mode and the settings of that mode (``SimConfig(**physics())`` is this
        configuration again)."""
        out: dict[str, Any] = {"mode": str(self.mode)}
        mine = KINEMATIC_FIELDS if self.kinematic else DYNAMIC_FIELDS
        for name in (*mine, "rays_per_sonar", "contact_margin_m"):
            value = getattr(self, name)
            out[name] = float(value) if name == "physics_hz" else value
        if not self.sonar.ideal:  # an ideal sonar is what a run recorded before the model existed
            out["sonar"] = {**dataclasses.asdict(self.sonar), "mode": str(self.sonar.mode)}
        return out

    def describe(self) -> str:
        """The physics in a few words, for titles and notes: ``kinematic``, ``120 Hz / 20 iterations``,
        with the sonar model where it is not ideal (``kinematic, specular sonar``)."""
        text = (
            "kinematic" if self.kinematic else f"{self.physics_hz:g} Hz / {self.solver_iterations} iterations"
        )
        return text if self.sonar.ideal else f"{text}, {self.sonar.mode} sonar"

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
