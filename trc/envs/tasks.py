"""The environment's rewards and observations, each a small named option (in the manner of
highway-env's observation types): ``REWARDS`` and ``OBSERVATIONS`` by name.

Rewards (``GoalReachingEnv(reward=...)``):

- ``"paper"``: the paper's trainer, r = f1 + f2 (eqs. 4-5), never positive, nothing for
  arriving. A trial's costs stop when it ends, so the best return of this reward is often a
  crash: on ``paper.toml`` driving straight into the box scores R = -7.6 in 22 steps, the bias's
  path to the goal -27.5. It is what the paper's learner is trained with (which does not
  maximise the return: it keeps the prototypes of trials that reached the goal), not a reward to
  give a return-maximising agent.
- ``"navigation"``: the reward of mapless navigation from sparse range readings (Tai, Paolo and
  Liu 2017): ``NavigationReward``'s bonus on arrival, its penalty on a collision and on a virtual
  collision, otherwise ``progress_gain`` times the progress d(t-1) - d(t) towards the goal (from
  the estimated pose) less a small cost per period. The progress terms of an episode sum to
  d(0) - d(T) whatever the path (potential-based shaping, Ng, Harada and Russell 1999, with
  potential -gain d): they change how fast an agent learns, not which policy is best, and a crash
  scores below any arrival (``NavigationReward.crash_below_arrival``).

Observations (``GoalReachingEnv(observation=...)``):

- ``"situation"``: eq. 3's situation as the paper's learner sees it (nine numbers: depths / 6 m,
  heading as (cos, sin) / pi, position / arena size).
- ``"navigation"``: what a mapless-navigation agent is given, each scaled to [-1, 1]: the five
  region depths (2 D / time-out - 1), the goal's distance (2 d / the arena's diagonal - 1) and
  angle (theta / pi) from the estimated pose, and the previous action (the turn rate as a
  fraction of the limit). Eight numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from trc.method.learner.rules import situation
from trc.method.trainer import Outcome

if TYPE_CHECKING:
    from trc.method.observation import Observation

Obs = npt.NDArray[np.float32]
POSITION_MARGIN = 0.5  # the estimated position's bound beyond the arena, in arena sizes [1]


# -- rewards --------------------------------------------------------------------------------------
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


# -- observations ----------------------------------------------------------------------------------
class ObservationType(Protocol):
    """What the agent sees: its ``space``, and the observation of the robot's latest
    ``Observation`` with the previous action (a fraction of the turn-rate limit, in [-1, 1])."""

    name: str
    space: spaces.Box

    def __call__(self, obs: Observation, previous_action: float) -> Obs: ...


class SituationObservation:
    """Eq. 3's situation (``trc.method.learner.rules.situation``), nine float32 numbers (see the module's
    docstring): the five region depths / ``depth_scale_m`` in [0, time-out / depth_scale_m], the
    estimated heading as (cos, sin) / pi, the estimated position / arena size, bounded by [-0.5,
    1.5] (half an arena beyond each wall, where the true centre never goes) and clipped there."""

    name = "situation"

    def __init__(self, max_range_m: float, arena: tuple[float, float], depth_scale_m: float) -> None:
        self.arena, self.depth_scale_m = arena, depth_scale_m
        depth_hi = max_range_m / depth_scale_m
        low = np.array([0.0] * 5 + [-1 / math.pi] * 2 + [-POSITION_MARGIN] * 2, dtype=np.float32)
        high = np.array([depth_hi] * 5 + [1 / math.pi] * 2 + [1 + POSITION_MARGIN] * 2, dtype=np.float32)
        self.space = spaces.Box(low, high, dtype=np.float32)

    def __call__(self, obs: Observation, previous_action: float) -> Obs:
        p = obs.pose
        x = situation(obs.depths, p.theta, p.x, p.y, self.arena, self.depth_scale_m).astype(np.float32)
        return np.clip(x, self.space.low, self.space.high)


class NavigationObservation:
    """Depths, the goal's distance and angle, and the previous action, each in [-1, 1] (see the
    module's docstring)."""

    name = "navigation"

    def __init__(self, max_range_m: float, arena: tuple[float, float], depth_scale_m: float) -> None:
        self.max_range_m, self.diagonal_m = max_range_m, math.hypot(*arena)
        self.space = spaces.Box(-1.0, 1.0, shape=(8,), dtype=np.float32)

    def __call__(self, obs: Observation, previous_action: float) -> Obs:
        x = np.empty(8, dtype=np.float64)
        x[:5] = 2.0 * np.asarray(obs.depths, dtype=float) / self.max_range_m - 1.0
        x[5] = 2.0 * obs.goal_distance / self.diagonal_m - 1.0
        x[6] = obs.theta / math.pi
        x[7] = previous_action
        return np.clip(x, -1.0, 1.0).astype(np.float32)


#: The observation types by name, each made from the sonars' time-out [m], the arena [m] and the
#: situation's depth scale [m].
OBSERVATIONS: dict[str, type[SituationObservation] | type[NavigationObservation]] = {
    "situation": SituationObservation,
    "navigation": NavigationObservation,
}


# -- success ------------------------------------------------------------------------------------------
STEADY_WINDOW = 20  # episodes (trials) a steady success is judged over [1]
STEADY_SHARE = 0.9  # the share of them that reached the goal [1]


def steady_at(
    successes: list[int] | list[bool], window: int = STEADY_WINDOW, share: float = STEADY_SHARE
) -> int | None:
    """The first episode count n at which at least ``share`` of episodes n - window + 1 ... n
    reached the goal (a steady success), or ``None`` where none did."""
    run = 0
    for n, s in enumerate(successes, start=1):
        run += int(bool(s))
        if n > window:
            run -= int(bool(successes[n - window - 1]))
        if n >= window and run >= share * window:
            return n
    return None


def steady_now(
    successes: Sequence[int] | Sequence[bool], window: int = STEADY_WINDOW, share: float = STEADY_SHARE
) -> bool:
    """Whether the last ``window`` episodes make a steady success (``steady_at``'s rule): the
    check after each episode of a run that stops at its first steady success."""
    return steady_at(list(successes[-window:]), window, share) is not None
