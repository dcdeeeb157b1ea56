"""The simulated TRC robot: the robot interface over a PyBullet world, moved in one of two modes.

Sonars are ``rayTestBatch`` fans cast in the robot's base frame; bumpers and collisions are
contact points with the obstacles and walls; encoders are the wheels' angles quantized to ticks;
the gyro is the base's mean yaw rate over the period. What moves the robot is the mode
(``SimConfig.mode``): PyBullet's physics (``hal.sim.dynamic``) or the commanded wheel speeds
(``hal.sim.kinematic``); the sensing is the same in both. Each simulator owns its physics
client, so several can live in one process. Encoder counts stay cumulative across resets, as on
a real robot that is carried home.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.noise import SensorNoise
from hal.robot import Robot
from hal.sim.dynamic import DynamicMotion
from hal.sim.kinematic import KinematicMotion
from hal.sim.scene import RAY_START_OFFSET_M, build_scene, captured_output, sonar_rays
from hal.sim.sonar import SonarTrace, SpecularSonar
from hal.simconfig import PhysicsMode, SimConfig, SonarMode, SonarModel
from hal.spec import RobotSpec, quantize
from hal.types import Command, Pose, Reading, wrap_angle
from hal.world import ROBOT_CLEARANCE_M, World, load_world


class Motion(Protocol):
    """What moves the simulated robot: ``DynamicMotion`` or ``KinematicMotion``."""

    floor: bool  # whether the scene needs a floor
    period_s: float  # the time a control period moves the robot for [s]
    reach_m: float  # a bound of any point of the robot's distance from its origin, from its build [m]

    def configure(self) -> None: ...  # the client's settings, after it is reset
    def forget(self) -> None: ...  # before the client is reset
    def placed(self, pose: Pose) -> None: ...  # after a fresh build at pose
    def relocate(self, pose: Pose) -> bool: ...  # to pose without a build, where it can
    def drive(self, command: Command) -> None: ...
    def period(self) -> npt.NDArray[np.bool_] | None: ...  # one control period; bumpers latched in it
    def touches(self) -> list[Any]: ...  # contact points with obstacles within the margin
    def wheel_angles(self) -> npt.NDArray[np.float64]: ...  # [rad]
    def pose(self) -> Pose: ...


MOTIONS: dict[PhysicsMode, type[DynamicMotion] | type[KinematicMotion]] = {
    PhysicsMode.DYNAMIC: DynamicMotion,
    PhysicsMode.KINEMATIC: KinematicMotion,
}


class SimRobot(Robot):
    """The TRC robot in PyBullet.

    Args:
        world: a ``World`` or the path of a world file.
        spec: the robot; default ``RobotSpec.from_urdf()``.
        config: simulation settings, the mode among them.
        noise: sensor errors; default none.
        seed: seeds the noise generator (``numpy.random.Generator``).
        motion: the class that moves the robot; default the mode's (``MOTIONS``): another for
            instruments of experiments, as ``experiments/physics_rate.py``'s contact probes.
    """

    def __init__(
        self,
        world: World | str | Path,
        spec: RobotSpec | None = None,
        config: SimConfig | None = None,
        noise: SensorNoise | None = None,
        seed: int | None = None,
        motion: Callable[[SimRobot], Motion] | None = None,
    ) -> None:
        super().__init__(spec or RobotSpec.from_urdf())
        self.world = world if isinstance(world, World) else load_world(world)
        self.config = config or SimConfig()
        self.noise = noise or SensorNoise()
        self.motion: Motion = (motion or MOTIONS[self.config.mode])(self)
        self.ray_from, self.ray_to = sonar_rays(self.spec, self.config.rays_per_sonar)
        margin = self.config.contact_margin_m
        self._panels = [  # each bumper's panel grown by the contact margin: lows, highs [m]
            tuple(float(c - s / 2 - margin) for c, s in zip(b.center, b.size, strict=True))
            + tuple(float(c + s / 2 + margin) for c, s in zip(b.center, b.size, strict=True))
            for b in self.spec.bumpers
        ]
        self.ray_length = float(np.linalg.norm(self.ray_to[0] - self.ray_from[0]))
        self._rng = np.random.default_rng(seed)
        self._draw_calibration()
        with captured_output(fds=(1,)):  # dropped: the GUI's OpenGL report
            self.client = p.connect(p.GUI if self.config.gui else p.DIRECT)
        if self.client < 0:
            raise RuntimeError("SimRobot: cannot connect to PyBullet")
        self._time = 0.0
        self._tick_offset = np.zeros(2, dtype=np.int64)
        self._last_ticks = np.zeros(2, dtype=np.int64)
        self.physics_seconds = 0.0  # wall time spent moving the robot, for profiles [s]
        self._touching = False
        self._pressed_in_period: npt.NDArray[np.bool_] | None = None  # bumpers pressed in the period
        self._build(self.world.home)

    @property
    def substeps(self) -> int:
        """Physics steps per control period (the dynamic mode's; 0 in the kinematic mode)."""
        return self.motion.substeps if isinstance(self.motion, DynamicMotion) else 0

    # -- scene ------------------------------------------------------------------------------------
    def _build(self, pose: Pose) -> None:
        c = self.client
        self.motion.forget()
        p.resetSimulation(physicsClientId=c)
        self.motion.configure()
        if self.config.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        scene = build_scene(
            c, self.world, self.spec, self.config, pose, floor=self.motion.floor or self.config.gui
        )
        self.plane_id = scene.plane_id
        self.obstacle_ids = scene.obstacle_ids
        self.obstacle_set = frozenset(self.obstacle_ids)
        self.body_id = scene.body_id
        self.com_offset = scene.com_offset
        self.wheel_joints = scene.wheel_joints
        # PyBullet's base frame is the base's centre of mass: cast rays from there.
        self.ray_from_com = self.ray_from - self.com_offset
        self.ray_to_com = self.ray_to - self.com_offset
        self._com = tuple(float(v) for v in self.com_offset)
        self._specular = None if self.config.sonar.ideal else SpecularSonar(self, self.config.sonar)
        self.motion.placed(pose)
        self._yaw = self.true_pose().theta  # the gyro's reference for the next period

    def _relocate(self, pose: Pose) -> None:
        """The scene as a fresh build at ``pose`` leaves it (the motion's relocation where it can,
        else a build)."""
        if not self.motion.relocate(pose):
            self._build(pose)
            return
        self._yaw = self.true_pose().theta

    def _draw_calibration(self) -> None:
        """Per-robot constants of the sensor errors, drawn when the generator is (re)seeded."""
        n = self.noise
        self._gyro_bias = (
            float(self._rng.normal(0.0, n.gyro_bias_sigma_rps)) if n.gyro_bias_sigma_rps else 0.0
        )
        if n.wheel_radius_error_sigma:
            self._tick_scale = 1.0 + self._rng.normal(0.0, n.wheel_radius_error_sigma, size=2)
        else:
            self._tick_scale = np.ones(2)

    # -- backend hooks ------------------------------------------------------------------------------
    def _reset(self, pose: Pose, seed: int | None) -> Reading:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._draw_calibration()
        self._tick_offset = self._last_ticks.copy()
        self._relocate(pose)
        return self._sense()

    def _write(self, command: Command) -> None:
        self.motion.drive(command)

    def _read(self, timeout: float | None) -> Reading:
        start = time.perf_counter()
        self._pressed_in_period = self.motion.period()
        self.physics_seconds += time.perf_counter() - start
        period = self.motion.period_s
        self._time += period
        if self.config.gui and self.config.realtime:
            time.sleep(max(0.0, self.spec.control_period_s - (time.perf_counter() - start)))
        return self._sense(period)

    def near_obstacles(self) -> list[int]:
        """The obstacles and walls the robot may touch within the next period: those less than its
        clearance (the farther of the TRC's and its collision shapes' reach) and a period at its
        top speed from it (the truth's distance, which only the simulator has)."""
        pose = self.true_pose()
        radius = max(ROBOT_CLEARANCE_M, self.motion.reach_m)
        reach = radius + self.spec.max_speed_mps * self.spec.control_period_s + 0.05
        x, y = pose.x, pose.y
        ax, ay = self.world.arena
        walls = (y, ay - y, x, ax - x)  # the order build_walls builds them in
        out = [k for k, d in zip(self.obstacle_ids[:4], walls, strict=True) if d < reach]
        out += [
            k
            for k, o in zip(self.obstacle_ids[4:], self.world.obstacles, strict=True)
            if o.distance(x, y) < reach
        ]
        return out

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            p.disconnect(physicsClientId=self.client)

    # -- sensing ----------------------------------------------------------------------------------
    def cast_rays(self) -> list[Any]:
        """One ``rayTestBatch`` of all sonar rays, in the base frame."""
        return p.rayTestBatch(  # type: ignore[no-any-return]
            self.ray_from_com,
            self.ray_to_com,
            parentObjectUniqueId=self.body_id,
            parentLinkIndex=-1,
            physicsClientId=self.client,
        )

    def sonar_ray_ranges(self) -> npt.NDArray[np.float64]:
        """(n_sonars, rays_per_sonar) ranges [m] of every ray, the time-out range for no hit."""
        # PyBullet's hit fraction of a ray that hits nothing is 1: the time-out range
        frac = np.array([h[2] for h in self.cast_rays()])
        r = frac * self.ray_length + RAY_START_OFFSET_M
        return r.reshape(self.spec.n_sonars, self.config.rays_per_sonar)

    def contacts(self) -> tuple[npt.NDArray[np.bool_], bool]:
        """Pressed bumpers, and whether any part of the robot touches an obstacle or wall.

        A bumper is pressed when a contact point on the robot lies on its panel (the panel's
        box from the URDF, grown by the contact margin).
        """
        touches = self.motion.touches()
        return self.classify(touches), bool(touches)

    def classify(self, touches: list[Any]) -> npt.NDArray[np.bool_]:
        """The bumpers pressed by the contact points ``touches`` (PyBullet's, with obstacles): those
        whose panel (grown by the contact margin) holds a point on the base, in the base frame.
        Plain arithmetic on the few points, as the physics calls it after every step of contact."""
        pressed = [False] * len(self._panels)
        points = [cp[5] for cp in touches if cp[3] == -1]  # on the base (wheels are links 0, 1)
        if points and pressed:
            pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self.client)
            m = p.getMatrixFromQuaternion(orn)  # row-major: local = (point - pos) R + the COM offset
            ox, oy, oz = self._com
            for px, py, pz in points:
                dx, dy, dz = px - pos[0], py - pos[1], pz - pos[2]
                lx = dx * m[0] + dy * m[3] + dz * m[6] + ox
                ly = dx * m[1] + dy * m[4] + dz * m[7] + oy
                lz = dx * m[2] + dy * m[5] + dz * m[8] + oz
                for j, (x0, y0, z0, x1, y1, z1) in enumerate(self._panels):
                    if x0 <= lx <= x1 and y0 <= ly <= y1 and z0 <= lz <= z1:
                        pressed[j] = True
        return np.array(pressed, dtype=bool)

    def sonar_trace(self, model: SonarModel | None = None) -> SonarTrace:
        """Every ray of a reading where the robot stands, as the specular sonar ``model`` (default
        the robot's own, or the specular model of ``SonarModel``'s defaults) hears it: for
        pictures and tests."""
        if model is None:
            model = self.config.sonar if not self.config.sonar.ideal else SonarModel(mode=SonarMode.SPECULAR)
        if self._specular is not None and model == self._specular.model:
            return self._specular.trace()
        return SpecularSonar(self, model).trace()

    def sonar_ranges(self) -> npt.NDArray[np.float64]:
        """Each sonar's range [m] before noise and quantization: the nearest hit of its rays (the
        ideal sonar), or its nearest echo (``SonarModel``'s specular sonar); the time-out where
        none."""
        if self._specular is not None:
            return self._specular.ranges()
        return self.sonar_ray_ranges().min(axis=1)

    def _sense(self, elapsed: float = 0.0) -> Reading:
        spec, n = self.spec, self.noise
        ranges = self.sonar_ranges()
        if n.sonar_sigma_m:  # an echo's range is noisy; no echo is the time-out, exactly
            noisy = ranges + self._rng.normal(0.0, n.sonar_sigma_m, size=ranges.shape)
            ranges = np.where(ranges >= spec.sonar_max_range_m, spec.sonar_max_range_m, noisy)
        q = spec.sonar_resolution_m
        ranges = np.clip(np.round(ranges / q) * q, 0.0, spec.sonar_max_range_m)
        bumpers, self._touching = self.contacts()
        if self._pressed_in_period is not None:
            bumpers = bumpers | self._pressed_in_period
            self._pressed_in_period = None
        angles = self.motion.wheel_angles()
        ticks = np.floor(angles * self._tick_scale * (spec.ticks_per_rev / (2 * math.pi))).astype(np.int64)
        self._last_ticks = ticks + self._tick_offset
        # The controller integrates its gyro over the period: the reading is the mean yaw rate.
        yaw = self.true_pose().theta
        gyro = wrap_angle(yaw - self._yaw) / elapsed if elapsed > 0 else 0.0
        self._yaw = yaw
        gyro += self._gyro_bias
        if n.gyro_sigma_rps:
            gyro += float(self._rng.normal(0.0, n.gyro_sigma_rps))
        gq = spec.gyro_resolution_rps
        return Reading(
            stamp=round(self._time, 9),
            sonar_ranges=ranges,
            bumpers=bumpers,
            encoder_ticks=self._last_ticks.copy(),
            gyro_z=quantize(gyro, gq),
        )

    # -- evaluation only ----------------------------------------------------------------------------
    def true_pose(self) -> Pose:
        return self.motion.pose()

    @property
    def touching(self) -> bool:
        """Whether any part of the robot touched an obstacle at the last reading (truth)."""
        return self._touching

    def true_contact(self) -> bool:
        return self._touching
