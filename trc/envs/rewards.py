"""The environment's rewards, each a small named option (``REWARDS``, ``GoalReachingEnv(reward=...)``).

- ``"paper"``: the paper's trainer, r = f1 + f2 (eqs. 4-5), never positive, nothing for
  arriving. A trial's costs stop when it ends, so the best return of this reward is often a
  crash (``docs/envs.md`` gives an example). It is what the paper's learner is trained with (which
  does not maximise the return: it keeps the prototypes of trials that reached the goal), not a
  reward to give a return-maximising agent.
- ``"navigation"``: the reward of mapless navigation from sparse range readings (Tai, Paolo and
  Liu 2017), as they give it: ``NavigationReward``'s bonus on arrival, its penalty on a collision
  and on a virtual collision, otherwise ``progress_gain`` times the progress d(t-1) - d(t)
  towards the goal (from the estimated pose) less a small cost per period. It is not
  potential-based shaping: for an agent that discounts, the progress terms do not telescope (an
  approach then a retreat pays), and the last step pays the bonus or the penalty in place of its
  progress; so it may change which policy is best, and a crash can return more than an arrival
  (``NavigationReward.crash_below_arrival`` says when that cannot happen).
- ``"navigation-potential"``: the same bonus, penalty and cost, the progress as potential-based
  shaping (Ng, Harada and Russell 1999) for an agent of discount gamma: gamma Phi(s') - Phi(s)
  with Phi = -gain d and Phi = 0 once the episode has ended. An episode's discounted shaping sums
  to gain d(0) whatever its path, so it leaves the best policy as it is; but the step that ends an
  episode far from the goal pays back the potential (a crash at 8 m: -10 + 16), which an agent
  learns long before it learns what lies beyond: TD3 learnt to crash with it on the development
  worlds where it learnt to arrive with ``"navigation"`` (``docs/envs.md``).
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
    """The navigation reward (Tai, Paolo and Liu 2017), its constants with their units; with
    ``shaping="potential"`` its progress as potential-based shaping for an agent of discount
    ``discount`` (see the module's docstring)."""

    arrival_bonus: float = 10.0  # r at the goal [1]
    collision_penalty: float = -10.0  # r on a collision or a virtual collision [1]
    progress_gain: float = 2.0  # r per metre of progress towards the goal, the potential's slope [1/m]
    step_cost: float = 0.01  # subtracted every other period [1]
    shaping: str = "difference"  # the progress: "difference" (Tai et al.'s) or "potential"
    discount: float = 0.99  # gamma of the agent (SB3's default), for "potential" and the bound [1]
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
        if self.shaping not in ("difference", "potential"):
            raise ValueError(
                f"NavigationReward.shaping: expected difference or potential, got {self.shaping!r}"
            )
        if not (math.isfinite(self.discount) and 0 < self.discount <= 1):
            raise ValueError(f"NavigationReward.discount: expected a number in (0, 1], got {self.discount!r}")

    def potential(self, obs: Observation) -> float:
        """Phi(s) = -gain d: the closer the goal, the higher."""
        return -self.progress_gain * obs.goal_distance

    def __call__(self, before: Observation, after: Observation, outcome: Outcome, paper_r: float) -> float:
        ended = outcome in (Outcome.GOAL, Outcome.COLLISION, Outcome.VIRTUAL_COLLISION)
        end = self.arrival_bonus if outcome is Outcome.GOAL else self.collision_penalty
        if self.shaping == "difference":  # the last step pays the bonus or penalty, not its progress
            if ended:
                return end
            return self.progress_gain * (before.goal_distance - after.goal_distance) - self.step_cost
        shaping = (0.0 if ended else self.discount * self.potential(after)) - self.potential(before)
        return end + shaping if ended else shaping - self.step_cost  # a step limit truncates: it goes on

    def crash_below_arrival(
        self, max_steps: int, step_m: float, start_distance_m: float, goal_radius_m: float
    ) -> bool:
        """Whether, for the agent of this discount, every crash returns less than every arrival in
        episodes of at most ``max_steps`` periods of at most ``step_m`` [m] each, from a start
        ``start_distance_m`` from a goal of radius ``goal_radius_m``.

        With ``"potential"`` shaping the shaping adds the same -Phi(s(0)) to both, so the question is
        the rest's: the step costs until the last period, then the penalty or the bonus. With
        ``"difference"`` and no discount the progress before the last period telescopes: a crash
        returns at most gain d(0) + penalty, an arrival at least gain (d(0) - radius - step_m) - the
        step costs + bonus. With ``"difference"`` and a discount it does not: each period before the
        last pays between -(gain step_m + cost) and gain step_m - cost (an approach then a retreat
        pays), so the bound takes the best crash's progress at the most and the worst arrival's at
        the least, and seldom holds."""
        g, c = self.discount, self.step_cost
        if self.shaping == "difference" and g == 1.0:
            crash_most = self.progress_gain * start_distance_m + self.collision_penalty
            arrival_least = (
                self.progress_gain * (start_distance_m - goal_radius_m - step_m)
                - c * max_steps
                + self.arrival_bonus
            )
            return crash_most < arrival_least
        most = self.progress_gain * step_m if self.shaping == "difference" else 0.0
        crash, arrival = -math.inf, math.inf
        best = worst = 0.0  # the discounted returns of the periods before the last
        for t in range(max_steps):  # the last period is period t
            crash = max(crash, best + g**t * self.collision_penalty)
            arrival = min(arrival, worst + g**t * self.arrival_bonus)
            best += g**t * (most - c)
            worst -= g**t * (most + c)
        return crash < arrival


REWARDS: dict[str, Reward] = {
    "paper": PaperReward(),
    "navigation": NavigationReward(),
    "navigation-potential": NavigationReward(shaping="potential", name="navigation-potential"),
}
