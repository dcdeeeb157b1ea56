"""The goal-reaching task as a Gymnasium environment, over the robot interface and the trial loop.

One episode is one trial of ``trc.method.agent.Agent``: the same relocation, sensing, EKF
estimate, trainer and outcome, taken in steps (``Agent.begin`` / ``advance`` / ``finish``), so an
episode with the same seed and turn rates is the trial ``Agent.run_trial`` drives with them.

- observation: ``observation="situation"`` (default), eq. 3's situation as the paper's learner
  sees it, or ``"navigation"``, the goal's distance and angle, the depths and the previous action
  scaled to [-1, 1] (``trc.envs.observations``). Both from the EKF's estimate, not the truth.
- action: the turn rate as a fraction of the robot's limit, in [-1, 1] (clipped), at the task's
  constant speed. The robot quantizes the command (1e-4 rad/s), as over CAN.
- reward: ``reward="paper"`` (default), the trainer's r = f1 + f2 (eqs. 4-5), never positive,
  whose best return is often a crash; or ``"navigation"``, an arrival bonus, a collision penalty
  and the progress towards the goal (``trc.envs.rewards.NavigationReward``, its constants
  ``navigation``). ``info["paper_r"]`` carries the trainer's r either way.
- terminated at the goal, a collision or a virtual collision; truncated at the trainer's step
  limit (also the registration's ``max_episode_steps``), or where the hardware stops answering
  (outcome ``aborted``).
- info, every step: ``outcome``, ``steps``, ``paper_r``; at the end also ``total_reinforcement``
  (R, eq. 14, the paper's), ``path_length_m`` (along the true path; ``None`` without the truth),
  ``shortest_path_m`` (the planner's, from the episode's start; ``None`` where none exists) and
  ``path_efficiency`` (shortest / driven, where the goal was reached, else ``None``).
- ``render_fps``: one frame per control period (2 for the TRC's 0.5 s).

``reset(seed=S)`` seeds the environment's generator and relocates the robot with the reset seed
S (the simulator's sensor noise); a later ``reset()`` without a seed draws the robot's seed from
that generator. ``options``: ``start`` ([x, y, heading_deg], a world file's units, checked as its
starts are; default home), ``robot_seed`` (the robot's reset seed, e.g.
``trc.experiment.run.config.trial_seed`` to replay a training trial's noise).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

import hal
from hal import DEFAULT_WORLD, NoiseLevel, Pose, Robot, World, load_world
from trc.envs.observations import OBSERVATIONS
from trc.envs.rewards import REWARDS, NavigationReward, Reward
from trc.method.agent import Agent, AgentConfig, Episode
from trc.method.controller import Trial
from trc.method.learner.config import LearnerConfig
from trc.method.observation import Observation
from trc.method.trainer import DEFAULT_TRAINER, Outcome, TrainerConfig

TERMINATED = (Outcome.GOAL, Outcome.COLLISION, Outcome.VIRTUAL_COLLISION)


class GoalReachingEnv(gym.Env[npt.NDArray[np.float32], npt.NDArray[np.float32]]):
    """The TRC robot reaching the goal of a world, as a Gymnasium environment.

    Args:
        world: a world file or ``World`` (default the shipped ``paper.toml``).
        render_mode: ``None`` or ``"rgb_array"`` (a top-down picture, (H, W, 3) uint8).
        backend: the robot interface's backend (``hal.make_robot``): ``"sim"`` or ``"can"``.
        robot_options: keyword arguments of the backend (for ``sim``, e.g. ``config``; the
            world and the noise are given already).
        noise: the simulated robot's sensor errors, ``"none"`` or ``"realistic"``.
        trainer: the trainer's settings (rewards, step limit).
        speed_mps: the constant forward speed [m/s].
        depth_scale_m: D' = D / this in the situation [m]; default the learner's.
        reward: ``"paper"``, ``"navigation"`` or ``"navigation-potential"`` (``trc.envs.rewards.REWARDS``).
        navigation: the navigation reward's constants, where the reward is one of the navigation ones.
        observation: ``"situation"`` or ``"navigation"`` (``trc.envs.observations.OBSERVATIONS``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}  # set per robot: 1 / control period

    def __init__(
        self,
        world: str | Path | World = DEFAULT_WORLD,
        render_mode: str | None = None,
        backend: str = "sim",
        robot_options: Mapping[str, Any] | None = None,
        noise: str | NoiseLevel = NoiseLevel.NONE,
        trainer: TrainerConfig = DEFAULT_TRAINER,
        speed_mps: float = AgentConfig().speed_mps,
        depth_scale_m: float = LearnerConfig().depth_scale_m,
        reward: str = "paper",
        navigation: NavigationReward | None = None,
        observation: str = "situation",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if not depth_scale_m > 0:
            raise ValueError(f"depth_scale_m: expected > 0 [m], got {depth_scale_m!r}")
        try:
            noise = NoiseLevel(noise)
        except ValueError:
            raise ValueError(f"noise: expected one of {', '.join(NoiseLevel)}, got {noise!r}") from None
        if reward not in REWARDS:
            raise ValueError(f"reward: expected one of {', '.join(REWARDS)}, got {reward!r}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation: expected one of {', '.join(OBSERVATIONS)}, got {observation!r}")
        if navigation is not None and not reward.startswith("navigation"):
            raise ValueError(f"navigation: the navigation reward's constants, given with reward={reward!r}")
        self.reward: Reward = navigation if navigation is not None else REWARDS[reward]
        self.world = world if isinstance(world, World) else load_world(world)
        self.render_mode = render_mode
        self.depth_scale_m = float(depth_scale_m)
        options = dict(robot_options or {})
        if backend == hal.Backend.SIM:
            options.setdefault("world", self.world)
            options.setdefault("noise", noise.noise())
        config = AgentConfig(speed_mps=speed_mps)
        self.robot: Robot = hal.make_robot(backend, **options)
        try:  # the speed is checked against the robot's limit, which only the robot knows
            self.agent = Agent(self.robot, self.world, trainer=trainer, config=config)
        except BaseException:
            self.robot.close()
            raise
        spec = self.robot.spec
        self.metadata = {**self.metadata, "render_fps": 1.0 / spec.control_period_s}
        self.turn_rate_limit = spec.max_turn_rate_rps  # [rad/s]
        make_observer = OBSERVATIONS[observation]
        self.observer = make_observer(spec.sonar_max_range_m, self.world.arena, self.depth_scale_m)
        self.observation_space = self.observer.space
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._previous_action = 0.0  # the last step's action, a fraction of the limit
        self.episode: Episode | None = None
        self.trial: Trial | None = None  # the last finished episode, as the trial loop records it
        self._shortest: dict[Pose, float] = {}

    # -- the observation -------------------------------------------------------------------------
    @property
    def observation(self) -> Observation:
        """The robot's latest ``Observation`` (depths, estimated pose, goal angle), for a base
        controller such as the bias component (``trc.envs.residual``)."""
        if self.episode is None or self.episode.obs is None:
            raise RuntimeError("GoalReachingEnv: no observation yet: call reset first")
        return self.episode.obs

    def observe(self, obs: Observation) -> npt.NDArray[np.float32]:
        """The agent's observation of ``obs`` (float32, in the observation space)."""
        return self.observer(obs, self._previous_action)

    # -- Gymnasium API -----------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        start = _start_of(options.pop("start", None), self.world)
        robot_seed = _robot_seed(options.pop("robot_seed", None))
        if options:
            raise ValueError(f"reset: options: expected 'start' or 'robot_seed', got {sorted(options)[0]!r}")
        if robot_seed is None:
            robot_seed = seed if seed is not None else int(self.np_random.integers(2**63))
        self.trial = None
        self._previous_action = 0.0
        self.episode = self.agent.begin(start, seed=int(robot_seed))
        if self.episode.obs is None:
            raise hal.HardwareTimeout(f"reset: the robot did not answer: {self.episode.aborted_by}")
        return self.observe(self.episode.obs), {"outcome": Outcome.RUNNING.value, "steps": 0}

    def step(
        self, action: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]:
        episode = self.episode
        if episode is None or episode.outcome.terminal:
            raise RuntimeError("GoalReachingEnv.step: the episode has ended (or not begun): call reset")
        a = np.asarray(action if _is_number(action) else np.nan, dtype=np.float64).reshape(-1)
        if a.shape != (1,) or not math.isfinite(a[0]):
            raise ValueError(f"step: action: expected one finite number in [-1, 1], got {action!r}")
        fraction = min(max(float(a[0]), -1.0), 1.0)
        before = episode.obs
        assert before is not None
        paper_r = self.agent.advance(episode, fraction * self.turn_rate_limit)
        if episode.outcome is Outcome.ABORTED:  # nothing was sensed: the reward of a step not taken
            reward = 0.0
        else:
            assert episode.obs is not None
            reward = self.reward(before, episode.obs, episode.outcome, paper_r)
        self._previous_action = fraction
        info: dict[str, Any] = {"outcome": episode.outcome.value, "steps": episode.steps, "paper_r": paper_r}
        if episode.outcome.terminal:
            info.update(self._final_info(episode))
        assert episode.obs is not None
        return (
            self.observe(episode.obs),
            reward,
            episode.outcome in TERMINATED,
            episode.outcome in (Outcome.STEP_LIMIT, Outcome.ABORTED),
            info,
        )

    def render(self) -> npt.NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array":
            return None
        if self.robot.closed:  # as reset and step say it, not the simulator's own error
            raise hal.RobotClosedError(f"{type(self.robot).__name__}: the robot is closed")
        from trc.worlds.drawing import draw_path, draw_robot, plt, world_axes

        fig, ax = world_axes(self.world, size=5.0)
        try:
            episode = self.episode
            if episode is not None:
                path = episode.true_path if episode.true_path is not None else episode.est_path
                draw_path(ax, path, color="tab:blue", lw=1.5)
                truth = self.robot.true_pose()
                draw_robot(ax, truth if truth is not None else Pose(*episode.est_path[-1]))
                ax.set_title(f"{self.world.name}: step {episode.steps}, {episode.outcome.value}")
            fig.canvas.draw()
            return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()  # type: ignore[attr-defined]
        finally:
            plt.close(fig)

    def close(self) -> None:
        self.robot.close()
        super().close()

    # -- helpers -------------------------------------------------------------------------------------
    def shortest_path_m(self, start: Pose) -> float:
        """The planner's shortest path from ``start`` to the goal disc [m] (inf: none), once per start."""
        if start not in self._shortest:
            from trc.worlds.planning import shortest_path

            self._shortest[start] = shortest_path(self.world, start).length_m
        return self._shortest[start]

    def _final_info(self, episode: Episode) -> dict[str, Any]:
        from trc.worlds.planning import path_efficiency

        self.trial = trial = self.agent.finish(None, episode)
        shortest = self.shortest_path_m(episode.start)
        reached = trial.outcome is Outcome.GOAL
        return {
            "total_reinforcement": trial.total_reinforcement,
            "path_length_m": trial.path_length_m,
            "shortest_path_m": shortest if math.isfinite(shortest) else None,
            "path_efficiency": path_efficiency(shortest, trial.path_length_m, reached=reached),
        }


def _is_number(action: object) -> bool:
    """Whether ``action`` is numbers (a real number, or an array or a sequence of them): a
    string such as "0.5", a bool or an object is not, though numpy would read some of them as one."""
    if isinstance(action, bool | str | bytes):
        return False
    try:
        kind = np.asarray(action).dtype.kind
    except (TypeError, ValueError):
        return False
    return kind in "fiu"


def _start_of(value: Sequence[float] | None, world: World) -> Pose:
    """The episode's start from ``reset``'s option ``start``: home, or [x, y, heading_deg] in the
    units of a world file's starts, checked as they are (``World.start_problem``)."""
    if value is None:
        return world.home
    if isinstance(value, Pose):
        raise ValueError(
            "reset: options: start: expected [x, y, heading_deg] as a world file's starts give them, "
            f"got a Pose (heading in radians): pass [{value.x:g}, {value.y:g}, {value.heading_deg:g}]"
        )
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray) or len(value) != 3:
        raise ValueError(f"reset: options: start: expected [x, y, heading_deg], got {value!r}")
    try:
        x, y, heading = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"reset: options: start: expected [x, y, heading_deg], got {value!r}") from None
    return world.pose(x, y, heading, field="reset: options: start", start=True)


def _robot_seed(value: object) -> int | None:
    """``reset``'s option ``robot_seed``: ``None`` or an integer >= 0 (numpy's and Python's
    integers; a float, a bool or a string is refused, not rounded)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ValueError(f"reset: options: robot_seed: expected an integer >= 0, got {value!r}")
    return int(value)
