"""Small worlds made in the tests themselves, without a file."""

from __future__ import annotations

from hal import Obstacle, Pose, World


def small_world(
    name: str, arena: tuple[float, float], home: Pose, goal: tuple[float, float], *obstacles: Obstacle
) -> World:
    """A world named ``name`` of the ``obstacles``, its goal of radius 0.4 m, no other starts."""
    return World(name, f"{name}, made in a test", arena, home, goal, 0.4, tuple(obstacles), ())
