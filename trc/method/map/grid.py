"""The robot's own map: a log-odds occupancy grid of what its sonars and bumpers sensed.

Moravec and Elfes (1985), in the form of Thrun, Burgard and Fox, *Probabilistic Robotics*,
ch. 9: each cell holds the log odds l = log(p / (1 - p)) that it is occupied, 0 (p = 1/2) where
nothing was sensed, and every reading adds its inverse sensor model's log odds to the cells it
says something about (``inverse_sonar``), clamped to +- ``GridConfig.l_bound`` so that a cell can
change its mind. The update is on the estimated pose, never the true one.

The inverse model of one sonar reading z (table 9.2 of the book, on a fan of sample points):

- cells inside the cone nearer than z - alpha / 2 are free (``l_free``); a time-out reading
  (z at the sonar's maximum range) frees its cone out to ``timeout_free_m`` (0.5 m by default;
  the time-out's own range, 2 m, frees the whole cone) and marks nothing occupied: with a sonar
  that smooth walls met at a glancing angle do not answer (``hal.simconfig.SonarModel``), a
  time-out is no evidence that the far part of its cone is free;
- cells at the arc, |r - z| <= alpha / 2, are occupied (``l_occupied``), but only within
  ``arc_half_angle_rad`` of the beam axis. A sonar answers with the nearest echo anywhere in its
  20 deg cone; marking the whole arc would close every gap narrower than the arc (0.7 m at 2 m)
  whenever the cone's edge touches a gap's side. Near the axis the mark falls where most echoes
  come from, and the free cones of the sonars that look through a gap clear what one off-axis echo
  marked wrongly: a 1 m gap in a wall stays open (``tests/test_mapping.py``);
- a pressed bumper marks the cells just beyond its panel occupied.

Grid cells are indexed ``[iy, ix]`` (rows along y, as an image), cell (0, 0) with its lower-left
corner at ``origin``, or by the flat index ``iy * nx + ix``; ``GridGeometry`` does every conversion
between points, cells and flat indices, for the grid and the planner alike. Everything here is a
pure function of arrays or a small class holding one array; nothing knows the world file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hal import Pose, RobotSpec
from trc.method.observation import Array, Indices


@dataclass(frozen=True)
class GridConfig:
    """The map's resolution and its sensor model's figures."""

    cell_m: float = 0.1  # side of a cell [m]
    margin_m: float = 0.5  # the map reaches this far beyond the arena (dead-reckoning drift) [m]
    l_occupied: float = 0.85  # log odds a reading adds to a cell at its arc [1]
    l_free: float = -0.8  # log odds a reading adds to a cell inside its cone nearer than the arc [1]
    l_bumper: float = 2.0  # log odds a pressed bumper adds to the cells beyond its panel [1]
    l_bound: float = 4.0  # log odds kept within +- this [1]
    arc_depth_m: float = 0.1  # alpha: depth of the arc a reading marks occupied [m]
    arc_half_angle_rad: float = math.radians(3.0)  # the arc is marked within this of the beam axis [rad]
    occupied_above: float = 0.4  # a cell with log odds above this is an obstacle to the planner [1]
    # a time-out frees its cone out to this, at most to its range [m]: a Polaroid-type sonar's
    # time-out is no evidence of free space beyond it (a smooth wall met obliquely sends no echo)
    timeout_free_m: float = 0.5

    def __post_init__(self) -> None:
        # the settings that extend these (PlannerConfig, MapConfig) name themselves in the messages
        check_positive(self, ("cell_m", "l_occupied", "l_bumper", "l_bound", "arc_depth_m", "timeout_free_m"))
        check_within(self, ("cell_m", 0.02, 1.0, "0.02 to 1 m"), ("margin_m", 0.0, 10.0, "0 to 10 m"))
        check_within(self, ("arc_half_angle_rad", 0.0, math.pi / 2, "0 to pi/2 rad"))
        name = type(self).__name__
        if not (math.isfinite(self.l_free) and self.l_free < 0):
            raise ValueError(f"{name}.l_free: expected a finite number < 0, got {self.l_free!r}")
        if not 0 <= self.occupied_above < self.l_bound:
            expected = f"0 <= it < l_bound ({self.l_bound:g})"
            raise ValueError(f"{name}.occupied_above: expected {expected}, got {self.occupied_above!r}")


def check_positive(cfg: object, names: tuple[str, ...]) -> None:
    """A ``ValueError`` naming the first of the fields ``names`` of ``cfg`` that is not a finite
    number > 0."""
    for name in names:
        value = getattr(cfg, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{type(cfg).__name__}.{name}: expected a finite number > 0, got {value!r}")


def check_within(cfg: object, *bounds: tuple[str, float, float, str]) -> None:
    """A ``ValueError`` naming the first field of ``bounds`` (name, low, high, the range in words)
    whose value in ``cfg`` lies outside [low, high]."""
    for name, low, high, words in bounds:
        value = getattr(cfg, name)
        if not low <= value <= high:
            raise ValueError(f"{type(cfg).__name__}.{name}: expected {words}, got {value!r}")


@dataclass(frozen=True)
class GridGeometry:
    """Where the grid lies: its lower-left corner [m], its cell [m] and its shape (rows, columns)."""

    origin: tuple[float, float]
    cell_m: float
    shape: tuple[int, int]  # (ny, nx)

    @staticmethod
    def cells_covering(arena: tuple[float, float], cfg: GridConfig) -> float:
        """How many cells ``covering`` gives (about), as a float: known for any arena, however
        large, before anything is made."""
        nx, ny = ((side + 2 * cfg.margin_m) / cfg.cell_m + 1 for side in arena)
        return nx * ny

    @classmethod
    def covering(cls, arena: tuple[float, float], cfg: GridConfig) -> GridGeometry:
        """The grid over the arena [0, W] x [0, H] and ``cfg.margin_m`` around it."""
        nx = math.ceil((arena[0] + 2 * cfg.margin_m) / cfg.cell_m)
        ny = math.ceil((arena[1] + 2 * cfg.margin_m) / cfg.cell_m)
        return cls((-cfg.margin_m, -cfg.margin_m), cfg.cell_m, (ny, nx))

    def cells(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[Indices, Indices, npt.NDArray[np.bool_]]:
        """Row and column of the cells holding the points (x, y) [m], and which lie in the grid."""
        ix = np.floor((np.asarray(x, dtype=float) - self.origin[0]) / self.cell_m).astype(np.int64)
        iy = np.floor((np.asarray(y, dtype=float) - self.origin[1]) / self.cell_m).astype(np.int64)
        inside = (ix >= 0) & (iy >= 0) & (ix < self.shape[1]) & (iy < self.shape[0])
        return iy, ix, inside

    def index(self, iy: Indices, ix: Indices) -> Indices:
        """The flat indices of the cells (iy, ix)."""
        return iy * self.shape[1] + ix

    def rows_columns(self, index: Indices) -> tuple[Indices, Indices]:
        """Row and column of the cells of the flat indices ``index``."""
        iy, ix = np.divmod(index, self.shape[1])
        return iy, ix

    def centre(self, iy: Any, ix: Any) -> tuple[Any, Any]:
        """The centre's x and y [m] of the cell (iy, ix), or the centres of arrays of rows and
        columns."""
        return self.origin[0] + (ix + 0.5) * self.cell_m, self.origin[1] + (iy + 0.5) * self.cell_m

    def cell_of(self, point: tuple[float, float]) -> int:
        """The flat index of the cell holding ``point`` [m], clipped into the grid."""
        iy, ix, _ = self.cells(np.clip(point[0], *self._span(0)), np.clip(point[1], *self._span(1)))
        return int(iy) * self.shape[1] + int(ix)

    def _span(self, axis: int) -> tuple[float, float]:
        """The grid's extent along x (0) or y (1), less a hair, for clipping points into it [m]."""
        lo = self.origin[axis]
        hi = lo + self.shape[1 - axis] * self.cell_m
        return lo + 1e-9, hi - 1e-9

    def outside(self, arena: tuple[float, float]) -> npt.NDArray[np.bool_]:
        """(ny, nx) the cells whose centre lies outside the arena [0, W] x [0, H]."""
        ny, nx = self.shape
        xs, ys = self.centre(np.arange(ny), np.arange(nx))
        out_x = (xs < 0) | (xs > arena[0])
        out_y = (ys < 0) | (ys > arena[1])
        return out_y[:, None] | out_x[None, :]

    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m], for ``imshow``."""
        x0, y0 = self.origin
        return x0, x0 + self.shape[1] * self.cell_m, y0, y0 + self.shape[0] * self.cell_m


@dataclass(frozen=True)
class SonarFan:
    """Sample points of every sonar's cone in the robot's frame, from ``fan``."""

    sonar: npt.NDArray[np.int64]  # (n,) the sonar each point belongs to
    x: Array  # (n,) [m], base frame
    y: Array  # (n,) [m]
    r: Array  # (n,) distance from the sonar [m]
    on_axis: npt.NDArray[np.bool_]  # (n,) within the arc's half angle of the beam axis


def fan(spec: RobotSpec, cfg: GridConfig) -> SonarFan:
    """Points sampling each sonar's cone out to its maximum range, at most a cell apart across
    and along the beam (in the base frame: they move with the robot)."""
    half, z_max, step = spec.sonar_cone_half_angle, spec.sonar_max_range_m, cfg.cell_m
    n_rays = max(3, math.ceil(2 * half * z_max / step) + 1) | 1  # odd: one ray on the axis
    offsets = np.linspace(-half, half, n_rays)
    ranges = np.arange(step / 2, z_max + cfg.arc_depth_m / 2, step)
    sonar, xs, ys, rs, axis = [], [], [], [], []
    for k, s in enumerate(spec.sonars):
        ang = s.yaw + offsets[:, None] + 0 * ranges[None, :]
        r = np.broadcast_to(ranges[None, :], ang.shape)
        sonar.append(np.full(ang.size, k))
        xs.append((s.x + r * np.cos(ang)).ravel())
        ys.append((s.y + r * np.sin(ang)).ravel())
        rs.append(r.ravel())
        axis.append(
            np.broadcast_to(np.abs(offsets)[:, None] <= cfg.arc_half_angle_rad + 1e-12, ang.shape).ravel()
        )
    return SonarFan(
        np.concatenate(sonar),
        np.concatenate(xs),
        np.concatenate(ys),
        np.concatenate(rs),
        np.concatenate(axis),
    )


def inverse_sonar(
    fan_points: SonarFan, ranges: npt.ArrayLike, z_max: float, cfg: GridConfig
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Which of the fan's points the readings ``ranges`` (n_sonars,) [m] say are free and which
    occupied (table 9.2 of *Probabilistic Robotics*, the arc only near the beam axis)."""
    z = np.asarray(ranges, dtype=float)[fan_points.sonar]
    timeout = z >= z_max - 1e-9
    half = cfg.arc_depth_m / 2
    free = fan_points.r < np.where(timeout, min(z_max, cfg.timeout_free_m), z - half)
    occupied = ~timeout & (np.abs(fan_points.r - z) <= half) & fan_points.on_axis
    return free, occupied


