"""The world file's arena and the robot's URDF built in a PyBullet client, and the geometry of the
sonar fans and the wheels that both modes of the simulator share."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal.simconfig import SimConfig
from hal.spec import RobotSpec
from hal.types import Command, Pose
from hal.world import WALL_HEIGHT_M, WALL_THICKNESS_M, World


class Body(Protocol):
    """What the motions (``hal.sim.dynamic``, ``hal.sim.kinematic``) and the specular sonar
    (``hal.sim.sonar``) read of the simulated robot (``hal.sim.robot.SimRobot``): its client, its
    body and scene, and the contact and ray queries it makes."""

    client: int
    body_id: int
    wheel_joints: list[int]
    com_offset: npt.NDArray[np.float64]  # the base's centre of mass in its frame [m]
    obstacle_set: frozenset[int]
    config: SimConfig
    world: World
    ray_from: npt.NDArray[np.float64]  # every sonar ray's start and end in the base frame [m]
    ray_to: npt.NDArray[np.float64]
    ray_from_com: npt.NDArray[np.float64]  # the same from the centre of mass [m]
    ray_length: float  # a ray's length [m]

    @property
    def spec(self) -> RobotSpec: ...
    @property
    def command(self) -> Command: ...

    def near_obstacles(self) -> list[int]: ...  # the obstacles within the next period's reach
    def cast_rays(self) -> list[Any]: ...  # rayTestBatch's answer for every sonar ray
    def classify(self, touches: list[Any]) -> npt.NDArray[np.bool_]: ...  # contacts -> bumpers

RAY_START_OFFSET_M = 0.001  # rays start this far outside the sensor face [m]


@contextlib.contextmanager
def captured_output(fds: tuple[int, ...] = (1, 2)) -> Iterator[list[str]]:
    """Collect what C code writes to the file descriptors ``fds`` meanwhile.

    PyBullet's loader talks on stdout and stderr, and its GUI prints to stdout on connect.
    """
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    with tempfile.TemporaryFile() as tmp:
        try:
            for fd in fds:
                os.dup2(tmp.fileno(), fd)
            yield lines
        finally:
            for fd, keep in zip(fds, saved, strict=True):
                os.dup2(keep, fd)
                os.close(keep)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


_LOADER_CHATTER = ("processing ", "merge ")


def report_pybullet_output(lines: list[str]) -> None:
    """Pass on what PyBullet printed, but its notes on merging fixed links, as warnings."""
    for line in lines:
        if line.strip() and not line.strip().startswith(_LOADER_CHATTER):
            warnings.warn(f"PyBullet: {line.strip()}", RuntimeWarning, stacklevel=3)


def sonar_rays(
    spec: RobotSpec, rays_per_sonar: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Ray start and end points in the base frame, ``(n_sonars * rays_per_sonar, 3)`` each [m].

    Each sonar casts a horizontal fan of ``rays_per_sonar`` rays spread evenly over its beam
    (``spec.sonar_cone_half_angle`` either side of its axis); rays of sonar i are rows
    ``i * rays_per_sonar ... (i + 1) * rays_per_sonar - 1``.
    """
    half = spec.sonar_cone_half_angle
    offsets = np.linspace(-half, half, rays_per_sonar) if rays_per_sonar > 1 else np.zeros(1)
    pos = np.array([(s.x, s.y, s.z) for s in spec.sonars])
    yaw = np.array([s.yaw for s in spec.sonars])[:, None] + offsets[None, :]
    d = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)  # (n, k, 3)
    start = pos[:, None, :] + RAY_START_OFFSET_M * d
    end = start + (spec.sonar_max_range_m - RAY_START_OFFSET_M) * d
    return start.reshape(-1, 3), end.reshape(-1, 3)


def wheel_rates(spec: RobotSpec, command: Command) -> tuple[float, float]:
    """Left and right wheel rates [rad/s] for (v, omega): w = (v -+ omega b / 2) / r."""
    half_b = spec.wheel_base_m / 2
    r = spec.wheel_radius_m
    return (command.speed - command.turn_rate * half_b) / r, (command.speed + command.turn_rate * half_b) / r


@dataclass(frozen=True)
class Scene:
    """The bodies of one build: the floor (``None`` where the mode has none), the walls and the
    obstacles (walls first, in ``build_walls``' order), the robot, its base's centre of mass in
    the base link's frame [m] and its wheel joints (left, right)."""

    plane_id: int | None
    obstacle_ids: list[int]
    body_id: int
    com_offset: npt.NDArray[np.float64]
    wheel_joints: list[int]


