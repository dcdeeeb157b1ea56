"""The trial loop: sense, estimate, act, reinforce, on any backend of the robot interface.

A trial starts at a pose (home), and ends at the goal, on a collision, on a virtual collision
or at the step limit; the robot is relocated through the interface's ``reset``, which on a real
robot is the operator's or the controller's job. A controller (``trc.method.controller``) sees
only an ``Observation`` (``trc.method.observation``): the region depths, the estimated pose and
the angle to the goal; the true pose is recorded for evaluation and never shown to it; where the
backend has none (``true_pose()`` is ``None`` on hardware), the figures that need it (the true
path, its length, the final estimation error) are ``None``.

``Agent.run_trial`` drives a ``Controller`` through the trial; the same trial is also there in
steps, ``begin`` (relocate and sense), ``advance`` (one control period at a turn rate) and
``finish`` (the ``Trial``), for callers that choose the turn rates themselves (the Gymnasium
environment, ``trc.envs``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hal import Command, HardwareTimeout, Pose, Reading, Robot, RobotSpec, World
from trc.method.bias import DEFAULT_BIAS, Bias, BiasConfig, make_bias
from trc.method.controller import Controller, Trial
from trc.method.estimator import EstimatorConfig, PoseEstimator
from trc.method.geometry import goal_angle, goal_distance
from trc.method.learner.config import LearnerConfig
from trc.method.memory import TooBig
from trc.method.observation import Observation
from trc.method.regions import region_depths, region_masks
from trc.method.trainer import (
    DEFAULT_TRAINER,
    Outcome,
    TrainerConfig,
    outcome,
    reinforcement,
    total_reinforcement,
)


@dataclass
class Episode:
    """A trial in progress: what ``Agent.begin`` and ``Agent.advance`` have seen and recorded.

    ``obs`` is ``None`` only where the relocation itself was not answered (outcome ``ABORTED``).
    """

    start: Pose
    obs: Observation | None  # the latest observation
    outcome: Outcome
    true_path: list[tuple[float, float, float]] | None  # true x, y, theta; None without the truth
    est_path: list[tuple[float, float, float]]  # estimated x, y, theta, from the start
    contacts: int | None  # side or back contacts no bumper saw (see ``Trial``); None without the truth
    steps: int = 0  # control periods driven
    actions: list[float] = field(default_factory=list)  # turn rates commanded (clamped) [rad/s]
    rewards: list[float] = field(default_factory=list)  # immediate reinforcements r
    aborted_by: str = ""  # the hardware error that ended an aborted trial


@dataclass(frozen=True)
class AgentConfig:
    """The robot's task settings."""

    speed_mps: float = 0.3  # constant forward speed v [m/s]

    def __post_init__(self) -> None:
        if not self.speed_mps > 0:
            raise ValueError(f"AgentConfig.speed_mps: expected > 0, got {self.speed_mps!r}")


def check_limits(
    spec: RobotSpec,
    trainer: TrainerConfig | None = None,
    bias: BiasConfig | None = None,
    learner: LearnerConfig | None = None,
) -> None:
    """The method's figures that are the robot's, checked against its spec: the trainer's sonar
    time-out (its D' = D / time-out), the bias's output singletons and the learner's clip within
    the robot's turn-rate limit. A ``ValueError`` naming the field otherwise: a turn rate the
    robot cannot drive would be clamped without a word, a time-out other than the sonars' would
    scale the close penalty wrongly."""
    if trainer is not None and trainer.max_range_m != spec.sonar_max_range_m:
        raise ValueError(
            f"TrainerConfig.max_range_m: expected the robot's sonar time-out, {spec.sonar_max_range_m:g} m, "
            f"got {trainer.max_range_m:g}"
        )
    for name, cfg in (("BiasConfig", bias), ("LearnerConfig", learner)):
        if cfg is not None and cfg.max_turn_rate_rps > spec.max_turn_rate_rps + 1e-12:
            raise ValueError(
                f"{name}.max_turn_rate_rps: expected at most the robot's turn-rate limit, "
                f"{spec.max_turn_rate_rps:.4f} rad/s, got {cfg.max_turn_rate_rps:.4f}"
            )


