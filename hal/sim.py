"""The PyBullet backend: the TRC robot simulated in a world file's arena.

Wheels are velocity motors of the physics engine, set from the differential-drive kinematics
of the commanded (v, omega); sonars are ``rayTestBatch`` fans cast in the robot's base frame;
bumpers and collisions are contact points; encoders are the wheel joints' angles quantized to
ticks; the gyro is the base's yaw rate. Each simulator owns its physics client, so several can
live in one process.

Each ``reset`` gives the scene as it is in a fresh physics world, so that a trial does not
depend on the solver's warm-started history: the same seed and the same commands give the same
readings whatever ran before (which makes resumed training runs equal uninterrupted ones). A
relocation to a new pose rebuilds the world and lets the robot settle there, then saves that
state; a relocation to the same pose again (every training trial starts at home) restores it,
which costs microseconds where a rebuild costs milliseconds. Encoder counts stay cumulative
across resets, as on a real robot that is carried home.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.noise import SensorNoise
from hal.robot import Robot
from hal.simconfig import SimConfig
from hal.spec import RobotSpec, quantize
from hal.types import Command, Pose, Reading, wrap_angle
from hal.world import ROBOT_CLEARANCE_M, WALL_HEIGHT_M, WALL_THICKNESS_M, World, load_world


@contextlib.contextmanager
def _captured_output(fds: tuple[int, ...] = (1, 2)) -> Iterator[list[str]]:
    """Collect what C code writes to the file descriptors ``fds`` meanwhile.

    PyBullet's loader talks on stdout and stderr, and its GUI prints to stdout on connect.
    """
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    with tempfile.TemporaryFile() as tmp:
        try:
            for fd in fds:
                os.dup2(tmp.fileno(), fd)
            yield lines
        finally:
            for fd, keep in zip(fds, saved, strict=True):
                os.dup2(keep, fd)
                os.close(keep)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


_LOADER_CHATTER = ("processing ", "merge ")


def _report_pybullet_output(lines: list[str]) -> None:
    """Pass on what PyBullet printed, but its notes on merging fixed links, as warnings."""
    for line in lines:
        if line.strip() and not line.strip().startswith(_LOADER_CHATTER):
            warnings.warn(f"PyBullet: {line.strip()}", RuntimeWarning, stacklevel=3)


RAY_START_OFFSET_M = 0.001  # rays start this far outside the sensor face [m]
_SETTLE_S = 0.25  # physics time a relocated robot is left to settle, wheels stopped [s]
_STANDING_RPS = 0.05  # a stopped wheel turning slower than this is held where it stands [rad/s]


def sonar_rays(
    spec: RobotSpec, rays_per_sonar: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Ray start and end points in the base frame, ``(n_sonars * rays_per_sonar, 3)`` each [m].

    Each sonar casts a horizontal fan of ``rays_per_sonar`` rays spread evenly over its beam
    (``spec.sonar_cone_half_angle`` either side of its axis); rays of sonar i are rows
    ``i * rays_per_sonar ... (i + 1) * rays_per_sonar - 1``.
    """
    half = spec.sonar_cone_half_angle
    offsets = np.linspace(-half, half, rays_per_sonar) if rays_per_sonar > 1 else np.zeros(1)
    pos = np.array([(s.x, s.y, s.z) for s in spec.sonars])
    yaw = np.array([s.yaw for s in spec.sonars])[:, None] + offsets[None, :]
    d = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)  # (n, k, 3)
    start = pos[:, None, :] + RAY_START_OFFSET_M * d
    end = start + (spec.sonar_max_range_m - RAY_START_OFFSET_M) * d
    return start.reshape(-1, 3), end.reshape(-1, 3)


def wheel_rates(spec: RobotSpec, command: Command) -> tuple[float, float]:
    """Left and right wheel rates [rad/s] for (v, omega): w = (v -+ omega b / 2) / r."""
    half_b = spec.wheel_base_m / 2
    r = spec.wheel_radius_m
    return (command.speed - command.turn_rate * half_b) / r, (command.speed + command.turn_rate * half_b) / r


