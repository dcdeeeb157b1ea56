"""World files: the arena, the home pose, the goal and the obstacles, in TOML.

The format (see the README): coordinates in metres from the arena's lower-left corner,
headings in degrees counter-clockwise from +x, walls along the arena border. ``load_world``
validates every field and raises ``WorldError`` with a one-line message naming the file and
the field: ``paper.toml: obstacles[1].size: expected 2 positive numbers [m], got [1.0]``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from hal.errors import WorldError
from hal.types import Pose

#: The shipped worlds and the generated suite (``suite/``), inside the package
#: (``importlib.resources``; ``experiments/worlds`` of a checkout links here).
WORLDS_DIR = Path(str(resources.files("hal") / "worlds"))
DEFAULT_WORLD = WORLDS_DIR / "paper.toml"
ROBOT_HALF_SIDE_M = 0.30  # half the side of the robot's square body: inside this, it overlaps [m]
ROBOT_CLEARANCE_M = 0.44  # half the diagonal of the TRC's footprint with bumpers [m]
DEFAULT_OBSTACLE_HEIGHT_M = 1.0
WALL_HEIGHT_M = 1.0
WALL_THICKNESS_M = 0.1
LABELS = ("name", "description")  # a world's fields that name it without changing its task


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A box (``size``, ``yaw``) or a cylinder (``radius``) standing on the floor."""

    shape: str  # "box" or "cylinder"
    center: tuple[float, float]  # [m]
    size: tuple[float, float] = (0.0, 0.0)  # box x, y extent [m]
    radius: float = 0.0  # cylinder radius [m]
    yaw: float = 0.0  # box rotation [rad]
    height: float = DEFAULT_OBSTACLE_HEIGHT_M  # [m]

    def distance(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the obstacle's footprint, 0 inside it."""
        dx, dy = x - self.center[0], y - self.center[1]
        if self.shape == "cylinder":
            return max(0.0, math.hypot(dx, dy) - self.radius)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy  # into the box frame
        ex = max(0.0, abs(lx) - self.size[0] / 2)
        ey = max(0.0, abs(ly) - self.size[1] / 2)
        return math.hypot(ex, ey)

    def footprint(self) -> list[tuple[float, float]]:
        """Corners of a box, or 48 points around a cylinder [m], counter-clockwise."""
        cx, cy = self.center
        if self.shape == "cylinder":
            return [
                (cx + self.radius * math.cos(a), cy + self.radius * math.sin(a))
                for a in (2 * math.pi * k / 48 for k in range(48))
            ]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.size[0] / 2, self.size[1] / 2
        return [
            (cx + c * px - s * py, cy + s * px + c * py)
            for px, py in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))
        ]


