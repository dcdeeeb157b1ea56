"""The bias component on the robot's own map (``BiasConfig.map``; ``--bias map``).

The fuzzy bias keeps its rules and its obstacle avoidance; only where it looks for the goal
changes: its goal-following input θ is the angle to a waypoint ``MapConfig.lookahead_m`` along
the path planned on the map (``trc.method.map.planner``) instead of the angle to the goal. The map
(``trc.method.map.grid``) is updated from every control period's reading on the estimated pose,
whoever drives, and kept across the trials of a run; the plan is made again whenever the map's
obstacles change in a way that matters. How the avoidance treats the way to the waypoint is the
passage's (``trc.method.map.passage``). The trainer's reinforcement and its virtual collision
still use the angle to the goal (``Observation.theta``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hal import Pose, RobotSpec
from trc.method.bias import BiasConfig, bias_turn_rate, reads_recorded_map
from trc.method.geometry import goal_angle
from trc.method.map.grid import GridGeometry, OccupancyGrid, check_positive, check_within
from trc.method.map.passage import PASSAGES, Passage, PassageSettings
from trc.method.map.planner import GridGraph, Plan, PlannerConfig, cell_costs, outdated, update_costs
from trc.method.memory import check_fits
from trc.method.observation import Observation

REPLAN_GAIN_M = 0.5  # a passage found open is searched through where it may save this much [m]
# The peak memory of a map bias per cell of its grid [B]: the log odds, the planner's graph (8
# edges a cell, their ends, lengths and weights), the costs and a search's distances and steps,
# and 8 bytes per sonar of the update's scratch; measured on 50 m and 100 m arenas (620 bytes a
# cell with the TRC's 15 sonars, docs/map.md)
MAP_BYTES_PER_CELL = 520
MAP_BYTES_PER_CELL_AND_SONAR = 8


#: What a map run recorded before a field existed had of it: a time-out freed its whole cone.
UNRECORDED_MAP: dict[str, object] = {"timeout_free_m": 2.0}


@reads_recorded_map(UNRECORDED_MAP)
@dataclass(frozen=True)
class MapConfig(PlannerConfig):
    """The map bias's settings: the map's and the planner's (``GridConfig``, ``PlannerConfig``),
    and where it steers and how it treats the way there; ``BiasConfig.map`` holds them."""

    lookahead_m: float = 1.0  # the waypoint lies this far along the planned path [m]
    # how the avoidance treats a passage the plan runs through (``trc.method.map.passage``):
    # "none" (the fuzzy avoidance as it is), "corridor" (only echoes within ``corridor_m`` of the
    # way to the waypoint press), "clear" (d_a lowered to ``clear_d_a`` while that way is clear)
    passage: str = "corridor"
    corridor_m: float = 0.3  # half width of the way to the waypoint whose echoes press [m]
    clear_d_a: float = 0.5  # d_a while the way to the waypoint is clear on the map (eq. 2) [1]

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive(self, ("lookahead_m",))
        if self.passage not in PASSAGES:
            expected = ", ".join(PASSAGES)
            raise ValueError(f"MapConfig.passage: expected one of {expected}, got {self.passage!r}")
        if not 0 < self.corridor_m <= 5:
            raise ValueError(f"MapConfig.corridor_m: expected more than 0 to 5 m, got {self.corridor_m!r}")
        narrowed = self.clearance_m - min(self.clearances)  # what the corridor gives up with the plan
        if not self.corridor_m > narrowed:
            raise ValueError(
                f"MapConfig.corridor_m: expected more than what the narrower plan gives up of the "
                f"clearance ({narrowed:g} m: clearance_m less least_clearance_m), got {self.corridor_m!r}"
            )
        check_within(self, ("clear_d_a", 0.0, 1.0, "0 to 1"))

    def make_bias(
        self, cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
    ) -> MapBias:
        """The bias on the map (``trc.method.bias.MapSettings``): ``cfg``'s fuzzy rules steered by
        a map of the sonars of ``spec`` over ``arena``, to ``goal`` [m]."""
        return MapBias(cfg, spec, arena, goal)


class MapBias:
    """The fuzzy bias steering to a waypoint on the path planned on the robot's own map."""

    def __init__(
        self, cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
    ) -> None:
        if not isinstance(cfg.map, MapConfig):
            got = "none" if cfg.map is None else type(cfg.map).__name__
            raise ValueError(f"MapBias: expected a BiasConfig with a map (BiasConfig.map), got {got}")
        cells = GridGeometry.cells_covering(arena, cfg.map)
        per_cell = MAP_BYTES_PER_CELL + MAP_BYTES_PER_CELL_AND_SONAR * spec.n_sonars
        check_fits(
            cells * per_cell,
            f"arena {arena[0]:g} x {arena[1]:g} m: the map bias's grid would have {cells:.3g} cells of "
            f"{cfg.map.cell_m:g} m ({per_cell} bytes each for the map and its plans)",
        )
        self.cfg, self.goal = cfg, (float(goal[0]), float(goal[1]))
        self.map_cfg: MapConfig = cfg.map
        self.grid = OccupancyGrid(spec, arena, cfg.map)
        self._graph = GridGraph(self.grid.geometry.shape)
        self._plan: Plan | None = None
        self._checked = -1  # the map's version the plan was last checked against
        # the cell costs of the map at that version, one array per clearance (``clearances``)
        self._costs: list[np.ndarray] = []
        self.replans = 0  # searches made
        widths = PassageSettings(self.map_cfg.corridor_m, self.map_cfg.clear_d_a, self.map_cfg.clearance_m)
        self.passage: Passage = PASSAGES[self.map_cfg.passage](cfg, spec, widths, self.plan)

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
        changed in a way that matters from ``pose`` (``trc.method.map.planner.outdated``: an
        obstacle on the path ahead, or a passage found open that could shorten it); without
        ``pose``, at every change. A search keeps the widest of the clearances
        (``PlannerConfig.clearances``) whose path from ``pose`` is not squeezed through a grown
        margin (``Plan.squeezed``), the last where each is."""
        grid, cfg = self.grid, self.map_cfg
        clearances = cfg.clearances
        if self._checked != grid.version or self._plan is None:
            self._checked = grid.version
            changed = grid.take_changes()
            if changed is None or self._plan is None or not self._costs:
                occupied = grid.occupied()
                self._costs = [cell_costs(occupied, cfg, c) for c in clearances]
            elif changed.size:
                occupied = grid.occupied()
                for cost, c in zip(self._costs, clearances, strict=True):
                    update_costs(cost, occupied, changed, cfg, c)
            level = 0 if self._plan is None else clearances.index(self._plan.clearance_m)
            cost = self._costs[level]
            if self._plan is None or (
                not np.array_equal(cost, self._plan.cost)
                and (pose is None or outdated(self._plan, cost, (pose.x, pose.y), REPLAN_GAIN_M))
            ):
                self._plan = self._search((pose.x, pose.y) if pose is not None else None)
        return self._plan

    def _search(self, start: tuple[float, float] | None) -> Plan:
        """A plan with the widest clearance whose path from ``start`` is not squeezed (with no
        ``start``, the widest)."""
        cfg, geometry = self.map_cfg, self.grid.geometry
        plan = None
        for cost, clearance in zip(self._costs, cfg.clearances, strict=True):
            plan = Plan(geometry, self.goal, cost.copy(), self._graph, clearance)
            self.replans += 1
            if start is None or not plan.squeezed(start, cfg.grown_cost):
                return plan
        assert plan is not None
        return plan

    def waypoint(self, pose: Pose) -> tuple[float, float]:
        """Where the bias steers from ``pose``: ``lookahead_m`` along the plan."""
        return self.plan(pose).waypoint((pose.x, pose.y), self.map_cfg.lookahead_m)

    def __call__(self, obs: Observation) -> float:
        waypoint = self.waypoint(obs.pose)
        depths, cfg = self.passage(obs, waypoint)
        return float(bias_turn_rate(depths, goal_angle(obs.pose, waypoint), cfg))