def build_scene(
    client: int, world: World, spec: RobotSpec, config: SimConfig, pose: Pose, *, floor: bool
) -> Scene:
    """The arena, the obstacles and the robot at ``pose`` in the (reset) client ``client``."""
    plane_id = None
    if floor:
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
        plane_id = p.createMultiBody(0, plane, physicsClientId=client)
        p.changeDynamics(plane_id, -1, lateralFriction=1.0, physicsClientId=client)
    obstacle_ids = build_walls(client, world, config) + build_obstacles(client, world, config)
    with captured_output() as output:
        body_id = p.loadURDF(
            spec.urdf,
            (pose.x, pose.y, spec.base_height_m + 0.001),
            p.getQuaternionFromEuler((0.0, 0.0, pose.theta)),
            flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS,
            physicsClientId=client,
        )
    report_pybullet_output(output)
    # Fixed links are merged into the base (a third of the physics cost), so the bumpers are
    # told apart by where a contact lies on the base, and the base's friction is the casters'
    # zero friction (the body and bumpers slide along what they touch).
    p.changeDynamics(
        body_id, -1, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0, physicsClientId=client
    )
    com_offset = np.array(p.getDynamicsInfo(body_id, -1, physicsClientId=client)[3])
    names = {}
    for j in range(p.getNumJoints(body_id, physicsClientId=client)):
        info = p.getJointInfo(body_id, j, physicsClientId=client)
        names[info[12].decode()] = j  # child link name -> link index
    return Scene(plane_id, obstacle_ids, body_id, com_offset, [names["left_wheel"], names["right_wheel"]])


def build_walls(client: int, world: World, config: SimConfig) -> list[int]:
    """The arena's four walls: south, north, west, east."""
    ax, ay = world.arena
    t, h = WALL_THICKNESS_M, WALL_HEIGHT_M
    walls = [  # centre, half extents
        ((ax / 2, -t / 2), (ax / 2 + t, t / 2)),
        ((ax / 2, ay + t / 2), (ax / 2 + t, t / 2)),
        ((-t / 2, ay / 2), (t / 2, ay / 2 + t)),
        ((ax + t / 2, ay / 2), (t / 2, ay / 2 + t)),
    ]
    return [
        static_box(client, config, (x, y), (hx, hy, h / 2), 0.0, (0.6, 0.6, 0.6, 1))
        for (x, y), (hx, hy) in walls
    ]


def build_obstacles(client: int, world: World, config: SimConfig) -> list[int]:
    """The world's obstacles, in its order."""
    ids = []
    c = client
    for o in world.obstacles:
        if o.shape == "box":
            half = (o.size[0] / 2, o.size[1] / 2, o.height / 2)
            ids.append(static_box(c, config, o.center, half, o.yaw, (0.4, 0.45, 0.6, 1)))
            continue
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=o.radius, height=o.height, physicsClientId=c)
        vis = -1
        if config.gui:
            vis = p.createVisualShape(
                p.GEOM_CYLINDER,
                radius=o.radius,
                length=o.height,
                rgbaColor=(0.4, 0.45, 0.6, 1),
                physicsClientId=c,
            )
        ids.append(
            p.createMultiBody(0, col, vis, (o.center[0], o.center[1], o.height / 2), physicsClientId=c)
        )
    return ids


def static_box(
    client: int,
    config: SimConfig,
    xy: tuple[float, float],
    half: tuple[float, float, float],
    yaw: float,
    rgba: tuple[float, ...],
) -> int:
    """A fixed box of half extents ``half`` [m] standing on the floor at ``xy``, turned by ``yaw``."""
    c = client
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
    vis = -1
    if config.gui:
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
    return int(
        p.createMultiBody(
            0, col, vis, (xy[0], xy[1], half[2]), p.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=c
        )
    )


def body_radius(client: int, body: int, links: list[int], origin: tuple[float, float]) -> float:
    """A bound of how far any point of the robot's collision shapes lies from ``origin`` (its base
    frame's origin in the plane) [m]: the farthest corner of the base's and ``links``' bounding
    boxes (which PyBullet grows by a margin, and which a turned robot only enlarges)."""
    far = 0.0
    for link in (-1, *links):
        lo, hi = p.getAABB(body, link, physicsClientId=client)
        for x in (lo[0], hi[0]):
            for y in (lo[1], hi[1]):
                far = max(far, float(np.hypot(x - origin[0], y - origin[1])))
    return far
