"""The kinematic mode: the robot's pose advanced from its commanded wheel speeds, in the same
PyBullet world.

No physics step is taken. Each control period the body's forward speed v and turn rate omega,
and the wheels' rates, follow the command as the dynamic mode's wheel motors make them (a gain
and a first-order lag each, measured on the dynamic mode: ``experiments/wheel_response.py``),

    v(t) = g_v v_c + (v(0) - g_v v_c) exp(-t / tau_v),  likewise omega(t) with g_omega, tau_omega
    and each wheel's rate with tau_w towards s_w (g_v v_c -+ g_omega omega_c b / 2) / r,

where the speed changes (a start from a stand, a stop) the turn rate lags with tau_v, as the
body's speed does (the dynamic mode's turn builds up with its speed);
the pose is carried along the arcs they drive, and the robot's base is put there with
``resetBasePositionAndOrientation``, so that the sonars' ``rayTestBatch`` fans are cast from
it as in the dynamic mode. Where the robot may touch something in the period (an obstacle or a
wall within reach of what it can drive), the motion is cut in steps in which no point of the
robot moves more than ``collision_step_m``, and after each PyBullet's collision detection
(``getClosestPoints``) says what it touches: a contact within the margin presses the bumpers
it lies on (latched over the period, as in the dynamic mode), and a penetration pushes the robot
back out along the contact's normal, so that it slides along what it meets (its base has no
friction in the dynamic mode either) and never passes through a wall, however thin. The wheels
turn as their lag has them whether the body moves or not (pressed against a wall, the dynamic
mode's wheels spin too), and the encoders count their turns.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.sim.scene import Body, body_radius, wheel_rates
from hal.types import Command, Pose

FREE_STEPS = 4  # arcs a period is integrated in where nothing is within reach [1]
PUSH_ITERATIONS = 4  # push-outs of a penetration per step at most [1]


# -- the motion, as pure functions ----------------------------------------------------------------
def lag_integral(x0: float, target: float, tau: float, t0: float, t1: float) -> float:
    """The integral of x(t) = target + (x0 - target) exp(-t / tau) from ``t0`` to ``t1`` [s]."""
    if tau <= 0.0:
        return target * (t1 - t0)
    return target * (t1 - t0) + (x0 - target) * tau * (math.exp(-t0 / tau) - math.exp(-t1 / tau))


def lag_value(x0: float, target: float, tau: float, t: float) -> float:
    """x(t) = target + (x0 - target) exp(-t / tau): a first-order lag from ``x0`` at t = 0."""
    if tau <= 0.0:
        return target
    return target + (x0 - target) * math.exp(-t / tau)


def increments(
    v0: float, w0: float, v: float, w: float, tau_v: float, tau_w: float, period: float, n: int
) -> tuple[list[float], list[float]]:
    """Distances [m] and heading changes [rad] of ``n`` equal time steps of a period [s], from
    speeds ``v0`` [m/s], ``w0`` [rad/s] lagging towards ``v``, ``w``; n each."""
    t = [period * k / n for k in range(n + 1)]
    ds = [lag_integral(v0, v, tau_v, a, b) for a, b in zip(t[:-1], t[1:], strict=True)]
    dth = [lag_integral(w0, w, tau_w, a, b) for a, b in zip(t[:-1], t[1:], strict=True)]
    return ds, dth


def arcs(
    x: float, y: float, theta: float, ds: list[float], dth: list[float]
) -> list[tuple[float, float, float]]:
    """The poses at the ends of arcs of lengths ``ds`` [m] turning by ``dth`` [rad] each, driven
    one after the other from (x, y, theta): exact for each arc's constant curvature (its chord,
    2 sin(dth / 2) / dth of its length, along the mean heading)."""
    out = []
    for s, a in zip(ds, dth, strict=True):
        half = a / 2
        chord = s * (math.sin(half) / half if half else 1.0)
        mid = theta + half
        x, y, theta = x + chord * math.cos(mid), y + chord * math.sin(mid), theta + a
        out.append((x, y, theta))
    return out


def steps_for(distance_m: float, step_m: float) -> int:
    """Steps that cut a motion of ``distance_m`` [m] into steps of at most ``step_m`` [m]."""
    return max(1, math.ceil(distance_m / step_m - 1e-9))


class KinematicMotion:
    """The robot moved from its commanded wheel speeds (module docstring).

    ``touched_in_period`` says whether the robot touched something at a check of the last period
    (any part of it; the bumpers' share is what ``period`` returns).
    """

    floor = False  # nothing stands on anything: the floor would only be one more body for the rays
    conservative = True  # skip the checks that cannot find a contact (else check at every step)

    def __init__(self, robot: Body) -> None:
        self.robot = robot
        self.config = robot.config
        self.period_s = robot.spec.control_period_s
        self._pose = Pose(0.0, 0.0, 0.0)
        self._v = self._w = 0.0  # the body's speeds now [m/s], [rad/s]
        self._target = (0.0, 0.0)  # what they follow [m/s], [rad/s]
        self._last_speed = 0.0  # the speed followed in the last period [m/s]
        self._wheels = (0.0, 0.0)  # the wheels' rates now (left, right) [rad/s]
        self._wheel_target = (0.0, 0.0)  # what they follow [rad/s]
        self._angles = np.zeros(2)  # the wheels' angles [rad]
        self._near: list[int] | None = None  # what the robot may touch where it stands
        self._touching: list[Any] | None = None  # what it touches where it stands, once known
        self.reach_m = 0.0  # the farthest point of the robot from its base frame's origin [m]
        self.touched_in_period = False

    # -- the scene ----------------------------------------------------------------------------------
    def configure(self) -> None:
        """Nothing is stepped: no gravity, no solver."""

    def forget(self) -> None:
        """Nothing is saved between builds."""

    def placed(self, pose: Pose) -> None:
        self._put(Pose(0.0, 0.0, 0.0))
        robot = self.robot
        self.reach_m = body_radius(robot.client, robot.body_id, robot.wheel_joints, (0.0, 0.0))
        self.relocate(pose)

    def relocate(self, pose: Pose) -> bool:
        """At rest at ``pose``; the wheels' angles count from 0 again (the encoders' counts go on:
        ``SimRobot`` keeps their offset), as the dynamic mode's relocation restores them."""
        self._angles = np.zeros(2)
        self._v = self._w = self._last_speed = 0.0
        self._target = self._wheels = self._wheel_target = (0.0, 0.0)
        self._put(pose)
        self._near = self._touching = None
        return True

    # -- driving -----------------------------------------------------------------------------------
    def drive(self, command: Command) -> None:
        cfg = self.config
        self._target = (cfg.speed_gain * command.speed, cfg.turn_gain * command.turn_rate)
        left, right = wheel_rates(self.robot.spec, Command(*self._target))
        self._wheel_target = (cfg.wheel_slip * left, cfg.wheel_slip * right)

    def period(self) -> npt.NDArray[np.bool_] | None:
        """One control period of motion; the bumpers pressed in it where something was within
        reach (``None`` where nothing was).

        Where something is within reach, the robot's clearance (its distance to the nearest
        obstacle or wall, PyBullet's ``getClosestPoints``) is asked at the period's start and
        again only where what the robot has driven since could have used it up (conservative
        advancement): no point of the robot moves more than its speed plus its turn rate times
        its radius. Each check is at the end of one of the period's steps, of at most
        ``collision_step_m`` each, so a penetration is never deeper than one step.
        """
        robot, cfg, period = self.robot, self.config, self.period_s
        (v, w), v0, w0 = self._target, self._v, self._w
        turn_lag = cfg.speed_lag_s if v != self._last_speed else cfg.turn_lag_s
        self._last_speed = v
        bound = (max(abs(v0), abs(v)) + max(abs(w0), abs(w)) * self.reach_m) * period
        near = robot.near_obstacles()
        n = steps_for(bound, cfg.collision_step_m) if near else FREE_STEPS
        ds, dth = increments(v0, w0, v, w, cfg.speed_lag_s, turn_lag, period, n)
        ends = arcs(self._pose.x, self._pose.y, self._pose.theta, ds, dth)
        self._turn_wheels(period)
        self._v = lag_value(v0, v, cfg.speed_lag_s, period)
        self._w = lag_value(w0, w, turn_lag, period)
        self._near = near
        self.touched_in_period = False
        if not near:
            self._put(Pose(*ends[-1]))
            self._touching = []
            return None
        margin = cfg.contact_margin_m
        moved = list(
            itertools.accumulate(abs(a) + abs(b) * self.reach_m for a, b in zip(ds, dth, strict=True))
        )
        total = moved[-1]  # a bound of any point's motion by each step's end [m]
        clearance = self._clearance(self._points(total + margin))
        checked = 0.0  # the bound at the last check [m]
        pressed: npt.NDArray[np.bool_] | None = None
        touches: list[Any] = []
        dx = dy = 0.0  # what the push-outs have moved the robot off its arcs [m]
        for i in range(n):
            last = i == n - 1
            if self.conservative and moved[i] - checked < clearance - margin:  # nothing can be reached
                if last:
                    self._put(Pose(ends[i][0] + dx, ends[i][1] + dy, ends[i][2]))
                    touches = []
                continue
            self._put(Pose(ends[i][0] + dx, ends[i][1] + dy, ends[i][2]))
            points = self._points(total - moved[i] + margin)
            for _ in range(PUSH_ITERATIONS):
                deepest = min(points, key=lambda cp: cp[8], default=None)
                if deepest is None or deepest[8] >= 0.0:
                    break
                nx, ny = deepest[7][0], deepest[7][1]  # the normal on the obstacle, towards the robot
                norm = math.hypot(nx, ny)
                if norm == 0.0:
                    break
                depth = -deepest[8] / norm
                dx, dy = dx + nx * depth, dy + ny * depth
                self._put(Pose(self._pose.x + nx * depth, self._pose.y + ny * depth, self._pose.theta))
                points = self._points(total - moved[i] + margin)
            touches = [cp for cp in points if cp[8] <= margin]
            if touches:
                self.touched_in_period = True
                bumpers = robot.classify(touches)
                pressed = bumpers if pressed is None else pressed | bumpers
            clearance, checked = self._clearance(points), moved[i]
        self._touching = touches
        return pressed

    def _turn_wheels(self, period: float) -> None:
        """The wheels' angles and rates after ``period`` [s] of their lag towards the command's."""
        tau = self.config.wheel_lag_s
        pairs = list(zip(self._wheels, self._wheel_target, strict=True))
        self._angles = self._angles + np.array([lag_integral(x, t, tau, 0.0, period) for x, t in pairs])
        left, right = (lag_value(x, t, tau, period) for x, t in pairs)
        self._wheels = (left, right)

    def _points(self, within: float) -> list[Any]:
        """The closest points of the robot to the obstacles and walls near it, those within
        ``within`` [m] (PyBullet's ``getClosestPoints``, in ``getContactPoints``' form; negative
        distances are penetrations)."""
        robot = self.robot
        near = robot.near_obstacles() if self._near is None else self._near
        c, body = robot.client, robot.body_id
        out: list[Any] = []
        for k in near:
            out += p.getClosestPoints(bodyA=body, bodyB=k, distance=within, physicsClientId=c)
        return out

    @staticmethod
    def _clearance(points: list[Any]) -> float:
        """The smallest distance among ``points`` [m]; infinite where there are none."""
        return min((cp[8] for cp in points), default=math.inf)

    def _put(self, pose: Pose) -> None:
        """The robot's base at ``pose`` in PyBullet (its centre of mass is the base's frame there)."""
        robot = self.robot
        self._pose = pose
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        ox, oy, oz = robot.com_offset
        position = (pose.x + c * ox - s * oy, pose.y + s * ox + c * oy, robot.spec.base_height_m + oz)
        orientation = (0.0, 0.0, math.sin(pose.theta / 2), math.cos(pose.theta / 2))
        p.resetBasePositionAndOrientation(robot.body_id, position, orientation, physicsClientId=robot.client)
        if self.config.gui:
            for joint, angle in zip(robot.wheel_joints, self._angles, strict=True):
                p.resetJointState(robot.body_id, joint, float(angle), physicsClientId=robot.client)

    # -- state -------------------------------------------------------------------------------------
    def touches(self) -> list[Any]:
        """The points where the robot is within the contact margin of an obstacle or a wall."""
        if self._touching is None:
            margin = self.config.contact_margin_m
            self._touching = [cp for cp in self._points(margin) if cp[8] <= margin]
        return self._touching

    def wheel_angles(self) -> npt.NDArray[np.float64]:
        return self._angles.copy()

    def pose(self) -> Pose:
        return self._pose
