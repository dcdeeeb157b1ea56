"""Generated worlds: obstacles between home and goal that nobody tuned the method for.

In the manner of the BARN benchmark (Perille et al., 2020: 300 generated navigation worlds
ranked by difficulty metrics), ``generate_suite(count, seed)`` draws worlds in the existing
TOML format, ``KINDS`` in turn (equal shares, world i of kind ``KINDS[i % 5]``):

- ``posts``: one to six cylinders (radius 0.15-0.5 m), the first on the straight line from home
  to the goal, the others within 1.5 m of it;
- ``boxes``: one to three boxes (sides 0.4-2.5 m, any yaw), the first across the line;
- ``wall_gap``: a wall across the whole arena with one gap of 1.0-1.8 m somewhere along it;
- ``staggered``: two walls from opposite sides, 1.5-2.5 m apart, each reaching 0.5-2 m past the
  straight line (an S-shaped way round their ends);
- ``u_trap``: a U (back 2-3.6 m, arms 1.2-2.4 m) opening towards home on the straight line.

Arenas are 9-12 m by 7-10 m; home is near the left wall facing the goal (within 20 deg), the
goal (radius 0.4 m) near the right wall, and two more starts lie in the left part. A draw is
kept only when it is valid: every obstacle inside the arena; home, the goal and the starts at
least ``MIN_CLEARANCE_M`` from obstacles and walls; a collision-free path from home and from
every start to the goal (``trc.worlds.planning``) that never turns more than ``MAX_GOAL_ANGLE_DEG``
(100 deg) from the direction to the goal (the trainer ends a trial beyond Theta = 120 deg as a
virtual collision, so a world whose every way round needs more is no task at all); and the
straight line from home to the goal blocked: some obstacle, grown by the robot's clearance
(0.44 m), meets the straight segment. Each world's description gives its kind and its
difficulty (``trc.worlds.difficulty``).
World i is drawn from ``numpy.random.default_rng([seed, i])``, so a suite is the same for the
same seed whatever its size; its name is ``suite_<i>_<kind>``, i with two digits up to 100
worlds and with as many as the largest number needs beyond, so that names sort in order.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hal import World, WorldError, load_world
from hal.world import Obstacle
from trc.method.trainer import DEFAULT_TRAINER
from trc.worlds.difficulty import Difficulty, difficulty, max_goal_angle
from trc.worlds.planning import Planner

KINDS = ("posts", "boxes", "wall_gap", "staggered", "u_trap")
MIN_CLEARANCE_M = 0.6  # home, goal and starts at least this far from obstacles and walls [m]
GOAL_RADIUS_M = 0.4  # [m], as in the paper's world
WALL_THICKNESS_M = 0.2  # walls across the arena [m]
TRAP_THICKNESS_M = 0.3  # the U's back and arms [m]
MAX_GOAL_ANGLE_DEG = math.degrees(DEFAULT_TRAINER.theta_max_rad) - 20.0  # the shortest path stays
# within the trainer's Theta less a margin for the robot's turning radius (0.86 m at 0.3 m/s) [deg]
MAX_ATTEMPTS = 500  # draws per world before giving up


@dataclass(frozen=True)
class Generated:
    """A generated world and its difficulty from home."""

    world: World
    kind: str
    difficulty: Difficulty
    toml: str


def _r(v: float) -> float:
    return round(float(v), 2)


class _Draw:
    """One candidate world's drawing, in the frame of the line from home to the goal."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        u = rng.uniform
        self.ax, self.ay = _r(u(9.0, 12.0)), _r(u(7.0, 10.0))
        self.home_xy = np.array([_r(u(0.9, 1.5)), _r(u(0.35, 0.65) * self.ay)])
        self.goal = np.array([_r(self.ax - u(0.9, 1.5)), _r(u(0.3, 0.7) * self.ay)])
        d = self.goal - self.home_xy
        self.length = float(np.hypot(*d))
        self.along = d / self.length  # unit vector home -> goal
        self.side = np.array([-self.along[1], self.along[0]])  # unit vector to the left
        self.angle = math.atan2(d[1], d[0])

    def at(self, t: float, lateral: float = 0.0) -> tuple[float, float]:
        """The point a fraction ``t`` along the line, ``lateral`` [m] to its left."""
        p = self.home_xy + t * self.length * self.along + lateral * self.side
        return _r(p[0]), _r(p[1])

    def line_y(self, x: float) -> float:
        """Where the straight line crosses ``x`` [m]."""
        t = (x - self.home_xy[0]) / (self.goal[0] - self.home_xy[0])
        return float(self.home_xy[1] + t * (self.goal[1] - self.home_xy[1]))

    def heading_deg(self, x: float, y: float, spread_deg: float) -> float:
        to_goal = math.degrees(math.atan2(self.goal[1] - y, self.goal[0] - x))
        return round(to_goal + float(self.rng.uniform(-spread_deg, spread_deg)))

    def line_box(self, centre: tuple[float, float], along_m: float, across_m: float) -> Obstacle:
        """A box with sides ``along_m`` along the line and ``across_m`` across it."""
        return Obstacle("box", centre, size=(_r(along_m), _r(across_m)), yaw=self.angle)


