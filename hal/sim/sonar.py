"""The specular sonar: what a Polaroid-type sonar hears of the simulated world (``SonarModel``).

Each sonar's fan of rays is cast as for the ideal sonar (one ``rayTestBatch``); then, per ray,
the incidence angle from the hit's normal decides what comes back: within the critical angle
the surface echoes the ray; beyond it the ray is reflected away, and followed once (a second
``rayTestBatch`` of the reflected rays): where it meets a second surface within the critical
angle, the echo comes back the way it went, from the two legs' lengths together, or where it
sends the ray on back to the sonar, from half the path out, across and home. The corners of the
free space (``echoing_corners``: convex ones diffract, concave ones return the pulse off both
faces as a corner reflector does, from its tip) and the side of a cylinder facing the sonar
echo from any angle where the sonar's beam holds them and nothing stands between (a ray to
each, in the second batch). A sonar reads its nearest echo within the time-out, the time-out
exactly where it hears none.

The pure geometry is in functions (``incidence_cosines``, ``reflect``, ``in_beam``,
``echoing_corners``);
``SpecularSonar`` holds the world's corners and cylinders and casts for one ``SimRobot``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.sim.scene import RAY_START_OFFSET_M, Body
from hal.simconfig import SonarModel
from hal.world import Obstacle

Array = npt.NDArray[np.float64]
Point = tuple[float, float]

SURFACE_LIFT_M = 1e-4  # a reflected ray starts this far off the surface it left [m]
SHORT_OF_TARGET_M = 0.01  # a ray to a corner or a cylinder ends this far before it [m]
CORNER_CLEAR_M = 0.01  # a corner's surroundings are judged this far around it [m]
CORNER_PROBES = 72  # points around a corner judging how much of its surroundings are free
CORNER_FLAT = 0.05  # a corner whose free share is within this of a half is part of a face


class RayFate(IntEnum):
    """What became of one ray of a sonar's fan."""

    NOTHING = 0  # it met nothing within the time-out
    ECHO = 1  # the surface it met echoed it
    AWAY = 2  # the surface sent it away, and nothing echoed it back
    BOUNCE = 3  # the surface sent it away, to a second surface that echoed it back


# -- the geometry, as pure functions ----------------------------------------------------------------
def incidence_cosines(directions: Array, normals: Array) -> Array:
    """cos of the angle between each ray and the normal of the surface it met, (n,): 1 head-on."""
    return np.clip(-np.einsum("ij,ij->i", directions, normals), -1.0, 1.0)


def reflect(directions: Array, normals: Array) -> Array:
    """The mirror images of unit ``directions`` (n, 3) in surfaces of unit ``normals`` (n, 3)."""
    return directions - 2.0 * np.einsum("ij,ij->i", directions, normals)[:, None] * normals


def in_beam(
    sensors: Array, axes: Array, points: Array, half_angle: float, reach: float
) -> npt.NDArray[np.bool_]:
    """Which of the ``points`` (n, k, 2) each sonar at ``sensors`` (n, 2), pointing along unit
    ``axes`` (n, 2), holds in its beam (within ``half_angle`` [rad] of its axis) and range
    (``reach`` [m]): (n, k)."""
    offset = points - sensors[:, None, :]
    dist = np.hypot(offset[..., 0], offset[..., 1])
    along = offset[..., 0] * axes[:, None, 0] + offset[..., 1] * axes[:, None, 1]
    return (along >= dist * math.cos(half_angle)) & (dist <= reach) & (dist > 0.0)


def _crossing(a: Point, b: Point, c: Point, d: Point) -> Point | None:
    """Where the segments ab and cd cross, or ``None``."""
    rx, ry, sx, sy = b[0] - a[0], b[1] - a[1], d[0] - c[0], d[1] - c[1]
    den = rx * sy - ry * sx
    if abs(den) < 1e-12:
        return None
    t = ((c[0] - a[0]) * sy - (c[1] - a[1]) * sx) / den
    u = ((c[0] - a[0]) * ry - (c[1] - a[1]) * rx) / den
    if -1e-9 <= t <= 1 + 1e-9 and -1e-9 <= u <= 1 + 1e-9:
        return a[0] + t * rx, a[1] + t * ry
    return None