@dataclass(frozen=True)
class World:
    """A validated world file."""

    name: str
    description: str
    arena: tuple[float, float]  # x, y extent [m]
    home: Pose
    goal: tuple[float, float]  # [m]
    goal_radius: float  # [m]
    obstacles: tuple[Obstacle, ...]
    starts: tuple[Pose, ...]
    path: str = ""

    def clearance(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the nearest obstacle or wall."""
        walls = min(x, y, self.arena[0] - x, self.arena[1] - y)
        return min([walls, *(o.distance(x, y) for o in self.obstacles)])

    def digest(self) -> str:
        """SHA-256 of the task the world sets: the arena, the home pose, the goal and its radius,
        the obstacles and the starts, as validated and with headings wrapped. Two files that load
        to the same task share it and an edit of any of these changes it; the labels (``name``,
        ``description``) and ``path`` are not part of it, so renaming or describing a world anew
        leaves a run in it resumable."""
        return self._sha256(exclude=("path", *LABELS))

    def matches_digest(self, sha256: str) -> bool:
        """Whether ``sha256`` names this world: its ``digest()``, or the SHA-256 of every field
        but ``path``, the labels too, by which a checkpoint may also name its world."""
        return sha256 in (self.digest(), self._sha256(exclude=("path",)))

    def _sha256(self, exclude: tuple[str, ...]) -> str:
        data = {k: v for k, v in dataclasses.asdict(self).items() if k not in exclude}
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def pose(
        self, x: float, y: float, heading_deg: float, field: str = "--pose", start: bool = False
    ) -> Pose:
        """A pose given by a user: finite, its heading wrapped to [-180, 180) deg, and the robot's
        body (``ROBOT_HALF_SIDE_M`` around its centre) inside the arena and in no obstacle; with
        ``start``, a start as a world file's (``start_problem``). A ``WorldError`` naming ``field``
        otherwise."""
        values = (x, y, heading_deg)
        if not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
        ):
            raise WorldError(f"{field}: expected 3 finite numbers [m, m, deg], got {list(values)}")
        where = Path(self.path).name or self.name
        pose = Pose.from_degrees(x, y, wrap_degrees(heading_deg))
        problem = self.start_problem(pose) if start else self._body_problem(pose, ROBOT_HALF_SIDE_M)
        if problem is not None:
            raise WorldError(f"{field}: {problem} (in {where})")
        return pose

    def start_problem(self, pose: Pose) -> str | None:
        """What keeps ``pose`` from being a start of this world, as a world file's home and starts
        must be: outside the goal, and the robot (``ROBOT_CLEARANCE_M`` around its centre) inside
        the arena and clear of every obstacle; ``None`` where nothing does."""
        gx, gy = self.goal
        to_goal = math.hypot(pose.x - gx, pose.y - gy)
        if to_goal <= self.goal_radius:
            return (
                f"expected a start outside the goal ({self.goal_radius:g} m around [{gx:g}, {gy:g}]), got "
                f"[{pose.x:g}, {pose.y:g}], {to_goal:.2f} m from its centre"
            )
        return self._body_problem(pose, ROBOT_CLEARANCE_M)

    def _body_problem(self, pose: Pose, c: float) -> str | None:
        ax, ay = self.arena
        if not (c <= pose.x <= ax - c and c <= pose.y <= ay - c):
            return (
                f"expected the robot ({c:g} m around its centre) inside the arena [0, {ax:g}] x "
                f"[0, {ay:g}], got [{pose.x:g}, {pose.y:g}]"
            )
        for i, o in enumerate(self.obstacles):
            d = o.distance(pose.x, pose.y)
            if d < c:
                where = "inside" if d == 0.0 else f"{d:.2f} m from"
                return (
                    f"expected the robot ({c:g} m around its centre) clear of obstacles, got "
                    f"[{pose.x:g}, {pose.y:g}] {where} obstacles[{i}]"
                )
        return None


def wrap_degrees(a: float) -> float:
    """``a`` [deg] wrapped to [-180, 180) (exact for any finite value)."""
    return (a + 180.0) % 360.0 - 180.0


# -- loading ------------------------------------------------------------------------------------
_TOP = {"name", "description", "arena", "home", "goal", "obstacles", "starts"}
_BOX = {"shape", "center", "size", "yaw", "height"}
_CYLINDER = {"shape", "center", "radius", "height"}


class _Reader:
    def __init__(self, path: Path) -> None:
        self.file = path.name

    def fail(self, field: str, expected: str, got: Any) -> WorldError:
        return WorldError(f"{self.file}: {field}: expected {expected}, got {got!r}")

    def table(self, data: Any, field: str, allowed: set[str], required: set[str]) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise self.fail(field, "a table", data)
        for key in data:
            if key not in allowed:
                where = f"{field}.{key}" if field else key
                raise WorldError(f"{self.file}: {where}: unknown key (expected one of {sorted(allowed)})")
        for key in sorted(required):
            if key not in data:
                raise WorldError(f"{self.file}: {field + '.' if field else ''}{key}: missing")
        return data

    def number(self, value: Any, field: str, expected: str = "a number", *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(field, expected, value)
        if positive and value <= 0:
            raise self.fail(field, expected, value)
        return float(value)

    def numbers(
        self, value: Any, field: str, n: int, unit: str, *, positive: bool = False
    ) -> tuple[float, ...]:
        what = f"{n} {'positive ' if positive else ''}numbers {unit}"
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(field, what, value)
        return tuple(self.number(v, field, what, positive=positive) for v in value)

    def pose(self, value: Any, field: str) -> Pose:
        """x [m], y [m], heading [deg] (wrapped to [-180, 180))."""
        x, y, heading = self.numbers(value, field, 3, "[m, m, deg]")
        return Pose.from_degrees(x, y, wrap_degrees(heading))

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(field, "a string", value)
        return value


def shipped_world(name: str | Path) -> Path | None:
    """The shipped world a bare ``name`` means (``paper``, ``bias_trap.toml``, ``suite/suite_04_u_trap``:
    relative to ``WORLDS_DIR``, ``.toml`` optional), or ``None``."""
    name = Path(name)
    if name.is_absolute() or ".." in name.parts:
        return None
    for candidate in (WORLDS_DIR / name, WORLDS_DIR / f"{name}.toml"):
        if candidate.is_file():
            return candidate
    return None


def recorded_path(path: str | Path, base: str | Path | None = None) -> str:
    """A world file's path as a record keeps it, so that the record means the same file on another
    machine: a shipped world by its name relative to ``WORLDS_DIR`` (``suite/suite_04_u_trap.toml``,
    which ``load_world`` finds from any directory); another file relative to ``base`` where it lies
    below it; else its absolute path."""
    if not str(path):
        return ""
    resolved = Path(path).resolve()
    for root in (WORLDS_DIR.resolve(), Path(base).resolve() if base is not None else None):
        if root is not None and resolved.is_relative_to(root):
            return resolved.relative_to(root).as_posix()
    return str(resolved)


#: The largest world file read [bytes]: some 50,000 obstacles, far more than any world here
#: (the suite's are 2 kB); a file that goes on (``/dev/zero``) is refused, not read to the end.
MAX_WORLD_BYTES = 4_000_000


def load_world(path: str | Path) -> World:
    """Read and validate the world file at ``path``; a path that names no file but a shipped
    world (``shipped_world``: ``paper``, ``suite/suite_04_u_trap``) is that world's file."""
    path = Path(path)
    if not path.exists():
        path = shipped_world(path) or path
    r = _Reader(path)
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_WORLD_BYTES + 1)  # never more: /dev/zero, a pipe that does not end
        if len(raw) > MAX_WORLD_BYTES:
            raise WorldError(f"{path}: expected a world file of at most {MAX_WORLD_BYTES:,} bytes, got more")
        data = tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise WorldError(f"{path}: no such world file") from None
    except IsADirectoryError:
        raise WorldError(f"{path}: expected a world file, got a directory") from None
    except OSError as exc:
        raise WorldError(f"{path}: cannot read the world file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise WorldError(
            f"{r.file}: expected UTF-8 text, got byte {exc.object[exc.start]:#04x} at offset {exc.start}"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(f"{r.file}: not valid TOML: {exc}") from None
    r.table(data, "", _TOP, {"name", "arena", "home", "goal"})
    name = r.string(data["name"], "name")
    description = r.string(data.get("description", ""), "description")
    arena_t = r.table(data["arena"], "arena", {"size"}, {"size"})
    ax, ay = r.numbers(arena_t["size"], "arena.size", 2, "[m]", positive=True)
    home_t = r.table(data["home"], "home", {"pose"}, {"pose"})
    home = r.pose(home_t["pose"], "home.pose")
    goal_t = r.table(data["goal"], "goal", {"position", "radius"}, {"position", "radius"})
    goal = r.numbers(goal_t["position"], "goal.position", 2, "[m]")
    goal_radius = r.number(goal_t["radius"], "goal.radius", "a positive number [m]", positive=True)

    obstacles = []
    raw_obstacles = data.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise r.fail("obstacles", "an array of tables [[obstacles]]", raw_obstacles)
    for i, raw in enumerate(raw_obstacles):
        f = f"obstacles[{i}]"
        if not isinstance(raw, dict):
            raise r.fail(f, "a table", raw)
        shape = raw.get("shape")
        if shape not in ("box", "cylinder"):
            raise r.fail(f"{f}.shape", '"box" or "cylinder"', shape)
        if shape == "box":
            r.table(raw, f, _BOX, {"shape", "center", "size"})
        else:
            r.table(raw, f, _CYLINDER, {"shape", "center", "radius"})
        center = r.numbers(raw["center"], f"{f}.center", 2, "[m]")
        height = r.number(
            raw.get("height", DEFAULT_OBSTACLE_HEIGHT_M),
            f"{f}.height",
            "a positive number [m]",
            positive=True,
        )
        if shape == "box":
            sx, sy = r.numbers(raw["size"], f"{f}.size", 2, "[m]", positive=True)
            yaw = math.radians(wrap_degrees(r.number(raw.get("yaw", 0.0), f"{f}.yaw", "a number [deg]")))
            obstacles.append(Obstacle("box", (center[0], center[1]), size=(sx, sy), yaw=yaw, height=height))
        else:
            radius = r.number(raw["radius"], f"{f}.radius", "a positive number [m]", positive=True)
            obstacles.append(Obstacle("cylinder", (center[0], center[1]), radius=radius, height=height))

    starts = []
    raw_starts = data.get("starts", [])
    if not isinstance(raw_starts, list):
        raise r.fail("starts", "an array of tables [[starts]]", raw_starts)
    for i, raw in enumerate(raw_starts):
        r.table(raw, f"starts[{i}]", {"pose"}, {"pose"})
        starts.append(r.pose(raw["pose"], f"starts[{i}].pose"))

    world = World(
        name,
        description,
        (ax, ay),
        home,
        (goal[0], goal[1]),
        goal_radius,
        tuple(obstacles),
        tuple(starts),
        str(path),
    )
    _check_places(r, world)
    return world


def _check_places(r: _Reader, world: World) -> None:
    ax, ay = world.arena
    gx, gy = world.goal
    if not (0 < gx < ax and 0 < gy < ay):
        raise WorldError(
            f"{r.file}: goal.position: expected a point inside the arena "
            f"[0, {ax:g}] x [0, {ay:g}], got [{gx:g}, {gy:g}]"
        )
    if not world.goal_radius < min(ax, ay) / 2:
        raise WorldError(
            f"{r.file}: goal.radius: expected less than half the arena's smaller side "
            f"({min(ax, ay) / 2:g} m), got {world.goal_radius:g}"
        )
    for i, o in enumerate(world.obstacles):
        xs, ys = zip(*o.footprint(), strict=True)
        if max(xs) <= 0 or min(xs) >= ax or max(ys) <= 0 or min(ys) >= ay:
            raise WorldError(
                f"{r.file}: obstacles[{i}]: expected an obstacle reaching into the arena "
                f"[0, {ax:g}] x [0, {ay:g}], got one wholly outside it (centre [{o.center[0]:g}, "
                f"{o.center[1]:g}])"
            )
    for i, o in enumerate(world.obstacles):
        if o.distance(gx, gy) == 0.0:
            raise WorldError(
                f"{r.file}: goal.position: expected a free point, got [{gx:g}, {gy:g}] inside obstacles[{i}]"
            )
    poses = [("home.pose", world.home)] + [(f"starts[{i}].pose", p) for i, p in enumerate(world.starts)]
    for field, pose in poses:
        problem = world.start_problem(pose)
        if problem is not None:
            raise WorldError(f"{r.file}: {field}: {problem}")
