"""How hard a world is, from its geometry and its shortest path (for reports, as BARN ranks its
worlds by difficulty metrics: Perille et al., 2020)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.ops import nearest_points

from hal import Pose, World
from trc.worlds.planning import Planner, ShortestPath, planner_for, segment_blocked


@dataclass(frozen=True)
class Difficulty:
    """Figures of a world seen from a start pose."""

    straight_m: float  # from the start to the goal disc's edge along the straight line [m]
    shortest_m: float  # the shortest collision-free path [m] (inf: none)
    line_obstacles: int  # obstacles the straight segment from the start to the goal's centre
    # meets when grown by the robot's clearance (0.44 m): those the robot's disc would touch driving it
    narrowest_m: float  # the narrowest gap between two obstacles (or one and a wall) that the
    # shortest path passes through [m]; inf where it passes through none
    max_goal_angle_deg: float  # the largest angle between the shortest path and the direction to
    # the goal [deg]: beyond the trainer's Theta (120 deg) following it is a virtual collision

    @property
    def detour(self) -> float:
        """Shortest / straight-line length [1]: 1 where the straight line is free."""
        return self.shortest_m / self.straight_m if self.straight_m > 0 else 1.0

    def describe(self) -> str:
        narrow = "no gap" if math.isinf(self.narrowest_m) else f"{self.narrowest_m:.2f} m"
        return (
            f"shortest path {self.shortest_m:.2f} m / straight line {self.straight_m:.2f} m = "
            f"{self.detour:.2f}; {self.line_obstacles} obstacle(s) on the straight line; narrowest "
            f"passage on the shortest path: {narrow}; it turns at most {self.max_goal_angle_deg:.0f} deg "
            "from the goal direction"
        )


def _parts(world: World) -> list[Polygon | LineString]:
    """The obstacles' footprints and the four walls."""
    ax, ay = world.arena
    walls = [
        LineString([(0, 0), (ax, 0)]),
        LineString([(ax, 0), (ax, ay)]),
        LineString([(ax, ay), (0, ay)]),
        LineString([(0, ay), (0, 0)]),
    ]
    return [Polygon(o.footprint()) for o in world.obstacles] + walls


def narrowest_passage(world: World, path: ShortestPath) -> float:
    """Width [m] of the narrowest gap the path passes through: the shortest segment between two
    parts (obstacles, walls) that the path crosses; inf where it crosses none."""
    if len(path.waypoints) < 2:
        return math.inf
    line = LineString(path.waypoints)
    parts = _parts(world)
    narrowest = math.inf
    for a, b in combinations(parts, 2):
        gap = a.distance(b)
        if gap <= 1e-9 or gap >= narrowest:
            continue
        p, q = nearest_points(a, b)
        if line.intersects(LineString([p, q])):
            narrowest = gap
    return narrowest


def max_goal_angle(world: World, path: ShortestPath, step_m: float = 0.05) -> float:
    """The largest |theta| [rad] between the path's direction and the direction to the goal,
    sampled every ``step_m`` [m] outside the goal disc."""
    worst = 0.0
    pts = np.asarray(path.waypoints, dtype=float)
    gx, gy = world.goal
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        length = float(np.hypot(*(b - a)))
        if length == 0.0:
            continue
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        t = np.linspace(0.0, 1.0, max(2, int(length / step_m) + 1))[:, None]
        p = a + t * (b - a)
        away = np.hypot(p[:, 0] - gx, p[:, 1] - gy) > world.goal_radius
        theta = np.arctan2(gy - p[away, 1], gx - p[away, 0]) - heading
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
        if len(theta):
            worst = max(worst, float(np.abs(theta).max()))
    return worst


def difficulty(world: World, start: Pose | None = None, planner: Planner | None = None) -> Difficulty:
    """The difficulty figures of ``world`` from ``start`` (home), with ``planner`` (default the
    world's cached one, ``planner_for``)."""
    start = start or world.home
    planner = planner or planner_for(world)
    path = planner.shortest(start)
    straight = max(0.0, math.dist((start.x, start.y), world.goal) - world.goal_radius)
    return Difficulty(
        straight_m=straight,
        shortest_m=path.length_m,
        line_obstacles=len(segment_blocked(world, (start.x, start.y), world.goal)),
        narrowest_m=narrowest_passage(world, path),
        max_goal_angle_deg=math.degrees(max_goal_angle(world, path)) if path.exists else math.nan,
    )