def _inside(o: Obstacle, x: float, y: float) -> bool:
    """Whether (x, y) lies strictly inside the obstacle ``o`` (not on its face)."""
    dx, dy = x - o.center[0], y - o.center[1]
    if o.shape == "cylinder":
        return math.hypot(dx, dy) < o.radius - 1e-9
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return abs(lx) < o.size[0] / 2 - 1e-9 and abs(ly) < o.size[1] / 2 - 1e-9


def echoing_corners(arena: tuple[float, float], obstacles: list[Obstacle]) -> Array:
    """The corners of the free space among the ``obstacles`` in ``arena`` [m] that echo from any angle
    (m, 2) [m]: the vertices of its boundary (the arena's corners, the boxes' corners, where a box's
    side meets a wall or another box's side) whose free surroundings are not a half plane: a box's
    corner in the open diffracts (convex), a corner where a box meets a wall or another box
    returns the pulse off both faces, as a corner reflector does (concave); where two faces
    continue one plane (boxes side by side, a box's corner on a wall that its side continues)
    there is no corner. Judged by the share of ``CORNER_PROBES`` points ``CORNER_CLEAR_M`` around
    the vertex that lie in free space: a half plane is a half."""
    ax, ay = arena
    boxes = [o for o in obstacles if o.shape == "box"]
    walls = [(0.0, 0.0), (ax, 0.0), (ax, ay), (0.0, ay)]
    bodies = [walls, *(b.footprint() for b in boxes)]
    edges = [[(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))] for poly in bodies]
    points: list[Point] = [p for poly in bodies for p in poly]
    for i, first in enumerate(edges):
        for second in edges[i + 1 :]:
            points += [q for e in first for f in second if (q := _crossing(*e, *f)) is not None]
    angles = np.linspace(0.0, 2 * math.pi, CORNER_PROBES, endpoint=False)
    out: dict[tuple[float, float], Point] = {}
    for x, y in points:
        if not (-1e-9 <= x <= ax + 1e-9 and -1e-9 <= y <= ay + 1e-9):
            continue
        if any(_inside(o, x, y) for o in obstacles):  # buried in another obstacle
            continue
        px, py = x + CORNER_CLEAR_M * np.cos(angles), y + CORNER_CLEAR_M * np.sin(angles)
        solid = (px < 0) | (py < 0) | (px > ax) | (py > ay)
        for b in obstacles:
            solid |= np.array([b.distance(u, v) <= 0.0 for u, v in zip(px, py, strict=True)])
        free = 1.0 - float(solid.mean())
        if free > 0.0 and abs(free - 0.5) > CORNER_FLAT:
            out.setdefault((round(x, 6), round(y, 6)), (x, y))
    return np.array(list(out.values()), dtype=float).reshape(-1, 2)


@dataclass
class SonarTrace:
    """Every ray of one reading, in the world frame: where each started and went first, its fate,
    where its reflection went (NaN where it had none), the range it was heard at (NaN: not
    heard); the corners and cylinders heard (sonar index, point); and each sonar's reading."""

    start: Array  # (n, 3) [m]
    end: Array  # (n, 3): the first hit, or the time-out's end [m]
    fate: npt.NDArray[np.int_]  # (n,) RayFate
    bounce_end: Array  # (n, 3) [m]
    heard_m: Array  # (n,) [m]
    edges: list[tuple[int, tuple[float, float]]]
    ranges: Array  # (n_sonars,) [m]


