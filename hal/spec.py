"""The robot's spec: geometry and sensors read from its URDF, plus its controller's limits.

The URDF is the one source of placement: ``RobotSpec.from_urdf`` parses the wheel joints, the
``sonar_<region>_<i>`` and ``bumper_<region>`` links with the standard library's XML parser, so
the CAN side gets the same spec without importing PyBullet.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hal.errors import SpecError
from hal.types import REGIONS, Command, Region

#: The robot's URDF, which ships inside the package (``importlib.resources``: found wherever
#: trc is installed; ``urdf/trc.urdf`` of a checkout links to it).
DEFAULT_URDF = Path(str(resources.files("hal") / "trc.urdf"))


@dataclass(frozen=True, slots=True)
class SonarSpec:
    """One sonar: where it sits on the robot and which region it belongs to."""

    name: str  # URDF link name, "sonar_<region>_<i>"
    region: Region
    x: float  # position in the base frame [m]
    y: float  # [m]
    z: float  # [m]
    yaw: float  # axis direction in the base frame [rad], counter-clockwise from +x


@dataclass(frozen=True, slots=True)
class BumperSpec:
    """One tactile bumper panel: a box on the robot's front periphery."""

    name: str  # URDF link name, "bumper_<region>"
    region: Region
    center: tuple[float, float, float]  # panel centre in the base frame [m]
    size: tuple[float, float, float]  # panel extent along x, y, z [m]


