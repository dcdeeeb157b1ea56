"""What the environment's agent sees, each a small named option in the manner of highway-env's
observation types (``OBSERVATIONS``, ``GoalReachingEnv(observation=...)``).

- ``"situation"``: eq. 3's situation as the paper's learner sees it (nine numbers: depths / 6 m,
  heading as (cos, sin) / pi, position / arena size).
- ``"navigation"``: what a mapless-navigation agent is given, each scaled to [-1, 1]: the five
  region depths (2 D / time-out - 1), the goal's distance (2 d / the arena's diagonal - 1) and
  angle (theta / pi) from the estimated pose, and the previous action (the turn rate as a
  fraction of the limit). Eight numbers.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from trc.method.learner.rules import situation
from trc.method.observation import Observation

Obs = npt.NDArray[np.float32]
POSITION_MARGIN = 0.5  # the estimated position's bound beyond the arena, in arena sizes [1]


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