class SimRobot(Robot):
    """The TRC robot in PyBullet.

    Args:
        world: a ``World`` or the path of a world file.
        spec: the robot; default ``RobotSpec.from_urdf()``.
        config: simulation settings.
        noise: sensor errors; default none.
        seed: seeds the noise generator (``numpy.random.Generator``).
    """

    def __init__(
        self,
        world: World | str | Path,
        spec: RobotSpec | None = None,
        config: SimConfig | None = None,
        noise: SensorNoise | None = None,
        seed: int | None = None,
    ) -> None:
        super().__init__(spec or RobotSpec.from_urdf())
        self.world = world if isinstance(world, World) else load_world(world)
        self.config = config or SimConfig()
        self.noise = noise or SensorNoise()
        self.substeps = self.config.substeps(self.spec.control_period_s)
        self.dt = 1.0 / self.config.physics_hz
        self._settle_steps = int(round(_SETTLE_S * self.config.physics_hz))
        self.ray_from, self.ray_to = sonar_rays(self.spec, self.config.rays_per_sonar)
        self._bumper_lo = np.array([np.subtract(b.center, np.divide(b.size, 2)) for b in self.spec.bumpers])
        self._bumper_hi = np.array([np.add(b.center, np.divide(b.size, 2)) for b in self.spec.bumpers])
        self._ray_length = float(np.linalg.norm(self.ray_to[0] - self.ray_from[0]))
        self._rng = np.random.default_rng(seed)
        self._draw_calibration()
        with _captured_output(fds=(1,)):  # dropped: the GUI's OpenGL report
            self.client = p.connect(p.GUI if self.config.gui else p.DIRECT)
        if self.client < 0:
            raise RuntimeError("SimRobot: cannot connect to PyBullet")
        self._time = 0.0
        self._tick_offset = np.zeros(2, dtype=np.int64)
        self._last_ticks = np.zeros(2, dtype=np.int64)
        self.physics_seconds = 0.0  # wall time spent stepping the physics, for profiles [s]
        self._touching = False
        self._holding = False  # the wheels are held where they stood (a stop, once they stand)
        self._pressed_in_period: npt.NDArray[np.bool_] | None = None  # bumpers pressed in the period
        self._settled: tuple[Pose, int] | None = None  # the last pose built at, and its saved state
        self._build(self.world.home)

    # -- scene ------------------------------------------------------------------------------------
    def _build(self, pose: Pose) -> None:
        c = self.client
        if self._settled is not None:  # the world it was saved in goes now
            p.removeState(self._settled[1], physicsClientId=c)
            self._settled = None
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(self.dt, physicsClientId=c)
        p.setPhysicsEngineParameter(
            numSolverIterations=self.config.solver_iterations,
            enableConeFriction=int(self.config.cone_friction),
            physicsClientId=c,
        )
        if self.config.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self.plane_id = p.createMultiBody(0, plane, physicsClientId=c)
        p.changeDynamics(self.plane_id, -1, lateralFriction=1.0, physicsClientId=c)
        self.obstacle_ids = self._build_walls() + self._build_obstacles()
        with _captured_output() as output:
            self.body_id = p.loadURDF(
                self.spec.urdf,
                self._base_position(pose),
                p.getQuaternionFromEuler((0.0, 0.0, pose.theta)),
                flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS,
                physicsClientId=c,
            )
        _report_pybullet_output(output)
        # Fixed links are merged into the base (a third of the physics cost), so the bumpers
        # are told apart by where a contact lies on the base, and the base's friction is the
        # casters' zero friction (the body and bumpers slide along what they touch).
        p.changeDynamics(
            self.body_id,
            -1,
            lateralFriction=0.0,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        self._com_offset = np.array(p.getDynamicsInfo(self.body_id, -1, physicsClientId=c)[3])
        names = {}
        for j in range(p.getNumJoints(self.body_id, physicsClientId=c)):
            info = p.getJointInfo(self.body_id, j, physicsClientId=c)
            names[info[12].decode()] = j  # child link name -> link index
        self.wheel_joints = [names["left_wheel"], names["right_wheel"]]
        # PyBullet's base frame is the base's centre of mass: cast rays from there.
        self._ray_from_com = self.ray_from - self._com_offset
        self._ray_to_com = self.ray_to - self._com_offset
        self._obstacle_set = frozenset(self.obstacle_ids)
        self._holding = False
        self._apply_wheels(Command(0.0, 0.0))
        # the scene as built, before the solver has warm-start impulses of its own (a saved state
        # does not hold them all): a relocation here again restores it and settles afresh
        self._settled = (pose, p.saveState(physicsClientId=c))
        self._settle()

    def _settle(self) -> None:
        """Let the robot come to rest on its wheels, wheels stopped."""
        c = self.client
        for _ in range(self._settle_steps):
            p.stepSimulation(physicsClientId=c)
        self._yaw = self.true_pose().theta  # the gyro's reference for the next period

    def _relocate(self, pose: Pose) -> None:
        """The scene as a fresh build at ``pose`` leaves it: where the last build was at
        ``pose``, the state saved right after it was built restored (PyBullet's ``restoreState``)
        and the robot settled again, bit for bit what a build gives, as a test checks; else built."""
        if self._settled is None or self._settled[0] != pose:
            self._build(pose)
            return
        p.restoreState(stateId=self._settled[1], physicsClientId=self.client)
        self._holding = False
        self._apply_wheels(Command(0.0, 0.0))  # motor targets are not part of a saved state
        self._settle()

    def _base_position(self, pose: Pose) -> tuple[float, float, float]:
        return (pose.x, pose.y, self.spec.base_height_m + 0.001)

    def _build_walls(self) -> list[int]:
        ax, ay = self.world.arena
        t, h = WALL_THICKNESS_M, WALL_HEIGHT_M
        walls = [  # centre, half extents
            ((ax / 2, -t / 2), (ax / 2 + t, t / 2)),
            ((ax / 2, ay + t / 2), (ax / 2 + t, t / 2)),
            ((-t / 2, ay / 2), (t / 2, ay / 2 + t)),
            ((ax + t / 2, ay / 2), (t / 2, ay / 2 + t)),
        ]
        ids = []
        for (x, y), (hx, hy) in walls:
            ids.append(self._static_box((x, y), (hx, hy, h / 2), 0.0, (0.6, 0.6, 0.6, 1)))
        return ids

    def _build_obstacles(self) -> list[int]:
        ids = []
        c = self.client
        for o in self.world.obstacles:
            if o.shape == "box":
                ids.append(
                    self._static_box(
                        o.center, (o.size[0] / 2, o.size[1] / 2, o.height / 2), o.yaw, (0.4, 0.45, 0.6, 1)
                    )
                )
            else:
                col = p.createCollisionShape(
                    p.GEOM_CYLINDER, radius=o.radius, height=o.height, physicsClientId=c
                )
                vis = -1
                if self.config.gui:
                    vis = p.createVisualShape(
                        p.GEOM_CYLINDER,
                        radius=o.radius,
                        length=o.height,
                        rgbaColor=(0.4, 0.45, 0.6, 1),
                        physicsClientId=c,
                    )
                ids.append(
                    p.createMultiBody(
                        0, col, vis, (o.center[0], o.center[1], o.height / 2), physicsClientId=c
                    )
                )
        return ids

    def _static_box(
        self, xy: tuple[float, float], half: tuple[float, float, float], yaw: float, rgba: tuple[float, ...]
    ) -> int:
        c = self.client
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = -1
        if self.config.gui:
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        return int(
            p.createMultiBody(
                0, col, vis, (xy[0], xy[1], half[2]), p.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=c
            )
        )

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
        self._apply_wheels(command)

    def _apply_wheels(self, command: Command) -> None:
        """Wheel rates for ``command``. A stop brakes the wheels (a velocity target of 0) and,
        once they stand, holds them where they are, as a motor controller holds a stopped wheel:
        with the velocity target alone the solver lets a robot at rest creep by a few encoder
        ticks a period at few iterations (``_hold_if_standing``)."""
        c = self.client
        if command.speed == 0.0 and command.turn_rate == 0.0 and self._hold_if_standing():
            return  # held where they stood: a stop written again keeps the hold
        self._holding = False
        left, right = wheel_rates(self.spec, command)
        p.setJointMotorControlArray(
            self.body_id,
            self.wheel_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=(left, right),
            forces=(self.config.motor_force_nm,) * 2,
            physicsClientId=c,
        )

    def _hold_if_standing(self) -> bool:
        """Hold the wheels at their angles if they stand (below ``_STANDING_RPS``); whether so."""
        if self._holding:
            return True
        c = self.client
        states = p.getJointStates(self.body_id, self.wheel_joints, physicsClientId=c)
        if max(abs(s[1]) for s in states) > _STANDING_RPS:
            return False
        p.setJointMotorControlArray(
            self.body_id,
            self.wheel_joints,
            p.POSITION_CONTROL,
            targetPositions=[s[0] for s in states],
            forces=(self.config.motor_force_nm,) * 2,
            physicsClientId=c,
        )
        self._holding = True
        return True

    def _read(self, timeout: float | None) -> Reading:
        if self.command.speed == 0.0 and self.command.turn_rate == 0.0:
            self._hold_if_standing()
        start = time.perf_counter()
        self._step_physics()
        self.physics_seconds += time.perf_counter() - start
        self._time += self.substeps * self.dt
        if self.config.gui and self.config.realtime:
            time.sleep(max(0.0, self.spec.control_period_s - (time.perf_counter() - start)))
        return self._sense(self.substeps * self.dt)

    def _step_physics(self) -> None:
        """The physics steps of one control period; where the robot may touch something in it
        (``_may_touch``), the bumpers are read after every step, and a press at any of them is
        kept for the period's reading, as a controller that samples its bumpers fast latches them
        (a press that comes and goes within a period is not lost)."""
        c, body, margin = self.client, self.body_id, self.config.contact_margin_m
        near = self._near_obstacles()
        pressed = None
        for _ in range(self.substeps):
            p.stepSimulation(physicsClientId=c)
            for k in near:
                touches = [
                    cp for cp in p.getContactPoints(bodyA=body, bodyB=k, physicsClientId=c) if cp[8] <= margin
                ]
                if touches:
                    bumpers = self._classify(touches)
                    pressed = bumpers if pressed is None else pressed | bumpers
        self._pressed_in_period = pressed

    def _near_obstacles(self) -> list[int]:
        """The obstacles and walls the robot may touch within the next period: those less than its
        clearance and a period at its top speed from it (the truth's distance, which only the
        simulator has)."""
        pose = self.true_pose()
        reach = ROBOT_CLEARANCE_M + self.spec.max_speed_mps * self.spec.control_period_s + 0.05
        x, y = pose.x, pose.y
        ax, ay = self.world.arena
        walls = (y, ay - y, x, ax - x)  # the order _build_walls builds them in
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
            self._ray_from_com,
            self._ray_to_com,
            parentObjectUniqueId=self.body_id,
            parentLinkIndex=-1,
            physicsClientId=self.client,
        )

    def sonar_ray_ranges(self) -> npt.NDArray[np.float64]:
        """(n_sonars, rays_per_sonar) ranges [m] of every ray, the time-out range for no hit."""
        hits = self.cast_rays()
        frac = np.fromiter((h[2] if h[0] >= 0 else 1.0 for h in hits), dtype=np.float64, count=len(hits))
        r = frac * self._ray_length + RAY_START_OFFSET_M
        return r.reshape(self.spec.n_sonars, self.config.rays_per_sonar)

    def contacts(self) -> tuple[npt.NDArray[np.bool_], bool]:
        """Pressed bumpers, and whether any part of the robot touches an obstacle or wall.

        A bumper is pressed when a contact point on the robot lies on its panel (the panel's
        box from the URDF, grown by the contact margin).
        """
        margin = self.config.contact_margin_m
        touches = [
            cp
            for cp in p.getContactPoints(bodyA=self.body_id, physicsClientId=self.client)
            if cp[2] in self._obstacle_set and cp[8] <= margin
        ]
        return self._classify(touches), bool(touches)

    def _classify(self, touches: list[Any]) -> npt.NDArray[np.bool_]:
        """The bumpers pressed by the contact points ``touches`` (PyBullet's, with obstacles)."""
        bumpers = np.zeros(len(self.spec.bumpers), dtype=bool)
        margin = self.config.contact_margin_m
        points = [cp[5] for cp in touches if cp[3] == -1]  # on the base (wheels are links 0, 1)
        if points and len(bumpers):
            pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self.client)
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            local = (np.array(points) - np.array(pos)) @ rot + self._com_offset  # (k, 3) base frame
            inside = (
                (local[:, None, :] >= self._bumper_lo - margin)
                & (local[:, None, :] <= self._bumper_hi + margin)
            ).all(axis=2)
            bumpers = inside.any(axis=0)
        return bumpers

    def _sense(self, elapsed: float = 0.0) -> Reading:
        spec, n = self.spec, self.noise
        ranges = self.sonar_ray_ranges().min(axis=1)
        if n.sonar_sigma_m:
            ranges = ranges + self._rng.normal(0.0, n.sonar_sigma_m, size=ranges.shape)
        q = spec.sonar_resolution_m
        ranges = np.clip(np.round(ranges / q) * q, 0.0, spec.sonar_max_range_m)
        bumpers, self._touching = self.contacts()
        if self._pressed_in_period is not None:
            bumpers = bumpers | self._pressed_in_period
            self._pressed_in_period = None
        angles = np.array(
            [s[0] for s in p.getJointStates(self.body_id, self.wheel_joints, physicsClientId=self.client)]
        )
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
        pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self.client)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        origin = np.array(pos) - rot @ self._com_offset  # base link frame, not the centre of mass
        return Pose(float(origin[0]), float(origin[1]), math.atan2(rot[1, 0], rot[0, 0]))

    @property
    def touching(self) -> bool:
        """Whether any part of the robot touched an obstacle at the last reading (truth)."""
        return self._touching

    def true_contact(self) -> bool:
        return self._touching