class SpecularSonar:
    """The specular model for one simulated robot (module docstring)."""

    def __init__(self, robot: Body, model: SonarModel) -> None:
        self.robot = robot
        self.model = model
        spec = robot.spec
        self.k = robot.config.rays_per_sonar
        self.max_range = spec.sonar_max_range_m
        self.cos_critical = math.cos(math.radians(model.critical_angle_deg))
        d = robot.ray_to - robot.ray_from
        self._dirs_base = d / np.linalg.norm(d, axis=1, keepdims=True)  # (n, 3) base frame
        self._sensors_base = np.array([(s.x, s.y, s.z) for s in spec.sonars])
        self._axes_base = np.array([(math.cos(s.yaw), math.sin(s.yaw)) for s in spec.sonars])
        world = robot.world
        cylinders = [(o.center[0], o.center[1], o.radius) for o in world.obstacles if o.shape == "cylinder"]
        self._corners = echoing_corners(world.arena, list(world.obstacles))
        self._cylinders = np.array(cylinders, dtype=float).reshape(-1, 3)

    def ranges(self) -> Array:
        """Each sonar's reading [m]: its nearest echo, the time-out where it hears none."""
        return self.trace(whole=False).ranges

    def trace(self, whole: bool = True) -> SonarTrace:
        """Every ray of the reading followed (``whole``), or (not ``whole``) only the second legs
        and the corners that could be heard before a sonar's nearest direct echo: a bounce's path
        is at least its first leg, a corner's range its own, so the readings are the same (a test
        checks it) and a reading costs less."""
        robot, model = self.robot, self.model
        hits = robot.cast_rays()
        n, k, reach = len(hits), self.k, self.max_range
        ids, _, frac_t, pos_t, normal_t = zip(*hits, strict=True)
        hit = np.asarray(ids) >= 0
        frac = np.asarray(frac_t, dtype=float)
        pos = np.asarray(pos_t, dtype=float)
        normal = np.asarray(normal_t, dtype=float)
        c = robot.client
        com_t, orn = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=c)
        com = np.array(com_t)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        dirs = self._dirs_base @ rot.T
        starts = robot.ray_from_com @ rot.T + com
        dist = frac * robot.ray_length + RAY_START_OFFSET_M
        ends = np.where(hit[:, None], pos, starts + dirs * robot.ray_length)
        echo = hit & (incidence_cosines(dirs, normal) >= self.cos_critical)
        fate = np.where(echo, RayFate.ECHO, np.where(hit, RayFate.AWAY, RayFate.NOTHING)).astype(int)
        heard = np.where(echo, dist, np.inf)
        direct = heard.reshape(-1, k).min(axis=1)  # each sonar's nearest direct echo [m]
        bound = np.full(n, np.inf) if whole else np.repeat(direct, k)  # what a second leg must beat
        bounce_end = np.full((n, 3), np.nan)
        # the second batch: the reflected rays, then a ray to each corner and cylinder in a beam
        sent = hit & ~echo & (dist < reach) & (dist < bound)
        away = np.flatnonzero(sent) if model.bounce else np.zeros(0, dtype=int)
        origins = pos[away] + SURFACE_LIFT_M * normal[away]
        mirrored = reflect(dirs[away], normal[away])
        batch_from, batch_to = [origins], [origins + mirrored * reach]
        t_sonar, t_point, t_range = self._targets(rot, com) if model.edges else (np.zeros(0, int),) * 3
        if not whole:  # a corner no nearer than the sonar's direct echo is not its reading
            keep = t_range < direct[t_sonar]
            t_sonar, t_point, t_range = t_sonar[keep], t_point[keep], t_range[keep]
        if len(t_sonar):
            z = starts[::k, 2][t_sonar]
            frm = np.column_stack([self._sensor_positions(rot, com)[t_sonar], z])
            point = np.column_stack([t_point, z])
            unit = (point - frm) / np.linalg.norm(point - frm, axis=1, keepdims=True)
            batch_from.append(frm)
            short = np.minimum(SHORT_OF_TARGET_M, t_range / 2)[:, None]  # a corner nearer than 1 cm too
            batch_to.append(point - short * unit)
        ranges = np.full(robot.spec.n_sonars, np.inf)
        edges: list[tuple[int, tuple[float, float]]] = []
        if len(away) or len(t_sonar):
            second = p.rayTestBatch(np.concatenate(batch_from), np.concatenate(batch_to), physicsClientId=c)
            m = len(away)
            ids2, _, frac2, where_t, normal2_t = zip(*second, strict=True)
            # the robot's own body sends nothing back (its sonars are in its front panel)
            met_all = (np.asarray(ids2) >= 0) & (np.asarray(ids2) != robot.body_id)
            if m:
                met = met_all[:m]
                leg = np.asarray(frac2[:m], dtype=float) * reach
                where = np.asarray(where_t[:m], dtype=float)
                normal2 = np.asarray(normal2_t[:m], dtype=float)
                bounce_end[away] = np.where(met[:, None], where, origins + mirrored * reach)
                # the second surface echoes it back the way it came, or sends it on to the sonar
                # itself (two surfaces meeting in a concave corner return it from any side)
                straight = met & (incidence_cosines(mirrored, normal2) >= self.cos_critical)
                onward = reflect(mirrored, normal2)
                home = starts[away] - RAY_START_OFFSET_M * dirs[away] - where  # to the sonar itself
                home_m = np.linalg.norm(home, axis=1)
                returning = np.einsum("ij,ij->i", onward, home)  # the last leg, to abreast of the sonar
                corner = met & ~straight & (returning >= self.cos_critical * home_m)
                # the pulse's path out, across and home, halved: never nearer than its first leg
                back = np.where(
                    straight, dist[away] + leg, np.where(corner, (dist[away] + leg + home_m) / 2, np.inf)
                )
                heard_now = back <= reach
                fate[away[heard_now]] = RayFate.BOUNCE
                heard[away] = np.where(heard_now, back, np.inf)
            clear = ~met_all[m:]  # nothing between the sonar and the corner
            np.minimum.at(ranges, t_sonar[clear], t_range[clear])
            heard_edges = zip(t_sonar[clear], t_point[clear], strict=True)
            edges = [(int(i), (float(x), float(y))) for i, (x, y) in heard_edges]
        ranges = np.minimum(ranges, heard.reshape(-1, k).min(axis=1))
        ranges = np.where(np.isfinite(ranges), ranges, reach)
        return SonarTrace(
            starts, ends, fate, bounce_end, np.where(np.isfinite(heard), heard, np.nan), edges, ranges
        )

    def _sensor_positions(self, rot: Array, com: Array) -> Array:
        """The sonars' positions in the world's plane (n, 2) [m]."""
        local = self._sensors_base - self.robot.com_offset
        return (local @ rot.T + com)[:, :2]

    def _targets(self, rot: Array, com: Array) -> tuple[npt.NDArray[np.int_], Array, Array]:
        """Every corner (``echoing_corners``) and cylinder side facing a sonar that its beam holds within
        the time-out: the sonar (m,), the point (m, 2) [m] and its range (m,) [m]."""
        sensors = self._sensor_positions(rot, com)
        axes = self._axes_base @ rot[:2, :2].T
        half, n = self.robot.spec.sonar_cone_half_angle, len(sensors)
        sonars, points, ranges = [np.zeros(0, dtype=int)], [np.zeros((0, 2))], [np.zeros(0)]
        if len(self._corners):
            corners = np.broadcast_to(self._corners, (n, *self._corners.shape))
            i, j = np.nonzero(in_beam(sensors, axes, corners, half, self.max_range))
            xy = self._corners[j]
            sonars.append(i)
            points.append(xy)
            ranges.append(np.hypot(xy[:, 0] - sensors[i, 0], xy[:, 1] - sensors[i, 1]))
        if len(self._cylinders):
            centres, radii = self._cylinders[:, :2], self._cylinders[:, 2]
            offset = sensors[:, None, :] - centres[None, :, :]  # (n, c, 2)
            d = np.hypot(offset[..., 0], offset[..., 1])
            near = centres + offset * (radii / np.maximum(d, 1e-12))[..., None]  # the side facing each
            held = in_beam(sensors, axes, near, half, self.max_range) & (d > radii)
            i, j = np.nonzero(held)
            sonars.append(i)
            points.append(near[i, j])
            ranges.append(d[i, j] - radii[j])
        return np.concatenate(sonars), np.concatenate(points), np.concatenate(ranges)
