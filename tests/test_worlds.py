"""The shortest path, the difficulty figures and the world generator."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hal import WORLDS_DIR, Obstacle, Pose, World, load_world
from hal.world import ROBOT_CLEARANCE_M
from trc.cli import main
from trc.worlds.difficulty import difficulty
from trc.worlds.generate import KINDS, generate_suite, generate_world, kind_of
from trc.worlds.planning import Planner, path_efficiency, shortest_path

C = ROBOT_CLEARANCE_M
SUITE = WORLDS_DIR / "suite"


def world_with(*obstacles: Obstacle, goal_radius: float = 0.4) -> World:
    return World("test", "", (10.0, 8.0), Pose(1.0, 4.0, 0.0), (9.0, 4.0), goal_radius, obstacles, ())


def test_one_box_between_home_and_goal_matches_the_hand_computed_path() -> None:
    """Over the top of the box grown by c: a tangent from home to the corner circle round
    (4.5, 5), its arc to the top, 1 m along the top, and the mirror image down to the goal disc."""
    world = world_with(Obstacle("box", (5.0, 4.0), size=(1.0, 2.0)))
    d = math.hypot(3.5, 1.0)  # home to the corner (4.5, 5)
    arc = (math.atan2(-1.0, -3.5) + 2 * math.pi) - math.acos(C / d) - math.pi / 2
    expected = 2 * (math.sqrt(d * d - C * C) + C * arc) + 1.0 - 0.4
    path = shortest_path(world)
    assert path.length_m == pytest.approx(expected, rel=0.01)
    assert path.length_m >= expected  # the grown curves are circumscribed: never shorter
    assert path.waypoints[0] == (1.0, 4.0)
    assert math.dist(path.waypoints[-1], world.goal) == pytest.approx(0.4)


def test_the_path_keeps_the_robot_clear_of_every_obstacle() -> None:
    world = load_world(WORLDS_DIR / "paper.toml")
    path = shortest_path(world)
    assert 8.0 < path.length_m < 8.3
    pts = np.asarray(path.waypoints)
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        for t in np.linspace(0.0, 1.0, 50):
            x, y = a + t * (b - a)
            assert world.clearance(x, y) >= C - 1e-6
    seg = np.hypot(*np.diff(pts, axis=0).T).sum()
    assert seg == pytest.approx(path.length_m)


def test_no_path_is_inf() -> None:
    wall = world_with(Obstacle("box", (5.0, 4.0), size=(0.2, 8.0)))  # across the whole arena
    path = shortest_path(wall)
    assert path.length_m == math.inf and not path.exists and path.waypoints == ()
    narrow = world_with(
        Obstacle("box", (5.0, 2.0), size=(0.2, 4.0)), Obstacle("box", (5.0, 6.4), size=(0.2, 3.2))
    )
    assert not shortest_path(narrow).exists  # a gap of 0.8 m is narrower than the robot's 2 x 0.44 m
    wide = world_with(
        Obstacle("box", (5.0, 2.0), size=(0.2, 4.0)), Obstacle("box", (5.0, 6.5), size=(0.2, 3.0))
    )
    assert shortest_path(wide).exists  # 1.0 m


def test_starts_in_the_goal_disc_or_in_an_obstacle() -> None:
    world = world_with(Obstacle("cylinder", (5.0, 4.0), radius=0.5))
    planner = Planner(world)
    assert planner.shortest((8.8, 4.1)).length_m == 0.0
    assert planner.shortest((5.0, 4.0 + 0.5 + C - 0.01)).length_m == math.inf  # the robot would touch it
    assert planner.shortest((math.nan, 1.0)).length_m == math.inf
    straight = planner.shortest((2.0, 7.0))
    assert straight.length_m == pytest.approx(math.dist((2.0, 7.0), (9.0, 4.0)) - 0.4)


def test_path_efficiency() -> None:
    assert path_efficiency(8.0, 10.0) == pytest.approx(0.8)
    assert path_efficiency(8.0, None) is None
    assert path_efficiency(math.inf, 10.0) is None
    assert path_efficiency(8.0, 0.0) is None


def test_difficulty_of_a_wall_with_a_gap() -> None:
    """A wall across the arena at x = 5 with a 1.2 m gap from y = 5.9 to 7.1."""
    world = world_with(
        Obstacle("box", (5.0, 2.95), size=(0.2, 5.9)), Obstacle("box", (5.0, 7.55), size=(0.2, 0.9))
    )
    d = difficulty(world)
    assert d.straight_m == pytest.approx(7.6)
    assert d.line_obstacles == 1
    assert d.narrowest_m == pytest.approx(1.2)
    assert d.detour > 1.1 and d.shortest_m == pytest.approx(shortest_path(world).length_m)
    assert 30.0 < d.max_goal_angle_deg < 90.0
    open_world = load_world(WORLDS_DIR / "open.toml")
    d = difficulty(open_world)
    assert d.line_obstacles == 0 and d.detour == pytest.approx(1.0) and d.narrowest_m == math.inf
    assert d.max_goal_angle_deg == pytest.approx(0.0, abs=1e-6)


def test_the_generator_is_deterministic_and_every_world_is_valid() -> None:
    suite = generate_suite(10, 7)
    assert [g.toml for g in suite] == [g.toml for g in generate_suite(10, 7)]
    assert generate_world(6, 7).toml == suite[6].toml  # world i does not depend on the suite's size
    assert [g.toml for g in suite] != [g.toml for g in generate_suite(10, 8)]
    assert [g.kind for g in suite] == [*KINDS, *KINDS]
    for g in suite:
        world = g.world
        assert kind_of(world) == g.kind and world.description.startswith(f"Generated ({g.kind}, suite seed 7")
        planner = Planner(world)
        for pose in (world.home, *world.starts):
            assert planner.shortest(pose).exists
            assert world.clearance(pose.x, pose.y) >= 0.6
        assert g.difficulty.line_obstacles >= 1  # the straight line is blocked
        assert g.difficulty.max_goal_angle_deg <= 100.0


def test_worlds_generate_writes_loadable_files_and_keeps_what_differs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "suite"
    assert main(["worlds", "generate", "--count", "5", "--seed", "3", "--out", str(out)]) == 0
    files = sorted(out.glob("*.toml"))
    assert [f.stem for f in files] == [f"suite_{i:02d}_{k}" for i, k in enumerate(KINDS)]
    assert all(load_world(f).name == f.stem for f in files)
    assert (out / "index.md").read_text().count("| suite_") == 5
    assert (
        main(["worlds", "generate", "--count", "5", "--seed", "3", "--out", str(out)]) == 0
    )  # the same: fine
    files[0].write_text(files[0].read_text().replace("radius = 0.4", "radius = 0.5"))
    capsys.readouterr()
    assert main(["worlds", "generate", "--count", "5", "--seed", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "suite_00_posts.toml: exists and differs" in err and err.count("\n") == 1
    assert "radius = 0.5" in files[0].read_text()


def test_the_committed_suite_is_what_its_command_writes() -> None:
    """experiments/worlds/suite is `trc worlds generate --count 50 --seed 0`."""
    files = sorted(SUITE.glob("*.toml"))
    assert len(files) == 50
    for g, f in zip(generate_suite(50, 0), files, strict=True):
        assert f.name == f"{g.world.name}.toml" and f.read_text() == g.toml
