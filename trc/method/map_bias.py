"""The bias component on the robot's own map (``BiasConfig.map``; ``--bias map``).

The fuzzy bias keeps its rules and its obstacle avoidance; only where it looks for the goal
changes: its goal-following input θ is the angle to a waypoint ``MapConfig.lookahead_m`` along
the path planned on the map (``trc.method.planner``) instead of the angle to the goal. The map
(``trc.method.mapping``) is updated from every control period's reading on the estimated pose,
whoever drives, and kept across the trials of a run; the plan is made again whenever the map's
obstacles change. The trainer's reinforcement and its virtual collision still use the angle to
the goal (``Observation.theta``).

A ``Bias`` is what the learner and ``BiasController`` ask for an action: called with an
observation it gives a turn rate; ``observe`` is told of every observation, asked or not.
``make_bias`` gives the paper's fuzzy bias (stateless: ``FuzzyBias``) or the map's.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from hal import Pose, RobotSpec
from trc.method.bias import BiasConfig, bias_turn_rate
from trc.method.geometry import goal_angle
from trc.method.mapping import MapConfig, OccupancyGrid, to_world
from trc.method.planner import GridGraph, Plan, cell_costs, outdated, update_costs
from trc.method.regions import region_depths, region_masks

REPLAN_GAIN_M = 0.5  # a passage found open is searched through where it may save this much [m]

if TYPE_CHECKING:
    from trc.method.agent import Observation


class Bias(Protocol):
    """The bias component as the controllers use it: ``begin`` at a trial's first observation,
    ``observe`` at each later one."""

    def begin(self, obs: Observation) -> None: ...

    def observe(self, obs: Observation) -> None: ...

    def __call__(self, obs: Observation) -> float: ...


class FuzzyBias:
    """The paper's bias component (section 2): region depths and the angle to the goal."""

    def __init__(self, cfg: BiasConfig) -> None:
        self.cfg = cfg

    def begin(self, obs: Observation) -> None:
        pass

    def observe(self, obs: Observation) -> None:
        pass

    def __call__(self, obs: Observation) -> float:
        return float(bias_turn_rate(obs.depths, obs.theta, self.cfg))


