"""The trainer (the paper's section 3.1, eqs. 4-5) and the outcome of each step.

The immediate reinforcement is r = f1 + f2, never positive:

- f1 (eq. 4) teaches keeping away from obstacles: -3 on a collision (a bumper pressed);
  -D_n / min_j D'_j when the nearest region depth is below the close threshold (D' = D / the
  sonar time-out, so D' is in [0, 1]); 0 otherwise. The close penalty is capped at the
  collision penalty, since D' -> 0 would make it unbounded.
- f2 (eq. 5) teaches approaching the goal: -|theta| / Theta while |theta| <= Theta, else -3,
  and the trial ends as a virtual collision.

D_n: at contact the nearest sonar reads about 0.05 m (D' = 0.025), so D_n = 0.075 makes the
close penalty about -3 there; at the 0.5 m threshold it is -0.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import numpy.typing as npt


class Outcome(StrEnum):
    """How a step left the trial."""

    RUNNING = "running"
    GOAL = "goal"
    COLLISION = "collision"
    VIRTUAL_COLLISION = "virtual_collision"
    STEP_LIMIT = "step_limit"
    ABORTED = "aborted"  # the hardware stopped answering; the learner is not updated

    @property
    def terminal(self) -> bool:
        return self is not Outcome.RUNNING


@dataclass(frozen=True)
class TrainerConfig:
    """Parameters of the trainer, with the paper's symbols."""

    collision_penalty: float = 3.0  # f1 on collision and f2 beyond Theta (the paper's 3) [1]
    close_threshold_m: float = 0.5  # nearest depth below which f1 penalizes closeness [m]
    d_n: float = 0.075  # D_n, proportional constant of the close penalty [1]
    theta_max_rad: float = math.radians(120.0)  # Theta, the allowed goal angle [rad]
    max_range_m: float = 2.0  # sonar time-out, normalizes D' = D / max_range [m]
    max_steps: int = 300  # control periods before a trial ends at the step limit

    def __post_init__(self) -> None:
        positive = ("collision_penalty", "close_threshold_m", "d_n", "theta_max_rad", "max_range_m")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"TrainerConfig.{name}: expected > 0, got {getattr(self, name)!r}")
        if not 0 < self.theta_max_rad <= math.pi:
            raise ValueError(f"TrainerConfig.theta_max_rad: expected in (0, pi], got {self.theta_max_rad}")
        if self.max_steps < 1:
            raise ValueError(f"TrainerConfig.max_steps: expected >= 1, got {self.max_steps}")


DEFAULT_TRAINER = TrainerConfig()


def f1_obstacles(
    depths: npt.NDArray[np.float64], collided: bool, cfg: TrainerConfig = DEFAULT_TRAINER
) -> float:
    """Eq. 4: -3 on collision, -D_n / min_j D'_j when close, else 0."""
    if collided:
        return -cfg.collision_penalty
    nearest = float(depths.min())
    if nearest < cfg.close_threshold_m:
        d_prime = max(nearest / cfg.max_range_m, 1e-9)
        return max(-cfg.d_n / d_prime, -cfg.collision_penalty)
    return 0.0


def f2_goal(theta: float, cfg: TrainerConfig = DEFAULT_TRAINER) -> float:
    """Eq. 5: -|theta| / Theta inside +-Theta, else -3."""
    if abs(theta) <= cfg.theta_max_rad:
        return -abs(theta) / cfg.theta_max_rad
    return -cfg.collision_penalty


def reinforcement(
    depths: npt.NDArray[np.float64], collided: bool, theta: float, cfg: TrainerConfig = DEFAULT_TRAINER
) -> float:
    """r = f1 + f2."""
    return f1_obstacles(depths, collided, cfg) + f2_goal(theta, cfg)


def total_reinforcement(rewards: npt.ArrayLike) -> float:
    """Eq. 14: R = sum_t r(t) over a trial."""
    return float(np.sum(rewards))


def outcome(
    collided: bool,
    theta: float,
    goal_distance_m: float,
    goal_radius_m: float,
    step: int,
    cfg: TrainerConfig = DEFAULT_TRAINER,
) -> Outcome:
    """How the trial stands after ``step`` control periods (1 after the first move).

    A collision outranks reaching the goal, which outranks a virtual collision and the limit.
    ``goal_distance_m`` is measured from the estimated position.
    """
    if collided:
        return Outcome.COLLISION
    if goal_distance_m <= goal_radius_m:
        return Outcome.GOAL
    if abs(theta) > cfg.theta_max_rad:
        return Outcome.VIRTUAL_COLLISION
    if step >= cfg.max_steps:
        return Outcome.STEP_LIMIT
    return Outcome.RUNNING
