"""What the learner sees (eq. 3's situation, ``LearnerConfig.situation``): each alternative a small
object chosen by name, which makes the situation vector of an observation.

- ``"paper"`` (the preset ``paper``'s): eq. 3, the five depths / ``depth_scale_m``, the heading as
  (cos theta, sin theta) / pi and the position / the arena's size (``rules.situation``): nine numbers.
- ``"plan"`` (the default): eq. 3 and the direction the bias steers towards, its bearing psi in the
  world's frame as (cos psi, sin psi) ``plan_weight`` / pi: eleven numbers. With a bias that plans
  on the robot's own map (``trc.method.map.bias.MapBias``, anything with ``waypoint(pose)``) psi
  points at its waypoint, so a plan the map has changed makes a novel situation where the depths,
  the heading and the position are as they were, and the bias is asked there (eq. 7, the distance-
  driven neuron). With a bias that plans nothing (the paper's) it is eq. 3 alone, nine numbers: the
  goal's bearing would be a function of the position. The bearing, not the angle from the heading:
  turning the robot changes the heading, which eq. 3 has already; the bearing changes where the plan
  does. A weight of 0.5 makes a change of the bearing of about 25 degrees novel by itself at Σ =
  0.005 ((2 sin(psi / 2) 0.5 / pi)^2 = Σ), and a plan turned round (180 degrees) 20 Σ away.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from hal import Pose
from trc.method.learner.rules import N_INPUTS, situation
from trc.method.observation import Array, Observation

Waypoint = Callable[[Pose], tuple[float, float]]  # where a bias steers from a pose [m]


class Situation(Protocol):
    """The situation vector of an observation."""

    size: int  # its numbers

    def __call__(self, obs: Observation) -> Array: ...


class PaperSituation:
    """Eq. 3 (``rules.situation``)."""

    size = N_INPUTS

    def __init__(self, arena: tuple[float, float], depth_scale_m: float) -> None:
        self.arena, self.depth_scale_m = arena, depth_scale_m

    def __call__(self, obs: Observation) -> Array:
        p = obs.pose
        return situation(obs.depths, p.theta, p.x, p.y, self.arena, self.depth_scale_m)


class PlanSituation:
    """Eq. 3 and the bearing psi of the bias's waypoint (``waypoint``) as (cos psi, sin psi)
    ``weight`` / pi."""

    size = N_INPUTS + 2

    def __init__(
        self, arena: tuple[float, float], depth_scale_m: float, weight: float, waypoint: Waypoint
    ) -> None:
        self.eq3 = PaperSituation(arena, depth_scale_m)
        self.weight, self.waypoint = weight, waypoint

    def bearing(self, obs: Observation) -> float:
        """psi [rad]: the bearing from the estimated position to where the bias steers."""
        p = obs.pose
        wx, wy = self.waypoint(p)
        return math.atan2(wy - p.y, wx - p.x)

    def __call__(self, obs: Observation) -> Array:
        psi = self.bearing(obs)
        k = self.weight / math.pi
        return np.concatenate([self.eq3(obs), (k * math.cos(psi), k * math.sin(psi))])


class SituationSettings(Protocol):
    """What the situations read of the learner's settings (``LearnerConfig``)."""

    @property
    def depth_scale_m(self) -> float: ...

    @property
    def plan_weight(self) -> float: ...


#: The situations by name (``LearnerConfig.situation``), each made from the arena [m], the
#: learner's settings and the bias's waypoint from a pose (``None`` for a bias that plans nothing).
SITUATIONS: dict[str, Callable[[tuple[float, float], SituationSettings, Waypoint | None], Situation]] = {
    "paper": lambda arena, cfg, waypoint: PaperSituation(arena, cfg.depth_scale_m),
    "plan": lambda arena, cfg, waypoint: (
        PaperSituation(arena, cfg.depth_scale_m)
        if waypoint is None
        else PlanSituation(arena, cfg.depth_scale_m, cfg.plan_weight, waypoint)
    ),
}


def situation_size(name: str, plans: bool) -> int:
    """The numbers of the situation ``name`` for a bias that ``plans`` (has a waypoint) or not (a
    checkpoint's centres have as many)."""
    waypoint = (lambda pose: (0.0, 0.0)) if plans else None
    return SITUATIONS[name]((1.0, 1.0), _Sizing(), waypoint).size


class _Sizing:
    depth_scale_m = 1.0
    plan_weight = 1.0
