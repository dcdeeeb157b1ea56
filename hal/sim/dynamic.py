"""The dynamic mode: PyBullet's physics moves the robot.

The wheels are velocity motors of the physics engine, set from the differential-drive
kinematics of the commanded (v, omega); the solver's contacts stop and turn the robot where it
meets something. Each ``reset`` gives the scene as it is in a fresh physics world, so that a
trial does not depend on the solver's warm-started history: a relocation to a new pose rebuilds
the world and lets the robot settle there, then saves that state; a relocation to the same pose
again (every training trial starts at home) restores it, which costs microseconds where a
rebuild costs milliseconds.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.sim.scene import Body, body_radius, wheel_rates
from hal.types import Command, Pose

SETTLE_S = 0.25  # physics time a relocated robot is left to settle, wheels stopped [s]
STANDING_RPS = 0.05  # a stopped wheel turning slower than this is held where it stands [rad/s]
REACH_MARGIN_M = 0.05  # what a period's reach is grown by: a bounce, a push [m]


class DynamicMotion:
    """The robot moved by PyBullet's physics at ``config.physics_hz``."""

    floor = True  # the robot stands on the floor on its wheels and casters

    def __init__(self, robot: Body) -> None:
        self.robot = robot
        self.config = robot.config
        self.substeps = self.config.substeps(robot.spec.control_period_s)
        self.dt = 1.0 / self.config.physics_hz
        self.period_s = self.substeps * self.dt  # the physics time of a control period [s]
        self._settle_steps = int(round(SETTLE_S * self.config.physics_hz))
        self._holding = False  # the wheels are held where they stood (a stop, once they stand)
        self._settled: tuple[Pose, int] | None = None  # the last pose built at, and its saved state
        self.reach_m = 0.0  # a bound of any point of the robot's distance from its origin [m]

    # -- the scene ----------------------------------------------------------------------------------
    def configure(self) -> None:
        """The solver's settings, in a client just reset (the saved state of the last build goes)."""
        c = self.robot.client
        self._settled = None
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(self.dt, physicsClientId=c)
        p.setPhysicsEngineParameter(
            numSolverIterations=self.config.solver_iterations,
            enableConeFriction=int(self.config.cone_friction),
            physicsClientId=c,
        )

    def forget(self) -> None:
        """Drop the saved state of the last build, before the client is reset."""
        if self._settled is not None:
            p.removeState(self._settled[1], physicsClientId=self.robot.client)
            self._settled = None

    def placed(self, pose: Pose) -> None:
        """After a fresh build at ``pose``: the scene saved as built, before the solver has
        warm-start impulses of its own (a saved state does not hold them all), then settled."""
        robot = self.robot
        self.reach_m = body_radius(robot.client, robot.body_id, robot.wheel_joints, (pose.x, pose.y))
        self._holding = False
        self.drive(Command(0.0, 0.0))
        self._settled = (pose, p.saveState(physicsClientId=self.robot.client))
        self._settle()

    def relocate(self, pose: Pose) -> bool:
        """The scene as a fresh build at ``pose`` leaves it, where the last build was at ``pose``
        (PyBullet's ``restoreState``, then settled again: bit for bit what a build gives, as a test
        checks); ``False`` where a build is needed."""
        if self._settled is None or self._settled[0] != pose:
            return False
        p.restoreState(stateId=self._settled[1], physicsClientId=self.robot.client)
        self._holding = False
        self.drive(Command(0.0, 0.0))  # motor targets are not part of a saved state
        self._settle()
        return True

    def _settle(self) -> None:
        """Let the robot come to rest on its wheels, wheels stopped."""
        for _ in range(self._settle_steps):
            p.stepSimulation(physicsClientId=self.robot.client)

    # -- driving -----------------------------------------------------------------------------------
    def drive(self, command: Command) -> None:
        """Wheel rates for ``command``. A stop brakes the wheels (a velocity target of 0) and,
        once they stand, holds them where they are, as a motor controller holds a stopped wheel:
        with the velocity target alone the solver lets a robot at rest creep by a few encoder
        ticks a period at few iterations (``_hold_if_standing``)."""
        robot = self.robot
        if command.speed == 0.0 and command.turn_rate == 0.0 and self._hold_if_standing():
            return  # held where they stood: a stop written again keeps the hold
        self._holding = False
        left, right = wheel_rates(robot.spec, command)
        p.setJointMotorControlArray(
            robot.body_id,
            robot.wheel_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=(left, right),
            forces=(self.config.motor_force_nm,) * 2,
            physicsClientId=robot.client,
        )

    def _hold_if_standing(self) -> bool:
        """Hold the wheels at their angles if they stand (below ``STANDING_RPS``); whether so."""
        if self._holding:
            return True
        robot = self.robot
        states = p.getJointStates(robot.body_id, robot.wheel_joints, physicsClientId=robot.client)
        if max(abs(s[1]) for s in states) > STANDING_RPS:
            return False
        p.setJointMotorControlArray(
            robot.body_id,
            robot.wheel_joints,
            p.POSITION_CONTROL,
            targetPositions=[s[0] for s in states],
            forces=(self.config.motor_force_nm,) * 2,
            physicsClientId=robot.client,
        )
        self._holding = True
        return True

    def period(self) -> npt.NDArray[np.bool_] | None:
        """The physics steps of one control period; where the robot may touch something in it,
        the bumpers are read after every step, and a press at any of them is kept for the period's
        reading, as a controller that samples its bumpers fast latches them (a press that comes and
        goes within a period is not lost). What it may touch: the obstacles and walls near it
        (``SimRobot.near_obstacles``) closer than what any point of it can move in the period
        (PyBullet's ``getClosestPoints``, once: the physics steps are the same whatever is read)."""
        robot = self.robot
        command = robot.command
        if command.speed == 0.0 and command.turn_rate == 0.0:
            self._hold_if_standing()
        c, body, margin = robot.client, robot.body_id, self.config.contact_margin_m
        near = robot.near_obstacles()
        if near:
            lin, ang = p.getBaseVelocity(body, physicsClientId=c)
            spec = robot.spec
            speed = max(spec.max_speed_mps, float(np.hypot(lin[0], lin[1])))
            turn = max(spec.max_turn_rate_rps, abs(ang[2]))
            reach = (speed + turn * self.reach_m) * self.period_s + REACH_MARGIN_M
            near = [
                k for k in near if p.getClosestPoints(bodyA=body, bodyB=k, distance=reach, physicsClientId=c)
            ]
        pressed = None
        for _ in range(self.substeps):
            p.stepSimulation(physicsClientId=c)
            if pressed is not None and pressed.all():  # every bumper is latched for the period
                continue
            for k in near:
                touches = [
                    cp for cp in p.getContactPoints(bodyA=body, bodyB=k, physicsClientId=c) if cp[8] <= margin
                ]
                if touches:
                    bumpers = robot.classify(touches)
                    pressed = bumpers if pressed is None else pressed | bumpers
        return pressed

    # -- state -------------------------------------------------------------------------------------
    def touches(self) -> list[Any]:
        """The contact points of the robot with obstacles and walls, within the contact margin."""
        robot = self.robot
        margin = self.config.contact_margin_m
        return [
            cp
            for cp in p.getContactPoints(bodyA=robot.body_id, physicsClientId=robot.client)
            if cp[2] in robot.obstacle_set and cp[8] <= margin
        ]

    def wheel_angles(self) -> npt.NDArray[np.float64]:
        """The wheel joints' angles (left, right) [rad]."""
        robot = self.robot
        states = p.getJointStates(robot.body_id, robot.wheel_joints, physicsClientId=robot.client)
        return np.array([s[0] for s in states])

    def pose(self) -> Pose:
        """The base link's pose, as the physics has it."""
        robot = self.robot
        pos, orn = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=robot.client)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        origin = np.array(pos) - rot @ robot.com_offset  # base link frame, not the centre of mass
        return Pose(float(origin[0]), float(origin[1]), math.atan2(rot[1, 0], rot[0, 0]))