class MapBias:
    """The fuzzy bias steering to a waypoint on the path planned on the robot's own map."""

    def __init__(
        self, cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
    ) -> None:
        if cfg.map is None:
            raise ValueError("MapBias: expected a BiasConfig with a map (BiasConfig.map), got none")
        self.cfg, self.map_cfg, self.goal = cfg, cfg.map, (float(goal[0]), float(goal[1]))
        self.grid = OccupancyGrid(spec, arena, cfg.map)
        self._graph = GridGraph(self.grid.geometry.shape)
        self._plan: Plan | None = None
        self._checked = -1  # the map's version the plan was last checked against
        self._cost = np.zeros(0)  # the cell costs of the map at that version
        self.replans = 0  # searches made
        self._masks = region_masks(spec)
        self._clear_cfg = dataclasses.replace(cfg, d_a=cfg.map.clear_d_a)

    def begin(self, obs: Observation) -> None:
        """A trial starts: its first reading goes into the map, and the plan is made afresh when
        first asked for (so a trial depends on the map it starts with, not on the plans of the
        trials before: a resumed run drives as the uninterrupted one)."""
        self._plan = None
        self.observe(obs)

    def observe(self, obs: Observation) -> None:
        if obs.reading is not None:
            self.grid.update(obs.pose, obs.reading.sonar_ranges, obs.reading.bumpers)

    def plan(self, pose: Pose | None = None) -> Plan:
        """The plan on the map as it is now. Searched again only where the map's obstacles
        changed in a way that matters from ``pose`` (``trc.method.planner.outdated``: an obstacle
        on the path ahead, or a passage found open that could shorten it); without ``pose``,
        at every change."""
        grid, cfg = self.grid, self.map_cfg
        if self._checked != grid.version or self._plan is None:
            self._checked = grid.version
            changed = grid.take_changes()
            if changed is None or self._plan is None:
                self._cost = cell_costs(grid.occupied(), cfg)
            elif changed.size:
                update_costs(self._cost, grid.occupied(), changed, cfg)
            if self._plan is None or (
                not np.array_equal(self._cost, self._plan.cost)
                and (pose is None or outdated(self._plan, self._cost, (pose.x, pose.y), REPLAN_GAIN_M))
            ):
                self._plan = Plan(grid.geometry, self.goal, self._cost.copy(), self._graph)
                self.replans += 1
        return self._plan

    def waypoint(self, pose: Pose) -> tuple[float, float]:
        """Where the bias steers from ``pose``: ``lookahead_m`` along the plan."""
        return self.plan(pose).waypoint((pose.x, pose.y), self.map_cfg.lookahead_m)

    def goal_input(self, obs: Observation) -> float:
        """θ of the goal-following rules [rad]: the angle from the heading to the waypoint."""
        return goal_angle(obs.pose, self.waypoint(obs.pose))

    def __call__(self, obs: Observation) -> float:
        pose = obs.pose
        waypoint = self.waypoint(pose)
        theta = goal_angle(pose, waypoint)
        passage = self.map_cfg.passage
        if passage == "corridor" and obs.reading is not None:
            ranges = corridor_ranges(
                self.grid.spec, pose, obs.reading.sonar_ranges, waypoint, self.map_cfg.corridor_m
            )
            return float(bias_turn_rate(region_depths(ranges, self._masks), theta, self.cfg))
        if passage == "clear" and self.way_is_clear(pose, waypoint):
            return float(bias_turn_rate(obs.depths, theta, self._clear_cfg))
        return float(bias_turn_rate(obs.depths, theta, self.cfg))

    def way_is_clear(self, pose: Pose, waypoint: tuple[float, float]) -> bool:
        """Whether the straight way from ``pose`` to ``waypoint`` crosses only cells the map
        shows clear of obstacles by the clearance (cost 1: no obstacle, no grown margin)."""
        plan = self.plan(pose)
        n = max(
            2, int(math.hypot(waypoint[0] - pose.x, waypoint[1] - pose.y) / self.grid.geometry.cell_m) + 1
        )
        xs, ys = np.linspace(pose.x, waypoint[0], n), np.linspace(pose.y, waypoint[1], n)
        iy, ix, inside = self.grid.geometry.cells(xs, ys)
        return bool(np.all(plan.cost[iy[inside], ix[inside]] <= 1.0))


def corridor_ranges(
    spec: RobotSpec,
    pose: Pose,
    ranges: npt.ArrayLike,
    waypoint: tuple[float, float],
    half_width_m: float,
) -> npt.NDArray[np.float64]:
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


def make_bias(
    cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
) -> FuzzyBias | MapBias:
    """The bias ``cfg`` asks for: the map's where ``cfg.map`` is set, else the paper's."""
    return FuzzyBias(cfg) if cfg.map is None else MapBias(cfg, spec, arena, goal)


#: The biases by the name ``--bias`` gives them: the paper's, and the same on the robot's own map.
BIASES: dict[str, BiasConfig] = {"fuzzy": BiasConfig(), "map": BiasConfig(map=MapConfig())}


def bias_config(name: str, where: str = "--bias") -> BiasConfig:
    """The ``BiasConfig`` named ``name``; a ``ValueError`` naming the choices otherwise."""
    try:
        return BIASES[name]
    except KeyError:
        raise ValueError(f"{where}: expected one of {', '.join(BIASES)}, got {name!r}") from None


def bias_name(cfg: BiasConfig) -> str:
    """``--bias``'s name for ``cfg``'s kind: "map" where it plans on a map, else "fuzzy"."""
    return "fuzzy" if cfg.map is None else "map"
