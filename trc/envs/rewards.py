"""The environment's rewards, each a small named option (``REWARDS``, ``GoalReachingEnv(reward=...)``).

- ``"paper"``: the paper's trainer, r = f1 + f2 (eqs. 4-5), never positive, nothing for
  arriving. A trial's costs stop when it ends, so the best return of this reward is often a
  crash (``docs/envs.md`` gives an example). It is what the paper's learner is trained with (which
  does not maximise the return: it keeps the prototypes of trials that reached the goal), not a
  reward to give a return-maximising agent.
- ``"navigation"``: the reward of mapless navigation from sparse range readings (Tai, Paolo and
  Liu 2017): ``NavigationReward``'s bonus on arrival, its penalty on a collision and on a virtual
  collision, otherwise ``progress_gain`` times the progress d(t-1) - d(t) towards the goal (from
  the estimated pose) less a small cost per period. The progress terms of an episode sum to
  d(0) - d(T) whatever the path (potential-based shaping, Ng, Harada and Russell 1999, with
  potential -gain d): they change how fast an agent learns, not which policy is best, and a crash
  scores below any arrival (``NavigationReward.crash_below_arrival``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from trc.method.observation import Observation
from trc.method.trainer import Outcome


class Reward(Protocol):
    """The reward of a step from ``before`` to ``after`` that ended in ``outcome``; ``paper_r``
    is the trainer's r of the step (eqs. 4-5)."""

    @property
    def name(self) -> str: ...

    def __call__(
        self, before: Observation, after: Observation, outcome: Outcome, paper_r: float
    ) -> float: ...


@dataclass(frozen=True)
class PaperReward:
    """The paper's trainer, r = f1 + f2 (see the module's docstring)."""

    name: str = "paper"

    def __call__(self, before: Observation, after: Observation, outcome: Outcome, paper_r: float) -> float:
        return paper_r


@dataclass(frozen=True)
class NavigationReward:
    """The navigation reward (Tai, Paolo and Liu 2017), its constants with their units."""

    arrival_bonus: float = 10.0  # r at the goal [1]
    collision_penalty: float = -10.0  # r on a collision or a virtual collision [1]
    progress_gain: float = 2.0  # r per metre of progress d(t-1) - d(t) towards the goal [1/m]
    step_cost: float = 0.01  # subtracted every other period [1]
    name: str = "navigation"

    def __post_init__(self) -> None:
        for field_name in ("arrival_bonus", "progress_gain", "step_cost"):
            value = getattr(self, field_name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(
                    f"NavigationReward.{field_name}: expected a finite number >= 0, got {value!r}"
                )
        if not (math.isfinite(self.collision_penalty) and self.collision_penalty <= 0):
            raise ValueError(
                "NavigationReward.collision_penalty: expected a finite number <= 0, got "
                f"{self.collision_penalty!r}"
            )

    def __call__(self, before: Observation, after: Observation, outcome: Outcome, paper_r: float) -> float:
        if outcome is Outcome.GOAL:
            return self.arrival_bonus
        if outcome in (Outcome.COLLISION, Outcome.VIRTUAL_COLLISION):
            return self.collision_penalty
        return self.progress_gain * (before.goal_distance - after.goal_distance) - self.step_cost

    def crash_below_arrival(
        self, start_distance_m: float, goal_radius_m: float, max_steps: int, step_m: float
    ) -> bool:
        """Whether every crash returns less than every arrival, from a start ``start_distance_m``
        from the goal with episodes of at most ``max_steps`` periods of at most ``step_m`` each
        (undiscounted). The last step pays its penalty or bonus in place of its progress: a crash
        returns at most gain d0 + penalty (the progress before it is at most d0), an arrival at
        least gain (d0 - goal radius - step_m) - the step costs + bonus (the progress before its
        last step, which starts at most ``step_m`` outside the goal's radius)."""
        crash = self.progress_gain * start_distance_m + self.collision_penalty
        arrival = (
            self.progress_gain * (start_distance_m - goal_radius_m - step_m)
            - self.step_cost * max_steps
            + self.arrival_bonus
        )
        return crash < arrival


REWARDS: dict[str, Reward] = {"paper": PaperReward(), "navigation": NavigationReward()}