def to_world(pose: Pose, x: Array, y: Array) -> tuple[Array, Array]:
    """Points of the base frame (x, y) [m] in the world frame at ``pose``."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return pose.x + c * x - s * y, pose.y + s * x + c * y


def distinct(keys: Indices, scratch: Indices) -> Indices:
    """``keys`` (each in [0, len(scratch))) with repeats dropped, in no sorted order, without a
    sort: each key's slot of ``scratch`` takes the position of its last occurrence, and a key is
    kept where it is that occurrence (``scratch`` is overwritten, never read before written)."""
    position = np.arange(keys.size)
    scratch[keys] = position
    return keys[scratch[keys] == position]


def log_odds_update(logodds: npt.ArrayLike, evidence: npt.ArrayLike, bound: float) -> Array:
    """l + the evidence of a period's inverse models, clamped to +- ``bound`` (so that a cell
    sensed a hundred times still changes its mind after a few readings)."""
    return np.clip(np.asarray(logodds, dtype=float) + np.asarray(evidence, dtype=float), -bound, bound)


def bumper_points(spec: RobotSpec, pressed: npt.ArrayLike, depth_m: float) -> tuple[Array, Array]:
    """Points (base frame) just beyond the pressed bumper panels: three along each panel's face,
    ``depth_m`` outside it."""
    xs, ys = [], []
    for b, on in zip(spec.bumpers, np.asarray(pressed, dtype=bool), strict=True):
        if not on:
            continue
        cx, cy = b.center[0], b.center[1]
        sx, sy = b.size[0], b.size[1]
        if sx < sy:  # a panel facing forward: its face is at x = cx + sx / 2
            for t in (-0.4, 0.0, 0.4):
                xs.append(cx + sx / 2 + depth_m)
                ys.append(cy + t * sy)
        else:  # a panel facing sideways: outwards along y
            side = math.copysign(1.0, cy)
            for t in (-0.4, 0.0, 0.4):
                xs.append(cx + t * sx)
                ys.append(cy + side * (sy / 2 + depth_m))
    return np.array(xs), np.array(ys)


class OccupancyGrid:
    """The log-odds grid and its update from one ``Reading`` on the estimated pose.

    ``version`` counts the updates that changed which cells are obstacles to the planner
    (log odds above ``GridConfig.occupied_above``): a plan made at one version holds until the
    next.
    """

    def __init__(self, spec: RobotSpec, arena: tuple[float, float], cfg: GridConfig) -> None:
        self.spec, self.cfg, self.arena = spec, cfg, arena
        self.geometry = GridGeometry.covering(arena, cfg)
        self._outside = self.geometry.outside(arena)
        self.logodds = np.zeros(self.geometry.shape)
        self.version = 0
        self._fan = fan(spec, cfg)
        self._scratch = np.zeros(self.logodds.size * spec.n_sonars, dtype=np.int64)
        self._mark = np.zeros(self.logodds.size, dtype=bool)
        self._changes: list[Indices] | None = []  # see ``take_changes``

    def occupied(self) -> npt.NDArray[np.bool_]:
        """(ny, nx) the cells that are obstacles to the planner: those the map shows occupied and
        those outside the arena (the robot knows the arena it works in, as it knows its goal; the
        map's margin beyond it only keeps what a drifting estimate senses there)."""
        return (self.logodds > self.cfg.occupied_above) | self._outside

    def update(self, pose: Pose, sonar_ranges: npt.ArrayLike, bumpers: npt.ArrayLike) -> None:
        """One control period's reading, sensed at the estimated ``pose``: the period's evidence
        summed per cell (each sonar counted once per cell, a cell at any sonar's arc or beyond a
        pressed bumper not freed by another's cone), then added and clamped."""
        cfg, geo, n = self.cfg, self.geometry, self.spec.n_sonars
        fp, scratch, mark = self._fan, self._scratch, self._mark
        free, occ = inverse_sonar(fp, sonar_ranges, self.spec.sonar_max_range_m, cfg)
        wx, wy = to_world(pose, fp.x, fp.y)
        iy, ix, inside = geo.cells(wx, wy)
        key = geo.index(iy, ix) * n + fp.sonar
        free_cells = distinct(key[free & inside], scratch) // n
        occ_cells = distinct(key[occ & inside], scratch) // n
        bump_cells = np.zeros(0, dtype=np.int64)
        bx, by = bumper_points(self.spec, bumpers, cfg.cell_m / 2)
        if bx.size:
            bx, by = to_world(pose, bx, by)
            biy, bix, binside = geo.cells(bx, by)
            bump_cells = distinct(geo.index(biy, bix)[binside], scratch)
        if occ_cells.size or bump_cells.size:  # what a period senses occupied, it does not free
            mark[occ_cells] = True
            mark[bump_cells] = True
            free_cells = free_cells[~mark[free_cells]]
            mark[occ_cells] = False
            mark[bump_cells] = False
        parts = [free_cells, occ_cells, bump_cells]
        weights = [cfg.l_free, cfg.l_occupied, cfg.l_bumper]
        cells = np.concatenate(parts)
        if cells.size == 0:
            return
        values = np.concatenate([np.full(p.size, w) for p, w in zip(parts, weights, strict=True)])
        touched = distinct(cells, scratch)
        increments = np.bincount(cells, weights=values, minlength=self.logodds.size)[touched]
        view = self.logodds.reshape(-1)
        before = view[touched] > cfg.occupied_above
        view[touched] = log_odds_update(view[touched], increments, cfg.l_bound)
        changed = touched[before != (view[touched] > cfg.occupied_above)]
        if changed.size:
            self.version += 1
            if self._changes is not None:  # None: everything changed since the last take
                self._changes.append(changed)

    def take_changes(self) -> Indices | None:
        """The flat indices of the cells that became or stopped being obstacles since the last
        call, or ``None`` where the whole grid may have changed (a ``load``)."""
        if self._changes is None:
            self._changes = []
            return None
        out = np.unique(np.concatenate(self._changes)) if self._changes else np.zeros(0, dtype=np.int64)
        self._changes = []
        return out

    def check(self, logodds: Array) -> None:
        """A one-line ``ValueError`` where ``logodds`` is no map this grid could hold: another
        shape, a value that is not finite, or one beyond the evidence clamp (``l_bound``)."""
        if logodds.shape != self.geometry.shape:
            raise ValueError(
                f"expected a grid of shape {self.geometry.shape} (the arena's cells of {self.cfg.cell_m:g} m "
                f"and {self.cfg.margin_m:g} m beyond), got {logodds.shape}"
            )
        bad = ~np.isfinite(logodds)
        if bad.any():
            iy, ix = (int(i) for i in np.argwhere(bad)[0])
            raise ValueError(f"expected finite log odds, got {logodds[iy, ix]} at row {iy}, column {ix}")
        over = np.abs(logodds) > self.cfg.l_bound
        if over.any():
            iy, ix = (int(i) for i in np.argwhere(over)[0])
            raise ValueError(
                f"expected log odds within +-{self.cfg.l_bound:g} (GridConfig.l_bound), got "
                f"{logodds[iy, ix]:g} at row {iy}, column {ix}"
            )

    def load(self, logodds: Array) -> None:
        """Replace the grid (a resumed run's map); a ``ValueError`` for what it could not hold
        (``check``)."""
        logodds = np.asarray(logodds, dtype=float)
        try:
            self.check(logodds)
        except ValueError as exc:
            raise ValueError(f"OccupancyGrid.load: {exc}") from None
        self.logodds = logodds.copy()
        self.version += 1
        self._changes = None
