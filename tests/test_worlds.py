"""The shortest path, the difficulty figures and the world generator."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hal import WORLDS_DIR, Obstacle, Pose, World, load_world
from hal.world import ROBOT_CLEARANCE_M
from trc.cli import main
from trc.worlds import planning
from trc.worlds.difficulty import difficulty, max_goal_angle
from trc.worlds.generate import KINDS, MAX_GOAL_ANGLE_DEG, generate_suite, generate_world, kind_of, name_width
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
    assert path.length_m == pytest.approx(expected, rel=0.004)  # the documented 0.3 % along arcs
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


def test_a_start_exactly_at_the_clearance_has_a_path() -> None:
    """The robot may stand where its exact clearance is the planner's, though the circumscribing
    polygons of the grown obstacles overgrow the true curves by a few millimetres there."""
    world = world_with(
        Obstacle("box", (5.0, 4.0), size=(1.0, 1.0)), Obstacle("cylinder", (5.0, 6.5), radius=0.5)
    )
    planner = Planner(world)
    on_arc = (5.0 + (0.5 + C) * math.cos(math.pi / 16), 6.5 + (0.5 + C) * math.sin(math.pi / 16))
    for p in [(5.0, 4.5 + C), (5.5 + C, 4.0), (5.5 + C, 6.5), on_arc, (C, 2.0)]:
        assert world.clearance(*p) == pytest.approx(C)
        path = planner.shortest(p)
        assert path.exists, p
        assert path.waypoints[0] == p
        assert path.length_m == pytest.approx(
            math.dist(p, path.waypoints[1]) + planner.shortest(path.waypoints[1]).length_m
        )
    for p in [(5.0, 4.5 + C - 0.01), (5.5 + C - 0.01, 6.5), (C - 0.01, 2.0)]:  # 1 cm inside
        assert not planner.shortest(p).exists, p


def test_the_goal_end_where_the_disc_overlaps_a_grown_obstacle(monkeypatch: pytest.MonkeyPatch) -> None:
    """The nearest point of the goal disc is hidden in the grown box; the best end is where the
    disc's edge meets the box's outline, as a dense sampling of the edge finds."""
    world = World(
        "t",
        "",
        (10.0, 8.0),
        Pose(1.0, 4.0, 0.0),
        (9.0, 4.3),
        0.4,
        (Obstacle("box", (8.0, 4.0), size=(1.0, 1.0)),),
        (),
    )
    exact = Planner(world).shortest(world.home).length_m
    monkeypatch.setattr(planning, "_circle_crossings", lambda *a: np.zeros((0, 2)))
    monkeypatch.setattr(planning, "GOAL_SAMPLES", 7200)  # 0.35 mm apart round the edge
    dense = Planner(world).shortest(world.home).length_m
    assert exact <= dense + 1e-9
    assert dense - exact < 1e-4
    assert exact == pytest.approx(8.0678, abs=1e-4)


def _brute_force(world: World, start: Pose) -> float:
    """The shortest path over the free space's polygons with nothing pruned: every vertex of its
    boundary, every visible pair, and from every vertex every end into the goal disc among its
    nearest point, 720 points round its edge and the points where the edge meets the boundary
    (found by shapely on a 16384-gon)."""
    import networkx as nx
    import shapely
    from shapely.geometry import MultiPolygon
    from shapely.geometry import Point as SPoint

    space = planning.free_space(world)
    test = space.buffer(1e-7)
    parts = space.geoms if isinstance(space, MultiPolygon) else [space]
    verts = np.concatenate(
        [np.asarray(ring.coords)[:-1] for part in parts for ring in [part.exterior, *part.interiors]]
    )
    nodes = np.concatenate([[[start.x, start.y]], verts])
    g, r = np.asarray(world.goal), world.goal_radius
    edge = SPoint(world.goal).buffer(r, 4096).exterior
    crossings = shapely.get_coordinates(space.boundary.intersection(edge))
    a = 2 * np.pi * np.arange(720) / 720
    ends = np.concatenate([crossings, g + r * np.stack([np.cos(a), np.sin(a)], axis=1)])
    graph = nx.Graph()
    i, j = np.triu_indices(len(nodes), k=1)
    seen = shapely.covers(test, shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1)))
    lengths = np.hypot(*(nodes[j] - nodes[i]).T)
    graph.add_weighted_edges_from(
        zip(i[seen].tolist(), j[seen].tolist(), lengths[seen].tolist(), strict=True)
    )
    for k, p in enumerate(nodes):
        off = p - g
        d = float(np.hypot(*off))
        if d <= r:
            graph.add_edge(k, "goal", weight=0.0)
            continue
        cands = np.concatenate([[g + off * r / d], ends])
        ok = shapely.covers(
            test, shapely.linestrings(np.stack([np.repeat([p], len(cands), axis=0), cands], axis=1))
        )
        ok &= shapely.covers(test, shapely.points(cands))
        if ok.any():
            graph.add_edge(k, "goal", weight=float(np.hypot(*(cands[ok] - p).T).min()))
    try:
        return float(nx.dijkstra_path_length(graph, 0, "goal"))
    except nx.NetworkXNoPath:
        return math.inf


@pytest.mark.parametrize(
    "name", ["suite_00_posts", "suite_01_boxes", "suite_02_wall_gap", "suite_03_staggered", "suite_04_u_trap"]
)
def test_the_planner_agrees_with_a_brute_force_search(name: str) -> None:
    world = load_world(SUITE / f"{name}.toml")
    for pose in (world.home, *world.starts):
        assert shortest_path(world, pose).length_m == pytest.approx(_brute_force(world, pose), abs=1e-6)


def test_path_efficiency() -> None:
    assert path_efficiency(8.0, 10.0) == pytest.approx(0.8)
    assert path_efficiency(8.0, None) is None
    assert path_efficiency(math.inf, 10.0) is None
    assert path_efficiency(8.0, 0.0) is None
    assert path_efficiency(None, 10.0) is None
    assert path_efficiency(8.0, 10.0, reached=False) is None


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
        for start in world.starts:  # every start too has a path within 100 deg of the goal direction
            assert math.degrees(max_goal_angle(world, planner.shortest(start))) <= 100.0


def test_every_start_of_the_committed_suite_keeps_within_the_angle() -> None:
    assert math.isclose(MAX_GOAL_ANGLE_DEG, 100.0)
    for f in sorted(SUITE.glob("*.toml")):
        world = load_world(f)
        for pose in (world.home, *world.starts):
            angle = math.degrees(max_goal_angle(world, shortest_path(world, pose)))
            assert angle <= MAX_GOAL_ANGLE_DEG, (f.name, pose)


def test_names_sort_in_order_beyond_100_worlds() -> None:
    assert name_width(1) == name_width(100) == 2  # suite_00 ... suite_99, the committed suite's names
    assert name_width(101) == 3 and name_width(1000) == 3 and name_width(1001) == 4
    assert generate_world(5, 0, width=3).world.name == "suite_005_posts"
    assert generate_world(5, 0, width=3).toml.replace("suite_005", "suite_05") == generate_world(5, 0).toml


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


def test_worlds_generate_bad_input_and_another_suite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "suite"
    assert main(["worlds", "generate", "--count", "3", "--seed", "-1", "--out", str(out)]) == 2
    assert capsys.readouterr().err == "error: generate: --seed: expected an integer >= 0, got -1\n"
    assert main(["worlds", "generate", "--count", "4", "--seed", "3", "--out", str(out)]) == 0
    capsys.readouterr()
    # a smaller suite into the same directory: suite_03 would stay while index.md lists 0-1
    assert main(["worlds", "generate", "--count", "2", "--seed", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "suite_02_wall_gap.toml and 1 more" in err and "--force" in err
    assert len(list(out.glob("suite_*.toml"))) == 4
    (out / "notes.toml").write_text("")  # not a suite's world: left alone
    assert main(["worlds", "generate", "--count", "2", "--seed", "3", "--out", str(out), "--force"]) == 0
    assert "removed 2 world files of another suite" in capsys.readouterr().out
    assert sorted(f.name for f in out.glob("*.toml")) == [
        "notes.toml",
        "suite_00_posts.toml",
        "suite_01_boxes.toml",
    ]
    assert (out / "index.md").read_text().count("| suite_") == 2


def test_the_committed_suite_is_what_its_command_writes() -> None:
    """experiments/worlds/suite is `trc worlds generate --count 50 --seed 0`."""
    files = sorted(SUITE.glob("*.toml"))
    assert len(files) == 50
    for g, f in zip(generate_suite(50, 0), files, strict=True):
        assert f.name == f"{g.world.name}.toml" and f.read_text() == g.toml