def _posts(d: _Draw) -> list[Obstacle]:
    u = d.rng.uniform
    posts = [Obstacle("cylinder", d.at(u(0.35, 0.65), u(-0.1, 0.1)), radius=_r(u(0.15, 0.5)))]
    for _ in range(int(d.rng.integers(0, 6))):
        c = Obstacle("cylinder", d.at(u(0.25, 0.75), u(-1.5, 1.5)), radius=_r(u(0.15, 0.5)))
        if all(math.dist(c.center, p.center) > c.radius + p.radius + 0.1 for p in posts):
            posts.append(c)
    return posts


def _boxes(d: _Draw) -> list[Obstacle]:
    u = d.rng.uniform

    def one(t: float, lateral: float) -> Obstacle:
        size = (_r(u(0.4, 2.5)), _r(u(0.4, 2.5)))
        return Obstacle("box", d.at(t, lateral), size=size, yaw=math.radians(round(u(0.0, 90.0))))

    boxes = [one(u(0.35, 0.65), u(-0.3, 0.3))]
    boxes += [one(u(0.2, 0.8), u(-2.0, 2.0)) for _ in range(int(d.rng.integers(0, 3)))]
    return boxes


def _wall(x: float, y0: float, y1: float) -> Obstacle:
    """A wall across the arena at ``x`` from ``y0`` to ``y1`` [m]."""
    return Obstacle("box", (_r(x), _r((y0 + y1) / 2)), size=(WALL_THICKNESS_M, _r(y1 - y0)))


def _wall_gap(d: _Draw) -> list[Obstacle]:
    u = d.rng.uniform
    x, gap = u(0.35, 0.65) * d.ax, u(1.0, 1.8)
    y = u(gap / 2 + 0.3, d.ay - gap / 2 - 0.3)
    return [_wall(x, 0.0, y - gap / 2), _wall(x, y + gap / 2, d.ay)]


def _staggered(d: _Draw) -> list[Obstacle]:
    u = d.rng.uniform
    x1 = u(0.3, 0.45) * d.ax
    x2 = x1 + u(1.5, 2.5)
    y1, y2 = d.line_y(x1), d.line_y(x2)
    e1, e2 = u(0.5, 2.0), u(0.5, 2.0)  # how far each wall reaches past the straight line [m]
    if d.rng.random() < 0.5:  # the first wall from the bottom, the second from the top
        return [_wall(x1, 0.0, min(y1 + e1, d.ay - 1.0)), _wall(x2, max(y2 - e2, 1.0), d.ay)]
    return [_wall(x1, max(y1 - e1, 1.0), d.ay), _wall(x2, 0.0, min(y2 + e2, d.ay - 1.0))]


def _u_trap(d: _Draw) -> list[Obstacle]:
    u = d.rng.uniform
    back, arm, t = u(2.0, 3.6), u(1.2, 2.4), TRAP_THICKNESS_M
    b = np.array(d.at(u(0.5, 0.65), u(-0.3, 0.3)))
    arm_c = b - (arm / 2 - t / 2) * d.along
    off = (back / 2 - t / 2) * d.side
    return [
        d.line_box((_r(b[0]), _r(b[1])), t, back),
        d.line_box((_r(arm_c[0] + off[0]), _r(arm_c[1] + off[1])), arm, t),
        d.line_box((_r(arm_c[0] - off[0]), _r(arm_c[1] - off[1])), arm, t),
    ]


_BUILDERS = {
    "posts": _posts,
    "boxes": _boxes,
    "wall_gap": _wall_gap,
    "staggered": _staggered,
    "u_trap": _u_trap,
}


def _fmt(v: float) -> str:
    return f"{v:g}"


