"""The shortest collision-free path from a pose to the goal disc: a yardstick for reports only.

No controller sees it: the robot knows only what it senses and estimates. The planner is used
to judge a driven path (path efficiency = shortest length / driven length) and to describe how
hard a world is.

The robot is a disc of radius ``clearance`` (``hal.world.ROBOT_CLEARANCE_M``, 0.44 m: half the
diagonal of its footprint with bumpers), so the configuration space is the arena shrunk by the
clearance minus every obstacle grown by it (Minkowski sums: a cylinder becomes a larger circle,
a box a rectangle with rounded corners). The grown curves are polygons that circumscribe them
(``ARC_SEGMENTS`` per quarter circle), so a path on the polygons never cuts into a grown
obstacle; it is longer than the exact one by at most about (pi / (4 q))^2 / 3 of its length
along arcs, 0.3 % for q = 8.

Over polygons the shortest path bends only at reflex vertices of the free space (corners of the
grown obstacles that poke into it) and runs straight between them, so a visibility graph over
those vertices with Dijkstra's algorithm is exact (Lozano-Pérez and Wesley, 1979). Candidate
edges are kept only where the line is tangent to the free space's boundary at both ends (a
shortest path cannot turn into an obstacle), then tested against the free space with shapely;
networkx runs Dijkstra. The goal is a disc: from each vertex the path may end at the disc's
nearest point when the segment to it is free; when that one is hidden, at a point where the
disc's edge meets the free space's boundary (where the best end lies when the nearest point is
inside a grown obstacle) or at one of ``GOAL_SAMPLES`` points round the edge.

A start whose exact clearance (``World.clearance``: the distance to the nearest obstacle or
wall) is at least the planner's, but which lies in the few millimetres by which a circumscribing
polygon overgrows its curve, is joined to the nearest point of the free space, and that distance
is added to its path.

"The straight line blocked" (``segment_blocked``, ``Difficulty.line_obstacles``) counts the
obstacles that the straight segment meets when grown by the robot's clearance (0.44 m): those
the robot's disc would touch driving it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import networkx as nx
import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from hal import Pose, World
from hal.world import ROBOT_CLEARANCE_M, Obstacle
from trc.method.memory import check_fits

Array = npt.NDArray[np.float64]
Point2 = tuple[float, float]

ARC_SEGMENTS = 8  # polygon segments per quarter circle of a grown obstacle [1]
GOAL_SAMPLES = 72  # points round the goal disc's edge, for ends the nearest point cannot see [1]
_TOUCH_M = 1e-7  # the free space is grown by this before a segment is tested against it [m]
# the peak memory of the visibility graph's making per pair of corners [B]: the pairs' indices
# and directions, the tangency tests', the segments tested and the edges kept; measured on
# worlds of 100 and 200 boxes (137 bytes a pair, docs/worlds.md)
GRAPH_BYTES_PER_PAIR = 150


@dataclass(frozen=True)
class ShortestPath:
    """A shortest collision-free path to the goal disc, or none (``length_m`` is inf)."""

    length_m: float  # [m]; inf where no path exists
    waypoints: tuple[Point2, ...]  # from the start to a point of the goal disc [m]; () if none

    @property
    def exists(self) -> bool:
        return math.isfinite(self.length_m)


def path_efficiency(
    shortest_m: float | None, driven_m: float | None, *, reached: bool = True
) -> float | None:
    """Shortest length / driven length of a run that ``reached`` the goal; ``None`` where it did
    not, where either length is unknown (``None``) or where no path exists (inf).

    Above 1 only where the robot passed closer to an obstacle than the clearance the planner
    keeps (its footprint is a square, the planner's a disc round its corners).
    """
    if not reached or driven_m is None or shortest_m is None or not math.isfinite(shortest_m):
        return None
    if not driven_m > 0:
        return None
    return shortest_m / driven_m


def _circle_crossings(space: Polygon | MultiPolygon, centre: Point2, radius: float) -> Array:
    """The points (k, 2) where the circle of ``radius`` [m] round ``centre`` crosses or touches
    the boundary of ``space`` (every ring's segments, solved exactly)."""
    parts = space.geoms if isinstance(space, MultiPolygon) else [space]
    starts, ends = [], []
    for part in parts:
        for ring in [part.exterior, *part.interiors]:
            pts = np.asarray(ring.coords)
            starts.append(pts[:-1])
            ends.append(pts[1:])
    if not starts:
        return np.zeros((0, 2))
    a, b = np.concatenate(starts), np.concatenate(ends)
    d, f = b - a, a - np.asarray(centre, dtype=float)
    qa = (d * d).sum(axis=1)
    qb = 2.0 * (f * d).sum(axis=1)
    qc = (f * f).sum(axis=1) - radius * radius
    disc = qb * qb - 4.0 * qa * qc
    ok = (disc >= 0.0) & (qa > 0.0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    found = []
    for sign in (-1.0, 1.0):
        t = (-qb + sign * root) / (2.0 * np.where(ok, qa, 1.0))
        keep = ok & (t >= 0.0) & (t <= 1.0)
        found.append(a[keep] + t[keep, None] * d[keep])
    return np.concatenate(found)


def grown(obstacle: Obstacle, clearance: float) -> Polygon:
    """The obstacle's footprint grown by ``clearance`` [m], as a circumscribing polygon."""
    q = ARC_SEGMENTS
    reach = clearance / math.cos(math.pi / (4 * q))  # polygon outside the true curve
    if obstacle.shape == "cylinder":
        return Point(obstacle.center).buffer((obstacle.radius + clearance) / math.cos(math.pi / (4 * q)), q)
    return Polygon(obstacle.footprint()).buffer(reach, q)


def free_space(world: World, clearance: float = ROBOT_CLEARANCE_M) -> Polygon | MultiPolygon:
    """Where the robot's centre may be: the arena shrunk by ``clearance`` minus grown obstacles."""
    ax, ay = world.arena
    inner = box(clearance, clearance, ax - clearance, ay - clearance)
    if not world.obstacles:
        return inner
    blocked = shapely.union_all([grown(o, clearance) for o in world.obstacles])
    return inner.difference(blocked)


def _reflex_vertices(space: Polygon | MultiPolygon) -> tuple[Array, Array, Array]:
    """Vertices where the free space's boundary turns away from it, with their neighbours.

    Returns (k, 2) arrays: the vertices, their predecessors and their successors along a ring
    traversed with the free space on its left.
    """
    parts = space.geoms if isinstance(space, MultiPolygon) else [space]
    verts, prevs, nexts = [], [], []
    for part in parts:
        part = orient(part, sign=1.0)  # exterior counter-clockwise, holes clockwise
        for ring in [part.exterior, *part.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) < 3:
                continue
            prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
            a, b = pts - prev, nxt - pts
            turn = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            keep = turn < -1e-12  # a right turn with the free space on the left: reflex
            verts.append(pts[keep])
            prevs.append(prev[keep])
            nexts.append(nxt[keep])
    if not verts:
        empty = np.zeros((0, 2))
        return empty, empty, empty
    return np.concatenate(verts), np.concatenate(prevs), np.concatenate(nexts)


def _tangent(v: Array, prev: Array, nxt: Array, direction: Array) -> npt.NDArray[np.bool_]:
    """Whether lines from vertices ``v`` along ``direction`` keep both neighbours on one side.

    Broadcasts over leading axes; a path through a reflex vertex must be tangent there.
    """
    c1 = direction[..., 0] * (prev - v)[..., 1] - direction[..., 1] * (prev - v)[..., 0]
    c2 = direction[..., 0] * (nxt - v)[..., 1] - direction[..., 1] * (nxt - v)[..., 0]
    return (c1 * c2) >= -1e-12


class Planner:
    """Shortest paths to the goal disc of one world, for any number of starts.

    The free space and the visibility graph between its reflex vertices are built once.
    """

    def __init__(self, world: World, clearance: float = ROBOT_CLEARANCE_M) -> None:
        if not clearance >= 0:
            raise ValueError(f"Planner: clearance: expected >= 0 [m], got {clearance!r}")
        self.world = world
        self.clearance = clearance
        self.space = free_space(world, clearance)
        self._test_space = self.space.buffer(_TOUCH_M)
        shapely.prepare(self._test_space)
        self.vertices, self._prev, self._next = _reflex_vertices(self.space)

    # -- visibility ---------------------------------------------------------------------------
    def visible(self, a: Array, b: Array) -> npt.NDArray[np.bool_]:
        """Whether each segment a[k] -> b[k] (k, 2) lies in the free space."""
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        return np.asarray(shapely.covers(self._test_space, lines), dtype=bool)

    def contains(self, p: Point2) -> bool:
        """Whether the robot's centre may stand at ``p``."""
        return bool(self._test_space.covers(Point(p)))

    @cached_property
    def graph(self) -> nx.Graph:
        """Edges between mutually visible reflex vertices, tangent at both ends, by length."""
        v, n = self.vertices, len(self.vertices)
        pairs = n * (n - 1) / 2
        check_fits(
            pairs * GRAPH_BYTES_PER_PAIR,
            f"{self.world.path or self.world.name}: the shortest path's visibility graph would test "
            f"{pairs:.3g} pairs of the {n} corners of the grown obstacles ({GRAPH_BYTES_PER_PAIR} B each)",
        )
        g = nx.Graph()
        g.add_nodes_from(range(n))
        if n < 2:
            return g
        i, j = np.triu_indices(n, k=1)
        d = v[j] - v[i]
        ok = _tangent(v[i], self._prev[i], self._next[i], d) & _tangent(
            v[j], self._prev[j], self._next[j], -d
        )
        i, j = i[ok], j[ok]
        seen = self.visible(v[i], v[j])
        lengths = np.hypot(*(v[j] - v[i]).T)
        g.add_weighted_edges_from(
            zip(i[seen].tolist(), j[seen].tolist(), lengths[seen].tolist(), strict=True)
        )
        return g

    # -- the goal disc --------------------------------------------------------------------------
    @cached_property
    def _goal_samples(self) -> Array:
        """Candidate ends on the goal disc's edge for vertices that cannot see its nearest point:
        where the edge meets the free space's boundary, and ``GOAL_SAMPLES`` points round it,
        those in the free space."""
        gx, gy = self.world.goal
        r = self.world.goal_radius
        a = 2 * math.pi * np.arange(GOAL_SAMPLES) / GOAL_SAMPLES
        round_edge = np.stack([gx + r * np.cos(a), gy + r * np.sin(a)], axis=1)
        pts = np.concatenate([_circle_crossings(self.space, (gx, gy), r), round_edge])
        inside = np.asarray(shapely.covers(self._test_space, shapely.points(pts)), dtype=bool)
        return pts[inside]

    def _ends(self, pts: Array) -> tuple[Array, Array]:
        """For each point: the length of the best straight end into the goal disc (inf if
        none is free) and the point of the disc it ends at."""
        g = np.asarray(self.world.goal, dtype=float)
        r = self.world.goal_radius
        off = pts - g
        dist = np.hypot(off[:, 0], off[:, 1])
        inside = dist <= r
        scale = np.where(inside, 1.0, r / np.maximum(dist, 1e-12))
        nearest = np.where(inside[:, None], pts, g + off * scale[:, None])
        cost = np.where(inside, 0.0, dist - r)
        seen = inside.copy()
        test = ~inside
        seen[test] = self.visible(pts[test], nearest[test])
        cost = np.where(seen, cost, np.inf)
        hidden = np.flatnonzero(~seen)
        samples = self._goal_samples
        if len(hidden) and len(samples):
            a = np.repeat(pts[hidden], len(samples), axis=0)
            b = np.tile(samples, (len(hidden), 1))
            ok = self.visible(a, b).reshape(len(hidden), len(samples))
            length = np.hypot(*(b - a).T).reshape(len(hidden), len(samples))
            length = np.where(ok, length, np.inf)
            best = length.argmin(axis=1)
            cost[hidden] = length[np.arange(len(hidden)), best]
            nearest[hidden] = samples[best]
        return cost, nearest

    @cached_property
    def _vertex_ends(self) -> tuple[Array, Array]:
        return self._ends(self.vertices)

    # -- the query ----------------------------------------------------------------------------
    def shortest(self, start: Pose | Point2) -> ShortestPath:
        """The shortest path from ``start`` (a pose or a point [m]) to the goal disc.

        ``length_m`` is inf where the robot cannot stand at the start (its exact clearance is
        less than the planner's) or no path exists.
        """
        s = (start.x, start.y) if isinstance(start, Pose) else (float(start[0]), float(start[1]))
        entry = self._entry(s) if all(math.isfinite(c) for c in s) else None
        if entry is None:
            return ShortestPath(math.inf, ())
        path = self._shortest_from(entry)
        if entry == s or not path.exists:
            return path
        return ShortestPath(math.dist(s, entry) + path.length_m, (s, *path.waypoints))

    def _entry(self, s: Point2) -> Point2 | None:
        """Where a path from ``s`` enters the free space: ``s`` itself where it is inside; the
        nearest point of the free space where ``s`` is clear of every obstacle and wall by the
        clearance but inside a circumscribing polygon's overgrowth (a few millimetres); else
        ``None``."""
        if self.contains(s):
            return s
        if self.space.is_empty or self.world.clearance(*s) < self.clearance - _TOUCH_M:
            return None
        nearest = nearest_points(self.space, Point(s))[0]
        return (float(nearest.x), float(nearest.y))

    def _shortest_from(self, s: Point2) -> ShortestPath:
        """The shortest path from ``s``, a point of the free space."""
        sp = np.array([s])
        start_cost, start_end = self._ends(sp)
        best_len, best = float(start_cost[0]), [s, (float(start_end[0, 0]), float(start_end[0, 1]))]
        if best_len == 0.0:
            return ShortestPath(0.0, (s,))
        v = self.vertices
        if len(v):
            d = v - sp
            ok = _tangent(v, self._prev, self._next, -d)
            idx = np.flatnonzero(ok)
            idx = idx[self.visible(np.repeat(sp, len(idx), axis=0), v[idx])]
            g = self.graph.copy()
            source, sink = -1, -2
            g.add_nodes_from((source, sink))
            for k in idx.tolist():
                g.add_edge(source, k, weight=float(math.hypot(*d[k])))
            end_cost, end_at = self._vertex_ends
            for k in np.flatnonzero(np.isfinite(end_cost)).tolist():
                g.add_edge(k, sink, weight=float(end_cost[k]))
            try:
                length, nodes = nx.single_source_dijkstra(g, source, sink, weight="weight")
            except nx.NetworkXNoPath:
                length, nodes = math.inf, []
            if length < best_len:
                inner = nodes[1:-1]
                best_len = float(length)
                best = [
                    s,
                    *((float(v[k, 0]), float(v[k, 1])) for k in inner),
                    (float(end_at[inner[-1], 0]), float(end_at[inner[-1], 1])),
                ]
        if not math.isfinite(best_len):
            return ShortestPath(math.inf, ())
        return ShortestPath(best_len, tuple(best))


@lru_cache(maxsize=64)
def planner_for(world: World) -> Planner:
    """The planner of ``world`` with the robot's clearance, built once per world."""
    return Planner(world)


def shortest_path(world: World, start: Pose | Point2 | None = None) -> ShortestPath:
    """The shortest collision-free path from ``start`` (home) to ``world``'s goal disc."""
    return planner_for(world).shortest(world.home if start is None else start)


def segment_blocked(world: World, a: Point2, b: Point2, clearance: float = ROBOT_CLEARANCE_M) -> list[int]:
    """Indices of the obstacles that the straight segment a-b meets when grown by ``clearance``
    (the robot's, 0.44 m): those the robot's disc would touch driving from a to b. This is what
    "the straight line blocked" means in the difficulty figures and the generator."""
    line = LineString([a, b])
    return [i for i, o in enumerate(world.obstacles) if grown(o, clearance).intersects(line)]