class Agent:
    """Runs trials of a controller on a robot in a world (the trainer's figures checked against
    the robot's, ``check_limits``)."""

    def __init__(
        self,
        robot: Robot,
        world: World,
        trainer: TrainerConfig = DEFAULT_TRAINER,
        estimator: EstimatorConfig | None = None,
        config: AgentConfig | None = None,
    ) -> None:
        check_limits(robot.spec, trainer)
        self.config = config or AgentConfig()
        if not self.config.speed_mps <= robot.spec.max_speed_mps:  # the robot would clamp it unsaid
            raise ValueError(
                f"AgentConfig.speed_mps: expected more than 0 and at most the robot's "
                f"{robot.spec.max_speed_mps:g} m/s (RobotSpec.max_speed_mps), got {self.config.speed_mps!r}"
            )
        self.robot = robot
        self.world = world
        self.trainer = trainer
        self.estimator = PoseEstimator(robot.spec, estimator)
        self._masks = region_masks(robot.spec)

    def make_bias(self, cfg: BiasConfig = DEFAULT_BIAS) -> Bias:
        """The bias ``cfg`` asks for, for this robot and this task (``trc.method.bias.make_bias``:
        the paper's, or the one its map's settings make)."""
        try:
            return make_bias(cfg, self.robot.spec, self.world.arena, self.world.goal)
        except TooBig as exc:
            raise TooBig(f"{self.world.path or self.world.name}: {exc}") from None

    def observe(self, reading: Reading, pose: Pose) -> Observation:
        return Observation(
            depths=region_depths(reading.sonar_ranges, self._masks),
            pose=pose,
            theta=goal_angle(pose, self.world.goal),
            goal_distance=goal_distance(pose, self.world.goal),
            bumped=reading.bumped,
            reading=reading,
        )

    def begin(self, start: Pose | None = None, seed: int | None = None) -> Episode:
        """Relocate the robot to ``start`` (home by default) and sense there: a trial begun.

        ``seed`` reseeds the robot's own random draws (``Robot.reset``). Where the hardware does
        not answer the relocation, the episode's outcome is ``ABORTED`` (``aborted_by`` says why).
        """
        start = start or self.world.home
        robot = self.robot
        try:
            reading = robot.reset(start, seed=seed)
        except HardwareTimeout as exc:
            truth = robot.true_pose()
            return Episode(
                start=start,
                obs=None,
                outcome=Outcome.ABORTED,
                true_path=None if truth is None else [(truth.x, truth.y, truth.theta)],
                est_path=[(start.x, start.y, start.theta)],
                contacts=None,
                aborted_by=str(exc),
            )
        self.estimator.reset(start, reading)
        truth = robot.true_pose()
        return Episode(
            start=start,
            obs=self.observe(reading, start),
            outcome=Outcome.RUNNING,
            true_path=None if truth is None else [(truth.x, truth.y, truth.theta)],
            est_path=[(start.x, start.y, start.theta)],
            contacts=0 if robot.true_contact() is not None else None,
        )

    def advance(self, episode: Episode, turn_rate: float) -> float:
        """One control period of ``episode`` at ``turn_rate`` [rad/s] (clamped by the robot): sense,
        estimate, reinforce; returns r and leaves the new observation and outcome in ``episode``.

        Where the hardware stops answering, the outcome is ``ABORTED`` and nothing is recorded
        of the period (the robot interface has stopped the robot).
        """
        robot = self.robot
        try:
            reading = robot.step(Command(self.config.speed_mps, turn_rate))
        except HardwareTimeout as exc:
            episode.outcome, episode.aborted_by = Outcome.ABORTED, str(exc)
            return 0.0
        episode.steps += 1
        pose = self.estimator.update(reading)
        obs = self.observe(reading, pose)
        r = reinforcement(obs.depths, obs.bumped, obs.theta, self.trainer)
        episode.obs = obs
        episode.outcome = outcome(
            obs.bumped, obs.theta, obs.goal_distance, self.world.goal_radius, episode.steps, self.trainer
        )
        episode.actions.append(robot.command.turn_rate)
        episode.rewards.append(r)
        if episode.true_path is not None and (truth := robot.true_pose()) is not None:
            episode.true_path.append((truth.x, truth.y, truth.theta))
        episode.est_path.append((pose.x, pose.y, pose.theta))
        if episode.contacts is not None and robot.true_contact() and not reading.bumped:
            episode.contacts += 1
        return r

    def run_trial(self, controller: Controller, start: Pose | None = None, seed: int | None = None) -> Trial:
        """One trial of ``controller`` from ``start`` (home by default)."""
        episode = self.begin(start, seed)
        if episode.obs is None:  # the relocation was not answered
            return self.finish(controller, episode)
        controller.begin(episode.obs)
        while not episode.outcome.terminal:
            r = self.advance(episode, controller.act(episode.obs))
            if episode.outcome is Outcome.ABORTED:
                break
            controller.feedback(r, episode.obs, episode.outcome)
        return self.finish(controller, episode)

    def finish(self, controller: Controller | None, episode: Episode) -> Trial:
        """The ``Trial`` of a finished ``episode``; ``controller.end`` is told of it.

        A trial whose relocation was not answered (``episode.obs`` is ``None``) never began for
        the controller, so it is not told: it counts no bias calls, and no neurons here (the
        caller that keeps a network records its size).
        """
        began = episode.obs is not None
        trial = self._finish(
            controller if began else None,
            episode.outcome,
            episode.steps,
            episode.true_path,
            episode.est_path,
            episode.actions,
            episode.rewards,
        )
        trial.aborted_by = episode.aborted_by
        trial.contacts = episode.contacts
        if not began:
            trial.bias_calls, trial.neurons = 0, 0
        return trial

    def _finish(
        self,
        controller: Controller | None,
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
        if controller is not None:
            controller.end(trial)
        return trial
