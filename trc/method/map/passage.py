"""How the map bias's obstacle avoidance treats the way to its waypoint (``MapConfig.passage``):
each alternative a small object chosen by name, which gives the fuzzy rules their region depths
and settings for one control period.

- ``"none"``: the avoidance as the paper has it, on the region depths the sonars give.
- ``"corridor"`` (the default): only the echoes within ``corridor_m`` of the straight way to the
  waypoint press (``corridor_ranges``), so the sides of a passage the plan runs through do not
  turn the robot away from it. Where the plan narrowed its clearance to pass (``PlannerConfig.
  least_clearance_m``), the corridor narrows by as much: the avoidance matches the plan.
- ``"clear"``: the avoidance's desirability d_a lowered to ``clear_d_a`` while the map shows that
  way clear of obstacles by the clearance.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from hal import Pose, RobotSpec
from trc.method.bias import BiasConfig
from trc.method.map.grid import to_world
from trc.method.map.planner import Plan
from trc.method.observation import Array, Observation
from trc.method.regions import region_depths, region_masks


class Passage(Protocol):
    def __call__(self, obs: Observation, waypoint: tuple[float, float]) -> tuple[Array, BiasConfig]:
        """The region depths (5,) [m] and the fuzzy settings the rules take at ``obs``, steering
        to ``waypoint`` [m]."""
        ...


class AsSensed:
    """The region depths as sensed, the fuzzy settings as given."""

    def __init__(self, cfg: BiasConfig) -> None:
        self.cfg = cfg

    def __call__(self, obs: Observation, waypoint: tuple[float, float]) -> tuple[Array, BiasConfig]:
        return obs.depths, self.cfg


class Corridor:
    """The region depths of only the echoes within ``half_width_m`` of the way to the waypoint
    (``corridor_ranges``); as sensed where the observation keeps no reading. With ``plan`` (the
    plan from a pose) and ``clearance_m`` (the clearance the plan keeps where it can), the half
    width narrows by what the plan in use gave up of that clearance."""

    def __init__(
        self,
        cfg: BiasConfig,
        spec: RobotSpec,
        half_width_m: float,
        plan: Callable[[Pose], Plan] | None = None,
        clearance_m: float = 0.0,
    ) -> None:
        self.cfg, self.spec, self.half_width_m = cfg, spec, half_width_m
        self.plan, self.clearance_m = plan, clearance_m
        self._masks = region_masks(spec)

    def half_width(self, pose: Pose) -> float:
        """The corridor's half width at ``pose`` [m]."""
        if self.plan is None:
            return self.half_width_m
        narrowed = self.clearance_m - self.plan(pose).clearance_m
        return self.half_width_m - narrowed if narrowed > 0 else self.half_width_m

    def __call__(self, obs: Observation, waypoint: tuple[float, float]) -> tuple[Array, BiasConfig]:
        if obs.reading is None:
            return obs.depths, self.cfg
        half = self.half_width(obs.pose)
        ranges = corridor_ranges(self.spec, obs.pose, obs.reading.sonar_ranges, waypoint, half)
        return region_depths(ranges, self._masks), self.cfg


class ClearWay:
    """d_a lowered to ``d_a`` while the plan's costs show the way to the waypoint clear
    (``Plan.clear_between``); ``plan`` gives the plan from a pose."""

    def __init__(self, cfg: BiasConfig, d_a: float, plan: Callable[[Pose], Plan]) -> None:
        self.cfg, self.plan = cfg, plan
        self._clear_cfg = dataclasses.replace(cfg, d_a=d_a)

    def __call__(self, obs: Observation, waypoint: tuple[float, float]) -> tuple[Array, BiasConfig]:
        clear = self.plan(obs.pose).clear_between(obs.pose, waypoint)
        return obs.depths, self._clear_cfg if clear else self.cfg


@dataclass(frozen=True)
class PassageSettings:
    """What the passages read of the map bias's settings (``trc.method.map.bias.MapConfig``) [m]."""

    corridor_m: float
    clear_d_a: float
    clearance_m: float


#: The passages by name (``MapConfig.passage``), each made from the fuzzy settings, the robot's
#: spec, the map bias's settings and its plan from a pose.
PASSAGES: dict[str, Callable[[BiasConfig, RobotSpec, PassageSettings, Callable[[Pose], Plan]], Passage]] = {
    "none": lambda cfg, spec, settings, plan: AsSensed(cfg),
    "corridor": lambda cfg, spec, settings, plan: Corridor(
        cfg, spec, settings.corridor_m, plan, settings.clearance_m
    ),
    "clear": lambda cfg, spec, settings, plan: ClearWay(cfg, settings.clear_d_a, plan),
}


def corridor_ranges(
    spec: RobotSpec,
    pose: Pose,
    ranges: npt.ArrayLike,
    waypoint: tuple[float, float],
    half_width_m: float,
) -> Array:
    """The sonar ranges with every echo farther than ``half_width_m`` from the straight way
    between the robot's centre and ``waypoint`` read as the time-out (nothing there): what
    presses the avoidance is what lies on the way, not the sides of a passage it runs through.
    An echo near the robot is near the way's start, so it still presses."""
    z = np.asarray(ranges, dtype=float).copy()
    sx = np.array([o.x for o in spec.sonars])
    sy = np.array([o.y for o in spec.sonars])
    yaw = np.array([o.yaw for o in spec.sonars])
    ex, ey = to_world(pose, sx + z * np.cos(yaw), sy + z * np.sin(yaw))  # the echoes
    ax, ay = pose.x, pose.y
    dx, dy = waypoint[0] - ax, waypoint[1] - ay
    length2 = dx * dx + dy * dy
    t = np.clip(((ex - ax) * dx + (ey - ay) * dy) / length2, 0.0, 1.0) if length2 > 0 else np.zeros_like(ex)
    off = np.hypot(ex - (ax + t * dx), ey - (ay + t * dy))
    echo = z < spec.sonar_max_range_m - 1e-9
    z[echo & (off > half_width_m)] = spec.sonar_max_range_m
    return z