def world_toml(
    name: str,
    description: str,
    arena: tuple[float, float],
    home: tuple[float, float, float],
    goal: tuple[float, float],
    obstacles: list[Obstacle],
    starts: list[tuple[float, float, float]],
) -> str:
    """A world file's text (headings and yaws in degrees)."""
    if '"""' in description or "\\" in description:
        raise ValueError('world_toml: description: expected no """ and no backslash')
    lines = [
        f'name = "{name}"',
        f'description = """{description}"""',
        "",
        "[arena]",
        f"size = [{_fmt(arena[0])}, {_fmt(arena[1])}]",
        "",
        "[home]",
        f"pose = [{', '.join(_fmt(v) for v in home)}]",
        "",
        "[goal]",
        f"position = [{_fmt(goal[0])}, {_fmt(goal[1])}]",
        f"radius = {_fmt(GOAL_RADIUS_M)}",
    ]
    for o in obstacles:
        lines += [
            "",
            "[[obstacles]]",
            f'shape = "{o.shape}"',
            f"center = [{_fmt(o.center[0])}, {_fmt(o.center[1])}]",
        ]
        if o.shape == "box":
            lines.append(f"size = [{_fmt(o.size[0])}, {_fmt(o.size[1])}]")
            yaw = round(math.degrees(o.yaw), 2)
            if yaw:
                lines.append(f"yaw = {_fmt(yaw)}")
        else:
            lines.append(f"radius = {_fmt(o.radius)}")
    for s in starts:
        lines += ["", "[[starts]]", f"pose = [{', '.join(_fmt(v) for v in s)}]"]
    return "\n".join(lines) + "\n"


def _inside(world: World) -> bool:
    ax, ay = world.arena
    eps = 1e-6
    return all(
        -eps <= x <= ax + eps and -eps <= y <= ay + eps for o in world.obstacles for x, y in o.footprint()
    )


def _load_text(text: str, name: str) -> World:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{name}.toml"
        path.write_text(text)
        return load_world(path)


def name_width(count: int) -> int:
    """Digits of the world numbers in a suite of ``count`` worlds, so that names sort in order:
    2 up to 100 worlds (suite_00 ... suite_99), more beyond."""
    return max(2, len(str(count - 1)))


def generate_world(index: int, seed: int, width: int = 2) -> Generated:
    """World ``index`` of the suite drawn with ``seed`` (kind ``KINDS[index % 5]``), its number
    written with ``width`` digits in its name."""
    kind = KINDS[index % len(KINDS)]
    rng = np.random.default_rng([seed, index])
    name = f"suite_{index:0{width}d}_{kind}"
    for _ in range(MAX_ATTEMPTS):
        d = _Draw(rng)
        obstacles = _BUILDERS[kind](d)
        hx, hy = float(d.home_xy[0]), float(d.home_xy[1])
        home = (hx, hy, d.heading_deg(hx, hy, 20.0))
        starts = []
        for _ in range(2):
            x, y = _r(rng.uniform(0.8, 2.5)), _r(rng.uniform(0.8, d.ay - 0.8))
            starts.append((x, y, d.heading_deg(x, y, 30.0)))
        goal = (float(d.goal[0]), float(d.goal[1]))
        text = world_toml(name, kind, (d.ax, d.ay), home, goal, obstacles, starts)
        try:
            world = _load_text(text, name)
        except WorldError:
            continue
        places = [(world.home.x, world.home.y), world.goal, *((s.x, s.y) for s in world.starts)]
        if not _inside(world) or min(world.clearance(*p) for p in places) < MIN_CLEARANCE_M:
            continue
        planner = Planner(world)
        paths = [planner.shortest(p) for p in places[:1] + places[2:]]  # from home and every start
        if not all(path.exists for path in paths):
            continue
        if any(math.degrees(max_goal_angle(world, path)) > MAX_GOAL_ANGLE_DEG for path in paths):
            continue
        diff = difficulty(world, planner=planner)
        if diff.line_obstacles == 0:
            continue
        description = f"Generated ({kind}, suite seed {seed}, world {index}): {diff.describe()}."
        text = world_toml(name, description, (d.ax, d.ay), home, goal, obstacles, starts)
        return Generated(_load_text(text, name), kind, diff, text)
    raise RuntimeError(
        f"generate_world: no valid {kind} world in {MAX_ATTEMPTS} draws (seed {seed}, world {index})"
    )


def kind_of(world: World) -> str:
    """The kind of a generated world (from its description), ``"hand-made"`` for others."""
    prefix = "Generated ("
    if world.description.startswith(prefix):
        kind = world.description[len(prefix) :].split(",", 1)[0]
        if kind in KINDS:
            return kind
    return "hand-made"


def generate_suite(count: int, seed: int) -> list[Generated]:
    """``count`` worlds drawn with ``seed``, ``KINDS`` in turn."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"generate: --count: expected an integer >= 1, got {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"generate: --seed: expected an integer >= 0, got {seed!r}")
    width = name_width(count)
    return [generate_world(i, seed, width) for i in range(count)]
