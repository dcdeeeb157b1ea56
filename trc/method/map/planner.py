"""Paths on the robot's own map (``trc.method.map.grid``) and the waypoint the bias steers to.

The cost of a cell is 1 per metre where the map shows nothing, ``PlannerConfig.grown_cost`` within
``clearance_m`` of a cell it shows occupied (the obstacles grown by the robot's half width), and
``BLOCKED_COST`` on the occupied cells themselves: finite everywhere, so a robot already inside a
grown margin still has a way out, and a goal the map seems to close off still has a path, the
cheapest through what was sensed least surely. Unknown cells are free (an optimistic planner:
the robot finds out by driving there). A clearance is measured from a cell's centre to the
nearest **edge** of an occupied cell (the obstacle may lie anywhere in that cell, so its edge is
the nearest the obstacle can be), and a diagonal step between two occupied cells, which would
cross a wall one cell thick at a corner without touching it, costs as a step through one.

The search is scipy's Dijkstra (``scipy.sparse.csgraph.dijkstra``) on the grid's 8-connected
graph, run once from the goal at each change of the map's obstacles: its predecessors give
every cell's next step towards the goal, so the waypoint at each control period is a walk of a
few cells, not a search. Nothing here sees the world file or the true pose: the yardstick's
planner of ``trc.worlds.planning`` stays the reports'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from hal import Pose
from trc.method.map.grid import GridConfig, GridGeometry, check_positive, check_within
from trc.method.observation import Array, Indices

BLOCKED_COST = 1000.0  # cost per metre through a cell the map shows occupied [1]
_STEPS = ((0, 1), (1, 0), (1, 1), (1, -1))  # (dy, dx): each undirected 8-neighbour edge once
_NEIGHBOURS = tuple((dy, dx, math.hypot(dy, dx)) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)


@dataclass(frozen=True)
class PlannerConfig(GridConfig):
    """The planner's costs, on the grid of ``GridConfig``'s settings (its cells, its obstacles)."""

    clearance_m: float = 0.35  # obstacles grown by this for planning (half the robot's width + 5 cm) [m]
    # where the plan with ``clearance_m`` finds no way that keeps it, the plan is made again with
    # this narrower one (e.g. 0.3, the robot's half width); None: clearance_m, never narrowed [m]
    least_clearance_m: float | None = None
    grown_cost: float = 30.0  # cost per metre inside the grown margin, relative to free space's 1 [1]
    # beyond the clearance the cost falls from inflation_share x grown_cost to 1 at inflation_m
    # (quadratically; a path keeps to the middle of a passage and meets it straight on); 0: none
    inflation_m: float = 1.0  # [m]
    inflation_share: float = 0.1  # [1]

    def __post_init__(self) -> None:
        super().__post_init__()
        name = type(self).__name__
        check_positive(self, ("grown_cost",))
        if not (0 <= self.inflation_m <= 5 and 0 <= self.inflation_share <= 1):
            raise ValueError(
                f"{name}: expected inflation_m 0 to 5 m and inflation_share 0 to 1, got "
                f"{self.inflation_m!r}, {self.inflation_share!r}"
            )
        check_within(self, ("clearance_m", 0.0, 5.0, "0 to 5 m"))
        least = self.least_clearance_m
        if least is not None and not (
            isinstance(least, int | float) and not isinstance(least, bool) and 0 <= least <= self.clearance_m
        ):
            raise ValueError(
                f"{name}.least_clearance_m: expected 0 to clearance_m ({self.clearance_m:g} m) or none, "
                f"got {least!r}"
            )

    @property
    def clearances(self) -> tuple[float, ...]:
        """The clearances a plan is made with, widest first [m]."""
        least = self.least_clearance_m
        if least is not None and least < self.clearance_m:
            return (self.clearance_m, float(least))
        return (self.clearance_m,)


def edge_distance(occupied: npt.NDArray[np.bool_], cell_m: float) -> Array:
    """(ny, nx) distance [m] from each cell's centre to the nearest edge of an occupied cell: the
    distance between the centres less half a cell (exact along the grid's axes, within 0.21 of a
    cell diagonally); negative on the occupied cells themselves."""
    return ndimage.distance_transform_edt(~occupied) * cell_m - 0.5 * cell_m  # type: ignore[no-any-return]


def cell_costs(
    occupied: npt.NDArray[np.bool_], cfg: PlannerConfig, clearance_m: float | None = None
) -> Array:
    """(ny, nx) cost per metre of each cell (see the module's docstring), the obstacles grown by
    ``clearance_m`` (default ``cfg.clearance_m``) [m]."""
    clearance = cfg.clearance_m if clearance_m is None else clearance_m
    cost = np.ones(occupied.shape)
    if not occupied.any():
        return cost
    distance = edge_distance(occupied, cfg.cell_m)
    if cfg.inflation_m > clearance:  # beyond the clearance, a cost falling to 1 at inflation_m
        band = (distance > clearance) & (distance < cfg.inflation_m)
        fall = (cfg.inflation_m - distance[band]) / (cfg.inflation_m - clearance)
        cost[band] = 1.0 + (cfg.grown_cost - 1.0) * cfg.inflation_share * fall**2
    cost[distance <= clearance] = cfg.grown_cost
    cost[occupied] = BLOCKED_COST
    return cost


def update_costs(
    cost: Array,
    occupied: npt.NDArray[np.bool_],
    changed: Indices,
    cfg: PlannerConfig,
    clearance_m: float | None = None,
) -> tuple[slice, slice]:
    """``cost`` (``cell_costs``'s of an earlier map, with ``clearance_m``) brought up to ``occupied``
    in place, where the cells ``changed`` (flat indices) became or stopped being obstacles: only the
    window they can affect is computed again; returns it (rows, columns)."""
    ny, nx = occupied.shape
    reach = math.ceil(max(cfg.clearance_m, cfg.inflation_m) / cfg.cell_m) + 1
    iy, ix = np.divmod(changed, nx)
    y0, y1 = max(int(iy.min()) - reach, 0), min(int(iy.max()) + reach + 1, ny)
    x0, x1 = max(int(ix.min()) - reach, 0), min(int(ix.max()) + reach + 1, nx)
    # a cell's cost depends on the obstacles within reach of it: those of the window grown by reach
    wy0, wy1, wx0, wx1 = max(y0 - reach, 0), min(y1 + reach, ny), max(x0 - reach, 0), min(x1 + reach, nx)
    window = cell_costs(occupied[wy0:wy1, wx0:wx1], cfg, clearance_m)
    cost[y0:y1, x0:x1] = window[y0 - wy0 : y1 - wy0, x0 - wx0 : x1 - wx0]
    return slice(y0, y1), slice(x0, x1)


class GridGraph:
    """The 8-connected graph of a grid of a fixed shape: its edges once, weights per plan."""

    def __init__(self, shape: tuple[int, int]) -> None:
        ny, nx = shape
        index = np.arange(ny * nx).reshape(ny, nx)
        a_parts, b_parts, lengths = [], [], []
        side_parts: list[tuple[Indices, Indices]] = []
        for dy, dx in _STEPS:
            a = index[0 : ny - dy, max(0, -dx) : nx - max(0, dx)]
            b = index[dy:ny, max(0, dx) : nx - max(0, -dx)]
            a_parts.append(a.ravel())
            b_parts.append(b.ravel())
            lengths.append(np.full(a.size, math.hypot(dy, dx)))
            # a diagonal step's two side cells, the corners it passes between: (a's row, b's column)
            # and (b's row, a's column); none (-1) for a step along an axis
            if dy and dx:
                a_row_b_column = index[0 : ny - dy, max(0, dx) : nx - max(0, -dx)]
                b_row_a_column = index[dy:ny, max(0, -dx) : nx - max(0, dx)]
                side_parts.append((a_row_b_column.ravel(), b_row_a_column.ravel()))
            else:
                side_parts.append((np.full(a.size, -1), np.full(a.size, -1)))
        a, b, length = np.concatenate(a_parts), np.concatenate(b_parts), np.concatenate(lengths)
        s1, s2 = np.concatenate([p[0] for p in side_parts]), np.concatenate([p[1] for p in side_parts])
        rows, cols = np.concatenate([a, b]), np.concatenate([b, a])
        order = np.lexsort((cols, rows))
        self.shape = shape
        self._a, self._b = np.concatenate([a, b])[order], np.concatenate([b, a])[order]
        self._length = np.concatenate([length, length])[order]
        side1, side2 = np.concatenate([s1, s1])[order], np.concatenate([s2, s2])[order]
        self._diagonal = np.flatnonzero(side1 >= 0)  # the diagonal edges, and the cells beside them
        self._side1, self._side2 = side1[self._diagonal], side2[self._diagonal]
        self._indices = cols[order]
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=ny * nx))])

    def matrix(self, cost: Array, cell_m: float) -> csr_matrix:
        """The graph with edge weights length x the mean cost of its two cells [m x 1]; a diagonal
        step between two occupied cells (both of cost ``BLOCKED_COST``) costs as one through an
        occupied cell."""
        flat = cost.reshape(-1)
        weights = self._length * cell_m * 0.5 * (flat[self._a] + flat[self._b])
        d = self._diagonal
        squeezed = d[(flat[self._side1] >= BLOCKED_COST) & (flat[self._side2] >= BLOCKED_COST)]
        weights[squeezed] = np.maximum(weights[squeezed], self._length[squeezed] * cell_m * BLOCKED_COST)
        n = self.shape[0] * self.shape[1]
        return csr_matrix((weights, self._indices, self._indptr), shape=(n, n))


class Plan:
    """Cost to the goal of every cell and each cell's next step towards it, from one search."""

    def __init__(
        self,
        geometry: GridGeometry,
        goal: tuple[float, float],
        cost: Array,
        graph: GridGraph,
        clearance_m: float = math.nan,
    ) -> None:
        self.geometry = geometry
        self.goal = goal
        self.clearance_m = clearance_m  # the clearance its costs grew the obstacles by [m]
        self.goal_cell = geometry.cell_of(goal)
        dist, pred = dijkstra(
            graph.matrix(cost, geometry.cell_m), indices=self.goal_cell, return_predecessors=True
        )
        self.cost = cost  # the cell costs the plan was made on
        self.cost_to_goal = dist.reshape(geometry.shape)
        self.padded_cost_to_goal = np.pad(self.cost_to_goal, 1, constant_values=np.inf)
        self._next = pred  # towards the goal: the search ran from it

    def path_cells(self, start: tuple[float, float], max_cells: int | None = None) -> list[int]:
        """Flat indices of the cells from the cell of ``start`` to the goal's (at most ``max_cells``);
        every cell has a next one towards the goal, its costs being finite."""
        node = self.geometry.cell_of(start)
        limit = self.cost_to_goal.size if max_cells is None else max_cells
        out = [node]
        nxt = self._next
        while node != self.goal_cell and len(out) < limit:
            node = int(nxt[node])
            out.append(node)
        return out

    def path(self, start: tuple[float, float], max_cells: int | None = None) -> Array:
        """(n, 2) cell centres [m] from the cell of ``start`` towards the goal's cell."""
        iy, ix = self.geometry.rows_columns(np.array(self.path_cells(start, max_cells)))
        return np.column_stack(self.geometry.centre(iy, ix))

    def waypoint(self, start: tuple[float, float], lookahead_m: float) -> tuple[float, float]:
        """The point ``lookahead_m`` along the path from ``start``, or the goal where the path is
        shorter."""
        cells = max(2, math.ceil(lookahead_m / self.geometry.cell_m) + 2)
        path = self.path(start, max_cells=cells)
        run = 0.0
        for a, b in zip(path[:-1], path[1:], strict=True):
            run += math.hypot(*(b - a))
            if run >= lookahead_m:
                return float(b[0]), float(b[1])
        if len(path) < cells:  # the path reached the goal's cell
            return self.goal
        return float(path[-1][0]), float(path[-1][1])

    def squeezed(self, start: tuple[float, float], grown_cost: float) -> bool:
        """Whether the path from ``start`` runs through a grown margin (a cell of ``grown_cost`` or
        more) between the margins ``start`` and the goal may lie in: no way keeps the clearance
        (a goal near a wall is no squeeze)."""
        along = self.cost.reshape(-1)[np.array(self.path_cells(start))] >= grown_cost
        free = np.flatnonzero(~along)
        return bool(free.size and along[free[0] : free[-1] + 1].any())

    def clear_between(self, pose: Pose, point: tuple[float, float]) -> bool:
        """Whether the straight way from ``pose`` to ``point`` [m] crosses only cells of cost 1
        (clear of obstacles by the clearance: no obstacle, no grown margin)."""
        geo = self.geometry
        n = max(2, int(math.hypot(point[0] - pose.x, point[1] - pose.y) / geo.cell_m) + 1)
        iy, ix, inside = geo.cells(np.linspace(pose.x, point[0], n), np.linspace(pose.y, point[1], n))
        return bool(np.all(self.cost[iy[inside], ix[inside]] <= 1.0))


def outdated(plan: Plan, cost: Array, start: tuple[float, float], margin_m: float) -> bool:
    """Whether ``cost`` (the map's cell costs now) calls for a new search from ``start``: a cell of
    the path from there became dearer (an obstacle sensed on it), or a cell became cheaper where,
    reached in a straight line and left by its best neighbour, it could shorten the path by more
    than ``margin_m`` (a gap found open). Other changes leave the plan's path as it was."""
    old, now = plan.cost.reshape(-1), cost.reshape(-1)
    path = np.array(plan.path_cells(start))
    if np.any(now[path] > old[path]):
        return True
    fell = np.flatnonzero(now < old)
    if fell.size == 0:
        return False
    geo = plan.geometry
    padded = plan.padded_cost_to_goal  # an inf border: every neighbour of a cell has an index
    iy, ix = geo.rows_columns(fell)
    best = np.full(fell.size, np.inf)
    for dy, dx, step in _NEIGHBOURS:
        np.minimum(best, padded[iy + 1 + dy, ix + 1 + dx] + step * geo.cell_m, out=best)
    cx, cy = geo.centre(iy, ix)
    via = np.hypot(cx - start[0], cy - start[1]) + best
    return bool(np.any(via < plan.cost_to_goal.reshape(-1)[path[0]] - margin_m))
