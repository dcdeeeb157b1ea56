"""The trial loop: sense, estimate, act, reinforce, on any backend of the robot interface.

A trial starts at a pose (home), and ends at the goal, on a collision, on a virtual collision
or at the step limit; the robot is relocated through the interface's ``reset``, which on a real
robot is the operator's or the controller's job. A controller sees only an ``Observation``:
the region depths, the estimated pose and the angle to the goal; the true pose is recorded
for evaluation and never shown to it; where the backend has none (``true_pose()`` is ``None``
on hardware), the figures that need it (the true path, its length, the final estimation
error) are ``None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from hal import Command, HardwareTimeout, Pose, Reading, Robot, World
from trc.method.bias import DEFAULT_BIAS, BiasConfig, bias_turn_rate
from trc.method.estimator import EstimatorConfig, PoseEstimator
from trc.method.geometry import goal_angle, goal_distance
from trc.method.regions import region_depths, region_masks
from trc.method.trainer import (
    DEFAULT_TRAINER,
    Outcome,
    TrainerConfig,
    outcome,
    reinforcement,
    total_reinforcement,
)

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Observation:
    """What a controller knows at one instant."""

    depths: Array  # (5,) region depths D_1..D_5 [m] (eq. 1)
    pose: Pose  # dead-reckoning estimate
    theta: float  # angle from the heading to the goal [rad], positive to the left
    goal_distance: float  # from the estimated position [m]
    bumped: bool  # a bumper is pressed


class Controller(Protocol):
    """Chooses turn rates; a learning one also learns from the reinforcement."""

    def begin(self, obs: Observation) -> None: ...

    def act(self, obs: Observation) -> float: ...

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None: ...

    def end(self, trial: Trial) -> None: ...


class BiasController:
    """The bias component alone (the paper's Figure 3)."""

    def __init__(self, cfg: BiasConfig = DEFAULT_BIAS) -> None:
        self.cfg = cfg
        self.calls = 0

    def begin(self, obs: Observation) -> None:
        self.calls = 0

    def act(self, obs: Observation) -> float:
        self.calls += 1
        return float(bias_turn_rate(obs.depths, obs.theta, self.cfg))

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        pass

    def end(self, trial: Trial) -> None:
        trial.bias_calls = self.calls


@dataclass
class Trial:
    """What one trial did."""

    outcome: Outcome
    steps: int
    total_reinforcement: float  # R (eq. 14) [1]
    path_length_m: float | None  # along the true path [m]; None without the truth
    final_error_m: float | None  # estimated against true final position [m]; None without the truth
    true_path: Array | None  # (steps + 1, 3) true x, y, theta; None without the truth
    estimated_path: Array  # (steps + 1, 3) estimated x, y, theta
    actions: Array  # (steps,) turn rates commanded [rad/s]
    rewards: Array  # (steps,) immediate reinforcements r
    bias_calls: int = 0
    neurons: int = 0
    aborted_by: str = ""  # the hardware error that ended an aborted trial
    # control periods that ended with the robot touching an obstacle or a wall while no bumper
    # was pressed (a side or back contact the trainer cannot see); None without the truth
    contacts: int | None = None
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def path(self) -> Array:
        """The true path where the backend knows it, else the estimated one (for figures)."""
        return self.true_path if self.true_path is not None else self.estimated_path


@dataclass(frozen=True)
class AgentConfig:
    """The robot's task settings."""

    speed_mps: float = 0.3  # constant forward speed v [m/s]

    def __post_init__(self) -> None:
        if not self.speed_mps > 0:
            raise ValueError(f"AgentConfig.speed_mps: expected > 0, got {self.speed_mps!r}")


class Agent:
    """Runs trials of a controller on a robot in a world."""

    def __init__(
        self,
        robot: Robot,
        world: World,
        trainer: TrainerConfig = DEFAULT_TRAINER,
        estimator: EstimatorConfig | None = None,
        config: AgentConfig | None = None,
    ) -> None:
        self.robot = robot
        self.world = world
        self.trainer = trainer
        self.config = config or AgentConfig()
        self.estimator = PoseEstimator(robot.spec, estimator)
        self._masks = region_masks(robot.spec)

    def observe(self, reading: Reading, pose: Pose) -> Observation:
        return Observation(
            depths=region_depths(reading.sonar_ranges, self._masks),
            pose=pose,
            theta=goal_angle(pose, self.world.goal),
            goal_distance=goal_distance(pose, self.world.goal),
            bumped=reading.bumped,
        )

    def run_trial(self, controller: Controller, start: Pose | None = None, seed: int | None = None) -> Trial:
        """One trial from ``start`` (home by default)."""
        start = start or self.world.home
        robot, tr = self.robot, self.trainer
        try:
            reading = robot.reset(start, seed=seed)
        except HardwareTimeout as exc:
            return self._aborted(controller, start, str(exc))
        self.estimator.reset(start, reading)
        obs = self.observe(reading, start)
        truth = robot.true_pose()
        true_path = None if truth is None else [(truth.x, truth.y, truth.theta)]
        est_path = [(start.x, start.y, start.theta)]
        actions: list[float] = []
        rewards: list[float] = []
        contacts: int | None = 0 if robot.true_contact() is not None else None
        controller.begin(obs)
        result = Outcome.RUNNING
        aborted_by = ""
        step = 0
        while not result.terminal:
            action = controller.act(obs)
            try:
                reading = robot.step(Command(self.config.speed_mps, action))
            except HardwareTimeout as exc:  # the robot interface has stopped the robot
                result, aborted_by = Outcome.ABORTED, str(exc)
                break
            step += 1
            pose = self.estimator.update(reading)
            obs = self.observe(reading, pose)
            r = reinforcement(obs.depths, obs.bumped, obs.theta, tr)
            result = outcome(obs.bumped, obs.theta, obs.goal_distance, self.world.goal_radius, step, tr)
            controller.feedback(r, obs, result)
            actions.append(robot.command.turn_rate)
            rewards.append(r)
            if true_path is not None and (truth := robot.true_pose()) is not None:
                true_path.append((truth.x, truth.y, truth.theta))
            est_path.append((pose.x, pose.y, pose.theta))
            if contacts is not None and robot.true_contact() and not reading.bumped:
                contacts += 1
        trial = self._finish(controller, result, step, true_path, est_path, actions, rewards)
        trial.aborted_by = aborted_by
        trial.contacts = contacts
        return trial

    def _aborted(self, controller: Controller, start: Pose, reason: str) -> Trial:
        pose = [(start.x, start.y, start.theta)]
        truth = self.robot.true_pose()
        true_path = None if truth is None else [(truth.x, truth.y, truth.theta)]
        trial = self._finish(controller, Outcome.ABORTED, 0, true_path, pose, [], [])
        trial.aborted_by = reason
        return trial

    def _finish(
        self,
        controller: Controller,
        result: Outcome,
        step: int,
        true_path: list[tuple[float, float, float]] | None,
        est_path: list[tuple[float, float, float]],
        actions: list[float],
        rewards: list[float],
    ) -> Trial:
        ep = np.array(est_path)
        tp = None if true_path is None else np.array(true_path)
        trial = Trial(
            outcome=result,
            steps=step,
            total_reinforcement=total_reinforcement(rewards),
            path_length_m=None if tp is None else float(np.hypot(*np.diff(tp[:, :2], axis=0).T).sum()),
            final_error_m=None if tp is None else float(math.hypot(*(tp[-1, :2] - ep[-1, :2]))),
            true_path=tp,
            estimated_path=ep,
            actions=np.array(actions),
            rewards=np.array(rewards),
        )
        controller.end(trial)
        return trial