@dataclass(frozen=True)
class RobotSpec:
    """Everything a controller of the robot needs to know about it.

    Geometry comes from the URDF; the rest are the controller's and sensors' figures.
    """

    sonars: tuple[SonarSpec, ...]
    bumpers: tuple[BumperSpec, ...]
    wheel_radius_m: float  # drive wheel radius r [m]
    wheel_base_m: float  # distance between the drive wheels b [m]
    base_height_m: float  # base frame above the floor [m]
    ticks_per_rev: int = 2048  # encoder ticks per wheel turn (512-line quadrature encoder)
    sonar_max_range_m: float = 2.0  # sonar time-out range, reported when nothing echoes [m]
    sonar_cone_half_angle: float = math.radians(10.0)  # half the sonar beam width [rad]
    sonar_resolution_m: float = 0.001  # range quantum [m]
    gyro_resolution_rps: float = 1e-4  # yaw-rate quantum [rad/s]
    speed_resolution_mps: float = 0.001  # commanded speed quantum [m/s]
    turn_rate_resolution_rps: float = 1e-4  # commanded turn rate quantum [rad/s]
    max_speed_mps: float = 0.5  # |v| limit [m/s]
    max_turn_rate_rps: float = math.pi / 9  # |omega| limit, the paper's pi/9 [rad/s]
    control_period_s: float = 0.5  # one read/write cycle [s]
    urdf: str = field(default=str(DEFAULT_URDF), compare=False)

    def __post_init__(self) -> None:
        checks = {
            "wheel_radius_m": self.wheel_radius_m > 0,
            "wheel_base_m": self.wheel_base_m > 0,
            "ticks_per_rev": self.ticks_per_rev > 0,
            "sonar_max_range_m": self.sonar_max_range_m > 0,
            "max_speed_mps": self.max_speed_mps > 0,
            "max_turn_rate_rps": self.max_turn_rate_rps > 0,
            "control_period_s": self.control_period_s > 0,
        }
        for name, ok in checks.items():
            if not ok:
                raise ValueError(f"RobotSpec.{name}: expected > 0, got {getattr(self, name)!r}")

    # -- derived -------------------------------------------------------------------------
    @property
    def n_sonars(self) -> int:
        return len(self.sonars)

    @property
    def sonar_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sonars)

    @property
    def bumper_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bumpers)

    @property
    def region_index(self) -> npt.NDArray[np.int64]:
        """(n_sonars,) index into ``REGIONS`` of each sonar's region."""
        return np.array([REGIONS.index(s.region) for s in self.sonars], dtype=np.int64)

    @property
    def meters_per_tick(self) -> float:
        return 2.0 * math.pi * self.wheel_radius_m / self.ticks_per_rev

    def clamp(self, command: Command) -> Command:
        """``command`` clipped to the limits and quantized to the controller's resolution.

        Quantized as the CAN protocol carries it (raw = round(value / q), value = raw * q),
        so every backend applies the same numbers.
        """
        v = quantize(
            min(max(command.speed, -self.max_speed_mps), self.max_speed_mps), self.speed_resolution_mps
        )
        w = min(max(command.turn_rate, -self.max_turn_rate_rps), self.max_turn_rate_rps)
        w = quantize(w, self.turn_rate_resolution_rps)
        if abs(w) > self.max_turn_rate_rps:  # rounding stepped over the limit: one quantum back
            w = quantize(w - math.copysign(self.turn_rate_resolution_rps, w), self.turn_rate_resolution_rps)
        if v == command.speed and w == command.turn_rate:
            return command
        return Command(v, w)

    # -- parsing ---------------------------------------------------------------------------
    @classmethod
    def from_urdf(cls, path: str | Path = DEFAULT_URDF, **overrides: Any) -> RobotSpec:
        """Read the robot's geometry and sensor links from ``path``.

        Keyword arguments override the non-geometric fields (e.g. ``control_period_s=0.25``).
        """
        path = Path(path)
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            raise SpecError(f"{path}: cannot read the URDF: {exc}") from None
        links = {link.get("name"): link for link in root.iter("link")}
        joints = {}
        for joint in root.iter("joint"):
            child = joint.find("child")
            if child is not None:
                joints[child.get("link")] = joint

        def origin(link: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
            joint = joints.get(link)
            if joint is None:
                raise SpecError(f"{path}: link {link!r}: expected a joint to base_link")
            parent = joint.find("parent")
            if parent is None or parent.get("link") != "base_link":
                raise SpecError(f"{path}: joint of {link!r}: expected parent base_link")
            o = joint.find("origin")
            xyz = tuple(float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split())
            rpy = tuple(float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split())
            return xyz, rpy

        def wheel_radius(link: str) -> float:
            geometry = links[link].find("collision/geometry")
            node = None if geometry is None else geometry.find("cylinder")
            if node is None and geometry is not None:
                node = geometry.find("sphere")
            if node is None:
                raise SpecError(f"{path}: link {link!r}: expected a cylinder or sphere collision")
            return float(node.get("radius", "nan"))

        for wheel in ("left_wheel", "right_wheel"):
            if wheel not in links:
                raise SpecError(f"{path}: expected a link named {wheel!r}")
        (_, yl, zl), _ = origin("left_wheel")
        (_, yr, _), _ = origin("right_wheel")
        r_left, r_right = wheel_radius("left_wheel"), wheel_radius("right_wheel")
        if not math.isclose(r_left, r_right):
            raise SpecError(f"{path}: wheels: expected equal radii, got {r_left} and {r_right}")

        sonars = []
        bumpers = []
        for name in links:
            if name is None:
                continue
            if name.startswith("sonar_"):
                region = _region_of(path, name, "sonar_", numbered=True)
                (x, y, z), (_, _, yaw) = origin(name)
                sonars.append(SonarSpec(name, region, x, y, z, yaw))
            elif name.startswith("bumper_"):
                region = _region_of(path, name, "bumper_", numbered=False)
                (x, y, z), _ = origin(name)
                box = links[name].find("collision/geometry/box")
                if box is None:
                    raise SpecError(f"{path}: link {name!r}: expected a box collision geometry")
                sx, sy, sz = (float(v) for v in box.get("size", "0 0 0").split())
                bumpers.append(BumperSpec(name, region, (x, y, z), (sx, sy, sz)))
        if not sonars:
            raise SpecError(f"{path}: expected sonar links named sonar_<region>_<i>")
        sonars.sort(key=lambda s: (REGIONS.index(s.region), s.yaw))
        bumpers.sort(key=lambda b: REGIONS.index(b.region))
        missing = set(REGIONS) - {s.region for s in sonars}
        if missing:
            raise SpecError(f"{path}: sonars: expected every region, missing {sorted(missing)}")
        return cls(
            sonars=tuple(sonars),
            bumpers=tuple(bumpers),
            wheel_radius_m=r_left,
            wheel_base_m=abs(yl - yr),
            base_height_m=r_left - zl,
            urdf=str(path),
            **overrides,
        )


def quantize(value: float, quantum: float) -> float:
    """``value`` on a grid of ``quantum``, as a CAN signal carries it: round(value / q) * q."""
    return round(value / quantum) * quantum


def _region_of(path: Path, name: str, prefix: str, *, numbered: bool) -> Region:
    rest = name[len(prefix) :]
    if numbered:
        rest, _, index = rest.rpartition("_")
        if not index.isdigit():
            raise SpecError(f"{path}: link {name!r}: expected {prefix}<region>_<index>")
    try:
        return Region(rest)
    except ValueError:
        raise SpecError(
            f"{path}: link {name!r}: expected a region in {[r.value for r in REGIONS]}, got {rest!r}"
        ) from None
