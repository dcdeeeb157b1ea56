"""The environment's rewards, each a small named option (``REWARDS``, ``GoalReachingEnv(reward=...)``).

- ``"paper"``: the paper's trainer, r = f1 + f2 (eqs. 4-5), never positive, nothing for
  arriving. A trial's costs stop when it ends, so the best return of this reward is often a
  crash (``docs/envs.md`` gives an example). It is what the paper's learner is trained with (which
  does not maximise the return: it keeps the prototypes of trials that reached the goal), not a
  reward to give a return-maximising agent.
- ``"navigation"``: the reward of mapless navigation from sparse range readings (Tai, Paolo and
  Liu 2017): ``NavigationReward``'s bonus on arrival, its penalty on a collision and on a virtual
  collision, a small cost every other period, and the progress towards the goal (from the
  estimated pose) as potential-based shaping (Ng, Harada and Russell 1999) for an agent of
  discount gamma: F = gamma Phi(s') - Phi(s) with the potential Phi = -gain d, and Phi = 0 once
  the episode has ended. An episode's discounted shaping sums to -Phi(s(0)) = gain d(0) whatever
  its path, so it changes how fast the agent learns, not which policy is best for it; and a crash
  returns less than any arrival (``NavigationReward.crash_below_arrival``).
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
    """The navigation reward (Tai, Paolo and Liu 2017), its progress as potential-based shaping
    for an agent of discount ``discount`` (see the module's docstring), its constants with units."""

    arrival_bonus: float = 10.0  # r at the goal, besides the shaping [1]
    collision_penalty: float = -10.0  # r on a collision or a virtual collision, besides the shaping [1]
    progress_gain: float = 2.0  # the potential's slope, Phi = -gain d [1/m]
    step_cost: float = 0.01  # subtracted every other period [1]
    discount: float = 0.99  # gamma of the agent the shaping is for (SB3's default) [1]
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
        if not (math.isfinite(self.discount) and 0 < self.discount <= 1):
            raise ValueError(f"NavigationReward.discount: expected a number in (0, 1], got {self.discount!r}")

    def potential(self, obs: Observation) -> float:
        """Phi(s) = -gain d: the closer the goal, the higher."""
        return -self.progress_gain * obs.goal_distance

    def __call__(self, before: Observation, after: Observation, outcome: Outcome, paper_r: float) -> float:
        ended = outcome in (Outcome.GOAL, Outcome.COLLISION, Outcome.VIRTUAL_COLLISION)
        shaping = (0.0 if ended else self.discount * self.potential(after)) - self.potential(before)
        if outcome is Outcome.GOAL:
            return self.arrival_bonus + shaping
        if ended:
            return self.collision_penalty + shaping
        return shaping - self.step_cost  # a step limit truncates: the episode goes on from there

    def crash_below_arrival(self, max_steps: int) -> bool:
        """Whether, for the agent of this discount, every crash returns less than every arrival in
        episodes of at most ``max_steps`` periods from the same start. The shaping adds the same
        -Phi(s(0)) to both, so the question is the rest's: the step costs until the last period,
        then the penalty or the bonus, discounted; the best crash against the worst arrival."""
        g, c = self.discount, self.step_cost
        crash, arrival = -math.inf, math.inf
        costs = 0.0  # the discounted step costs of the periods before the last
        for t in range(max_steps):  # the last period is period t
            crash = max(crash, costs + g**t * self.collision_penalty)
            arrival = min(arrival, costs + g**t * self.arrival_bonus)
            costs -= c * g**t
        return crash < arrival


REWARDS: dict[str, Reward] = {"paper": PaperReward(), "navigation": NavigationReward()}
