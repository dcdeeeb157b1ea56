"""The robot's own map: the inverse sensor model, the log-odds update and the planner against
hand-computed grids; a 1 m gap kept open; the map in checkpoints and on the command line."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hal import WORLDS_DIR, Pose, RobotSpec, SonarSpec, load_world
from hal.sim import SimRobot
from hal.types import Region
from trc.cli import main
from trc.experiment.run import checkpoint
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.training import train
from trc.method.agent import Agent
from trc.method.bias import BiasConfig, FuzzyBias, bias_turn_rate, make_bias
from trc.method.controller import BiasController
from trc.method.learner.config import LearnerConfig
from trc.method.map.bias import MapBias, MapConfig
from trc.method.map.biases import BIASES, DEFAULT_BIAS_NAME, bias_config
from trc.method.map.grid import (
    GridConfig,
    GridGeometry,
    OccupancyGrid,
    distinct,
    fan,
    inverse_sonar,
    log_odds_update,
)
from trc.method.map.passage import PASSAGES, AsSensed, ClearWay, Corridor, corridor_ranges
from trc.method.map.planner import (
    BLOCKED_COST,
    GridGraph,
    Plan,
    PlannerConfig,
    cell_costs,
    outdated,
    update_costs,
)
from trc.method.observation import Observation
from trc.method.regions import region_depths, region_masks
from trc.method.trainer import TrainerConfig

CFG = MapConfig(margin_m=0.0)
ONE_SONAR = RobotSpec(
    sonars=(SonarSpec("sonar_front_0", Region.FRONT, 0.0, 0.0, 0.2, 0.0),),
    bumpers=(),
    wheel_radius_m=0.1,
    wheel_base_m=0.5,
    base_height_m=0.1,
)


def grid_at_row(spec: RobotSpec = ONE_SONAR) -> OccupancyGrid:
    return OccupancyGrid(spec, (4.0, 4.0), CFG)  # 40 x 40 cells of 0.1 m from (0, 0)


AXIS = Pose(0.0, 2.05, 0.0)  # the sonar's axis runs along the middle of row 20


def test_the_grid_covers_the_arena_and_its_margin() -> None:
    geo = GridGeometry.covering((10.0, 8.0), MapConfig(cell_m=0.1, margin_m=0.5))
    assert geo.shape == (90, 110) and geo.origin == (-0.5, -0.5)
    iy, ix, inside = geo.cells([0.0, 10.45, 11.0], [0.0, 7.45, 0.0])
    assert (iy[:2].tolist(), ix[:2].tolist()) == ([5, 79], [5, 109]) and inside.tolist() == [
        True,
        True,
        False,
    ]
    assert geo.centre(5, 5) == pytest.approx((0.05, 0.05))


def test_a_reading_frees_its_cone_and_marks_its_arc_on_the_axis() -> None:
    grid = grid_at_row()
    grid.update(AXIS, [1.02], [])
    row = grid.logodds[20]
    # free up to z - alpha / 2 = 0.97 m: cells 0-9 (sample points 0.05 ... 0.95 m), once each
    assert row[:10] == pytest.approx(np.full(10, CFG.l_free))
    assert row[10] == pytest.approx(CFG.l_occupied)  # the arc, |r - z| <= 0.05 m: the point at 1.05 m
    assert not row[11:].any()  # beyond the reading nothing is known
    # the arc is marked only near the axis: cell (24, 10) lies 0.4 m off it, in no cone at all;
    # (21, 10), 0.1 m off (5.7 deg at 1 m), is inside the cone but outside the arc's 3 deg
    assert grid.logodds[24, 10] == 0.0 and grid.logodds[21, 10] <= 0.0
    assert grid.logodds[21, 5] == pytest.approx(CFG.l_free)  # inside the 10 deg cone at 0.55 m
    assert grid.logodds[23, 5] == 0.0  # 0.25 m off the axis at 0.55 m: 24 deg, outside the cone


def test_a_time_out_frees_the_cone_to_timeout_free_m_and_marks_nothing() -> None:
    grid = grid_at_row()  # the default: 0.5 m, cells 0-4 (sample points 0.05 ... 0.45 m)
    grid.update(AXIS, [ONE_SONAR.sonar_max_range_m], [])
    row = grid.logodds[20]
    assert CFG.timeout_free_m == 0.5
    assert row[:5] == pytest.approx(np.full(5, CFG.l_free)) and not row[5:].any()
    assert (grid.logodds <= 0).all()
    whole = OccupancyGrid(ONE_SONAR, (4.0, 4.0), dataclasses.replace(CFG, timeout_free_m=2.0))
    whole.update(AXIS, [ONE_SONAR.sonar_max_range_m], [])  # the time-out's own range: the whole cone
    assert whole.logodds[20, :20] == pytest.approx(np.full(20, CFG.l_free)) and not whole.logodds[20, 20:].any()


def test_repeated_readings_add_their_log_odds_up_to_the_bound() -> None:
    grid = grid_at_row()
    for _ in range(20):
        grid.update(AXIS, [1.02], [])
    assert grid.logodds[20, 3] == -CFG.l_bound and grid.logodds[20, 10] == CFG.l_bound
    for _ in range(3):  # readings that see through the cell at 1.05 m: inside the free cone now
        grid.update(AXIS, [1.5], [])
    assert grid.logodds[20, 10] == pytest.approx(CFG.l_bound + 3 * CFG.l_free)
    assert log_odds_update([3.9, -3.9, 0.0], [0.85, -0.4, 0.85], 4.0) == pytest.approx([4.0, -4.0, 0.85])


def test_the_version_counts_only_changes_of_what_the_planner_sees() -> None:
    grid = OccupancyGrid(ONE_SONAR, (4.0, 4.0), dataclasses.replace(CFG, timeout_free_m=2.0))
    grid.update(AXIS, [2.0], [])  # free cells only: no obstacle appears
    assert grid.version == 0 and grid.take_changes().size == 0
    grid.update(AXIS, [1.02], [])  # the arc's cell, seen free once, rises to l_free + l_occupied
    assert CFG.l_free + CFG.l_occupied <= CFG.occupied_above and grid.version == 0
    grid.update(AXIS, [1.02], [])  # a second echo: l_free + 2 l_occupied > occupied_above, an obstacle
    assert CFG.l_free + 2 * CFG.l_occupied > CFG.occupied_above
    assert grid.version == 1 and grid.take_changes().tolist() == [20 * 40 + 10]


def test_a_pressed_bumper_marks_the_cells_beyond_its_panel(paper_world) -> None:
    spec = RobotSpec.from_urdf()
    grid = OccupancyGrid(spec, paper_world.arena, MapConfig())
    pressed = np.array([b.name == "bumper_front" for b in spec.bumpers])
    grid.update(Pose(5.0, 4.0, 0.0), np.full(spec.n_sonars, spec.sonar_max_range_m), pressed)
    iy, ix, _ = grid.geometry.cells(5.0 + 0.305 + 0.05, 4.0)
    assert grid.logodds[iy, ix] == pytest.approx(MapConfig().l_bumper)


def test_distinct_drops_repeats_without_sorting() -> None:
    keys = np.array([5, 3, 5, 9, 3, 3])
    assert sorted(distinct(keys, np.zeros(10, dtype=np.int64)).tolist()) == [3, 5, 9]


def test_the_fan_covers_each_cone_at_most_a_cell_apart() -> None:
    spec = RobotSpec.from_urdf()
    points = fan(spec, MapConfig())
    for k in range(spec.n_sonars):
        mine = points.sonar == k
        assert points.r[mine].max() >= spec.sonar_max_range_m - MapConfig().cell_m / 2
        assert points.on_axis[mine].any()  # a ray on the axis
    free, occupied = inverse_sonar(points, np.full(spec.n_sonars, 1.0), spec.sonar_max_range_m, MapConfig())
    assert free.any() and occupied.any() and not (free & occupied).any()


def test_cell_costs_grow_obstacles_by_the_clearance_measured_to_the_cells_edge() -> None:
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[10, 10] = True
    bare = MapConfig(margin_m=0.0, inflation_m=0.0)
    cost = cell_costs(occupied, bare)
    assert cost[10, 10] == BLOCKED_COST
    assert cost[10, 13] == bare.grown_cost and cost[10, 15] == 1.0  # 0.30 - 0.05 m; 0.50 - 0.05 m
    # 0.36 m from the occupied cell's centre, 0.31 m from its edge: within the 0.35 m
    assert cost[12, 13] == bare.grown_cost
    assert cost[13, 13] == 1.0  # 0.42 - 0.05 = 0.37 m
    # with the inflation, beyond the clearance: 1 + (30 - 1) share ((inflation - d) / (inflation - 0.35))^2
    inflated = MapConfig(margin_m=0.0, inflation_m=1.0, inflation_share=0.3)
    cost = cell_costs(occupied, inflated)
    assert cost[10, 15] == pytest.approx(1 + 29 * 0.3 * (0.55 / 0.65) ** 2)  # 0.45 m
    assert cost[10, 13] == inflated.grown_cost and cost[0, 0] == 1.0  # 0.25 m; 1.36 m
    assert cost[10, 0] == pytest.approx(1 + 29 * 0.3 * (0.05 / 0.65) ** 2)  # 0.95 m


def test_the_cost_to_the_goal_on_an_empty_grid_is_the_octile_distance() -> None:
    geo = GridGeometry((0.0, 0.0), 0.1, (10, 10))
    plan = Plan(geo, (0.05, 0.05), np.ones(geo.shape), GridGraph(geo.shape))
    assert plan.cost_to_goal[0, 0] == 0.0
    assert plan.cost_to_goal[1, 3] == pytest.approx((2 + math.sqrt(2)) * 0.1)
    assert plan.cost_to_goal[4, 4] == pytest.approx(4 * math.sqrt(2) * 0.1)


def test_the_waypoint_lies_the_lookahead_along_the_path() -> None:
    geo = GridGeometry((0.0, 0.0), 0.1, (40, 40))
    plan = Plan(geo, (3.05, 2.05), np.ones(geo.shape), GridGraph(geo.shape))
    assert plan.waypoint((0.55, 2.05), 1.0) == pytest.approx((1.55, 2.05))
    assert plan.waypoint((2.55, 2.05), 1.0) == (3.05, 2.05)  # the goal nearer than the lookahead


def test_the_path_goes_through_a_gap_in_a_wall() -> None:
    occupied = np.zeros((40, 40), dtype=bool)
    occupied[20, :] = True
    occupied[20, 25:35] = False  # a 1 m gap at x 2.5 ... 3.5 m
    geo = GridGeometry((0.0, 0.0), 0.1, (40, 40))
    plan = Plan(geo, (1.05, 3.55), cell_costs(occupied, CFG), GridGraph(geo.shape))
    path = plan.path((1.05, 0.55))
    crossing = path[np.abs(path[:, 1] - 2.05) < 0.01]
    assert len(crossing) == 1 and 2.8 < crossing[0, 0] < 3.2  # the middle of the gap
    closed = occupied.copy()
    closed[20, 25:35] = True
    plan = Plan(geo, (1.05, 3.55), cell_costs(closed, CFG), GridGraph(geo.shape))
    assert plan.cost_to_goal[5, 10] > BLOCKED_COST * 0.1  # only through an obstacle cell


def test_costs_brought_up_to_date_in_a_window_equal_costs_computed_afresh() -> None:
    rng = np.random.default_rng(3)
    occupied = rng.random((50, 60)) < 0.03
    cost = cell_costs(occupied, CFG)
    for _ in range(30):
        changed = rng.choice(occupied.size, size=rng.integers(1, 6), replace=False)
        occupied.reshape(-1)[changed] ^= True
        update_costs(cost, occupied, changed, CFG)
        assert np.array_equal(cost, cell_costs(occupied, CFG))


def test_a_plan_is_outdated_by_an_obstacle_on_its_path_not_by_one_beside_it() -> None:
    geo = GridGeometry((0.0, 0.0), 0.1, (40, 40))
    free = np.zeros(geo.shape, dtype=bool)
    plan = Plan(geo, (3.55, 2.05), cell_costs(free, CFG), GridGraph(geo.shape))
    beside = free.copy()
    beside[35, 5] = True
    assert not outdated(plan, cell_costs(beside, CFG), (0.55, 2.05), 0.5)
    ahead = free.copy()
    ahead[20, 20] = True
    assert outdated(plan, cell_costs(ahead, CFG), (0.55, 2.05), 0.5)
    # a wall whose gap opens: the plan around the wall is outdated by the cells that fell
    wall = free.copy()
    wall[:30, 20] = True
    around = Plan(geo, (3.55, 2.05), cell_costs(wall, CFG), GridGraph(geo.shape))
    opened = wall.copy()
    opened[15:25, 20] = False
    assert outdated(around, cell_costs(opened, CFG), (0.55, 2.05), 0.5)


GAP_WORLD = """
name = "gap"
description = "A wall across the arena with a 1 m gap in it"

[arena]
size = [8.0, 6.0]

[home]
pose = [1.0, 1.8, 0.0]

[goal]
position = [4.0, 5.0]
radius = 0.4

[[obstacles]]
shape = "box"
center = [1.75, 3.0]
size = [3.5, 0.2]

[[obstacles]]
shape = "box"
center = [6.25, 3.0]
size = [3.5, 0.2]
"""


@pytest.mark.parametrize("timeout_free_m", [None, 2.0])
def test_a_1m_gap_stays_open_after_the_robot_drove_past_it(tmp_path: Path, timeout_free_m) -> None:
    """The robot drives along the wall 1.1 m from it, past the gap; its cones' edges touch the
    gap's sides from many angles, yet no cell of the gap ends an obstacle. Where a time-out frees
    its whole cone (the sonars looking through the gap time out), the gap and what lies beyond it
    are free, and the plan from below the wall to the goal above it runs through the gap's middle;
    by default (0.5 m) beyond the gap is unknown, as the wall's far end is."""
    path = tmp_path / "gap.toml"
    path.write_text(GAP_WORLD)
    world = load_world(path)
    changes = None if timeout_free_m is None else json.dumps({"timeout_free_m": timeout_free_m})
    with SimRobot(world) as robot:
        agent = Agent(robot, world)
        bias = agent.make_bias(bias_config("map", map_changes=changes))
        assert isinstance(bias, MapBias)
        episode = agent.begin()
        bias.observe(episode.obs)
        for _ in range(30):  # 4.5 m east at 0.3 m/s
            agent.advance(episode, 0.0)
            bias.observe(episode.obs)
    grid = bias.grid
    iy, ix, _ = grid.geometry.cells(np.arange(3.65, 4.4, 0.1), np.full(8, 3.0))
    assert not grid.occupied()[iy, ix].any()  # the gap, 0.15 m in from its sides: no obstacle
    if timeout_free_m is not None:
        assert (grid.logodds[iy, ix] < 0).all()  # and free
    iy, ix, _ = grid.geometry.cells(np.arange(1.55, 3.3, 0.1), np.full(18, 2.95))
    assert grid.occupied()[iy, ix].mean() > 0.8  # the wall's face seen as an obstacle
    if timeout_free_m is None:
        return
    route = bias.plan().path((4.0, 1.5))
    crossing = route[np.abs(route[:, 1] - 3.0) < 0.15]
    assert len(crossing) and (np.abs(crossing[:, 0] - 4.0) < 0.3).all()


def test_the_map_bias_steers_the_fuzzy_rules_to_the_waypoint(paper_world) -> None:
    spec = RobotSpec.from_urdf()
    bias = MapBias(bias_config("map"), spec, paper_world.arena, paper_world.goal)
    obs = SimpleNamespace(depths=np.full(5, 2.0), pose=paper_world.home, theta=0.0, reading=None)
    waypoint = bias.waypoint(paper_world.home)
    theta = math.atan2(waypoint[1] - paper_world.home.y, waypoint[0] - paper_world.home.x)
    assert bias(obs) == pytest.approx(float(bias_turn_rate(obs.depths, theta, bias.cfg)))
    fuzzy = FuzzyBias(BiasConfig())
    assert fuzzy(obs) == float(bias_turn_rate(obs.depths, 0.0, BiasConfig()))


def test_the_paper_bias_needs_no_map_and_is_the_library_s_default() -> None:
    assert bias_config("fuzzy") == BiasConfig() and BiasConfig().map is None
    with pytest.raises(ValueError, match="--bias: expected one of fuzzy, map, got 'maps'"):
        bias_config("maps")
    with pytest.raises(ValueError, match="Agent.make_bias"):
        BiasController(bias_config("map"))
    # as metadata holds it (a record without timeout_free_m freed a time-out's whole cone)
    assert BiasConfig(map={"cell_m": 0.2}).map == MapConfig(cell_m=0.2, timeout_free_m=2.0)
    with pytest.raises(ValueError, match="MapConfig.cell_m: expected 0.02 to 1 m"):
        MapConfig(cell_m=5.0)


MAP_RUN = TrainConfig(trials=3, seed=2, bias=bias_config("map"), trainer=TrainerConfig(max_steps=60))


def test_resume_keeps_the_map_byte_for_byte(tmp_path: Path, paper_world) -> None:
    whole = train(paper_world, tmp_path / "whole", MAP_RUN, sim_factory())
    part = TrainConfig(trials=2, seed=2, bias=MAP_RUN.bias, trainer=MAP_RUN.trainer)
    train(paper_world, tmp_path / "split", part, sim_factory())
    resumed = train(paper_world, tmp_path / "split", MAP_RUN, sim_factory(), resume=True)
    assert whole.learner.bias_map is not None and np.abs(whole.learner.bias_map).sum() > 0
    assert whole.learner.bias_map.tobytes() == resumed.learner.bias_map.tobytes()
    with np.load(checkpoint.npz_path(tmp_path / "split")) as saved:
        assert saved["map"].tobytes() == resumed.learner.bias_map.tobytes()
    meta = json.loads((tmp_path / "split" / checkpoint.META).read_text())
    assert meta["bias"]["map"]["cell_m"] == 0.1
    with pytest.raises(ValueError, match="bias: the run has"):
        train(
            paper_world,
            tmp_path / "split",
            TrainConfig(trials=4, seed=2, trainer=MAP_RUN.trainer),
            sim_factory(),
            resume=True,
        )


def test_trc_bias_and_train_draw_the_map(tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch) -> None:
    """The map figure of ``trc bias`` and ``trc train`` is drawn from the run's own map: its
    occupancy probabilities where the grid lies, every trial's estimated path, and the plan from
    home on that map; and written."""
    from trc.experiment.run import figures as plotting

    drawn: list[tuple[MapBias, list, object]] = []  # (the bias, its trials, the figure) per map figure
    real_map_figure, real_save = plotting.map_figure, plotting.save_figure
    saved: dict[str, object] = {}

    def map_figure(world, bias, trials, out, title=""):  # type: ignore[no-untyped-def]
        path = real_map_figure(world, bias, trials, out, title)
        drawn.append((bias, list(trials), saved[str(out)]))
        return path

    def save_figure(fig, out):  # type: ignore[no-untyped-def]
        saved[str(out)] = fig  # its artists stay readable once it is closed
        return real_save(fig, out)

    monkeypatch.setattr(plotting, "map_figure", map_figure)
    monkeypatch.setattr(plotting, "save_figure", save_figure)
    world_path = WORLDS_DIR / "suite" / "suite_04_u_trap.toml"
    world = load_world(world_path)
    assert (
        main(["bias", "--world", str(world_path), "--bias", "map", "--trials", "2", "--out", str(tmp_path / "b")])
        == 0
    )
    capsys.readouterr()
    assert main(["train", "--bias", "map", "--trials", "2", "--out", str(tmp_path / "t"), "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)["figures"]
    assert Path(figures["map"]) == tmp_path / "t" / "figures" / "map.png"
    assert len(drawn) == 2
    for (bias, trials, fig), png in zip(drawn, [tmp_path / "b" / "map.png", Path(figures["map"])], strict=True):
        assert png.read_bytes()[:4] == b"\x89PNG"
        assert isinstance(bias, MapBias) and len(trials) >= 1
        ax = fig.axes[0]  # type: ignore[union-attr]
        (image,) = ax.get_images()
        expected = 1.0 - 1.0 / (1.0 + np.exp(bias.grid.logodds))
        assert np.array_equal(np.asarray(image.get_array()), expected)
        assert expected.min() < 0.2 and expected.max() > 0.8  # a map that saw free space and walls
        assert tuple(image.get_extent()) == tuple(bias.grid.geometry.extent())
        lines = [np.column_stack([line.get_xdata(), line.get_ydata()]) for line in ax.lines]
        for trial in trials:  # every trial's estimated path, as it was driven
            assert any(np.array_equal(line, trial.estimated_path[:, :2]) for line in lines)
        home = (world if png.parent.name == "b" else load_world("paper")).home  # train's default world
        plan = bias.plan().path((home.x, home.y))
        assert any(np.array_equal(line, plan) for line in lines)  # the plan from home, on this map


def test_the_map_bias_is_the_run_s_through_every_command(tmp_path: Path, capsys) -> None:
    """``--bias map`` is recorded in the run and in a sweep's records, and what reads a run back
    (``evaluate``, ``--resume``) drives with it; the paper's bias is the default."""
    world = str(WORLDS_DIR / "open.toml")
    run = tmp_path / "t"
    assert (
        main(["train", "--world", world, "--bias", "map", "--trials", "1", "--no-figures", "--out", str(run)])
        == 0
    )
    assert json.loads((run / "learner.json").read_text())["bias"]["map"]["passage"] == "corridor"
    assert main(["train", "--world", world, "--resume", str(run), "--trials", "2", "--no-figures"]) == 0
    meta = json.loads((run / "learner.json").read_text())
    assert meta["bias"]["map"] is not None and meta["trials_done"] == 2
    assert np.load(next(run.glob("learner-*.npz")))["map"].size > 0  # the map went on with the run
    capsys.readouterr()
    assert main(["evaluate", str(run), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["outcome"] == "goal"
    for command in (
        ["benchmark", "--worlds", world, "--seeds", "1", "--trials", "1"],
        ["reproduce", "--world", world, "--seeds", "1", "--trials", "1"],
    ):
        for bias, expected in (("map", True), ("fuzzy", False)):
            out = tmp_path / f"{command[0]}_{bias}"
            assert main([*command, "--bias", bias, "--workers", "1", "--out", str(out), "--json"]) == 0
            (record,) = [p for p in (out / "records").rglob("*.json")]
            assert (json.loads(record.read_text())["settings"]["bias"]["map"] is not None) == expected


def rewrite_map(run: Path, map_of: object) -> None:
    """The run's checkpoint with its map replaced by ``map_of(map)`` (``None``: no map), the
    network's SHA-256 in learner.json brought up to match, as a careful hand would."""
    import hashlib
    import io

    meta_path = run / checkpoint.META
    meta = json.loads(meta_path.read_text())
    npz = run / meta["npz"]
    with np.load(npz) as arrays:
        kept = {k: np.array(arrays[k]) for k in arrays.files}
    new = map_of(kept.pop("map"))  # type: ignore[operator]
    if new is not None:
        kept["map"] = new
    buf = io.BytesIO()
    np.savez(buf, **kept)
    npz.write_bytes(buf.getvalue())
    meta["npz_sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
    meta_path.write_text(json.dumps(meta))


def poisoned(value: float) -> object:
    def put(m: np.ndarray) -> np.ndarray:
        m = m.copy()
        m[3, 4] = value
        return m

    return put


@pytest.mark.parametrize(
    ("map_of", "expected"),
    [
        (poisoned(math.nan), "map: expected finite log odds, got nan at row 3, column 4"),
        (poisoned(math.inf), "map: expected finite log odds, got inf at row 3, column 4"),
        (poisoned(1e300), "map: expected log odds within +-4 (GridConfig.l_bound), got 1e+300 at row 3, column 4"),
        (lambda m: m[:-1], "map: expected a grid of shape"),
        (lambda m: None, "map: missing, though the run's bias plans on a map"),
    ],
    ids=["nan", "inf", "1e300", "shape", "none"],
)
def test_a_map_run_s_checkpoint_whose_map_is_no_map_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], map_of: object, expected: str
) -> None:
    """What the map holds is checked as the network's fields are: finite log odds within the
    evidence clamp, on the grid's shape, and there at all; not resumed, trained on and saved again."""
    world = str(WORLDS_DIR / "open.toml")
    run = tmp_path / "t"
    assert main(["train", "--world", world, "--bias", "map", "--trials", "1", "--no-figures", "--out", str(run)]) == 0
    rewrite_map(run, map_of)
    capsys.readouterr()
    assert main(["train", "--world", world, "--resume", str(run), "--trials", "2", "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and expected in err, err
    assert json.loads((run / checkpoint.META).read_text())["trials_done"] == 1  # nothing trained on


def test_the_map_bias_runs_unchanged_over_can(tmp_path: Path) -> None:
    """The map needs only the readings and the estimate: over the CAN bus (a mock controller on
    python-can's virtual bus) the map bias trains and keeps its map in the checkpoint as in the
    simulator, trial for trial the same."""
    world = str(WORLDS_DIR / "suite" / "suite_04_u_trap.toml")
    runs = {}
    for backend in (["--backend", "can", "--mock"], []):
        out = tmp_path / ("can" if backend else "sim")
        argv = [
            "train",
            "--world",
            world,
            "--bias",
            "map",
            "--trials",
            "2",
            "--no-figures",
            "--out",
            str(out),
        ]
        assert main([*argv, *backend]) == 0
        runs[out.name] = out
    rows = {
        k: [line.split(",")[:6] for line in (v / "trials.csv").read_text().splitlines()]
        for k, v in runs.items()
    }
    assert rows["can"] == rows["sim"]
    maps = {k: np.load(next(v.glob("learner-*.npz")))["map"] for k, v in runs.items()}
    assert maps["can"].any() and np.array_equal(maps["can"], maps["sim"])


def test_the_geometry_converts_points_cells_and_flat_indices_both_ways() -> None:
    geo = GridGeometry((-0.5, -0.5), 0.1, (90, 110))
    iy, ix, _ = geo.cells(np.array([0.0, 10.45]), np.array([0.0, 7.45]))
    flat = geo.index(iy, ix)
    assert flat.tolist() == [5 * 110 + 5, 79 * 110 + 109]
    rows, cols = geo.rows_columns(flat)
    assert rows.tolist() == iy.tolist() and cols.tolist() == ix.tolist()
    x, y = geo.centre(rows, cols)
    assert x == pytest.approx([0.05, 10.45]) and y == pytest.approx([0.05, 7.45])
    assert geo.cell_of((0.0, 0.0)) == flat[0]
    assert geo.cell_of((-9.0, 99.0)) == geo.index(np.int64(89), np.int64(0))  # clipped into the grid


def test_each_passage_gives_the_rules_their_depths_and_settings() -> None:
    spec = RobotSpec.from_urdf()
    cfg = BiasConfig()
    pose, waypoint = Pose(0.55, 2.05, 0.0), (1.55, 2.05)
    blind = SimpleNamespace(depths=np.full(5, 1.0), pose=pose, theta=0.0, reading=None)
    assert AsSensed(cfg)(blind, waypoint) == (blind.depths, cfg)
    corridor = Corridor(cfg, spec, 0.45)
    assert corridor(blind, waypoint) == (blind.depths, cfg)  # no reading kept: the depths as sensed
    ranges = np.full(spec.n_sonars, 1.0)
    reading = SimpleNamespace(sonar_ranges=ranges)
    seen = SimpleNamespace(depths=np.full(5, 1.0), pose=pose, theta=0.0, reading=reading)
    depths, same = corridor(seen, waypoint)
    expected = region_depths(corridor_ranges(spec, pose, ranges, waypoint, 0.45), region_masks(spec))
    assert same is cfg and np.array_equal(depths, expected)
    assert depths.max() == spec.sonar_max_range_m  # the echoes off the way read as nothing there
    geo = GridGeometry((0.0, 0.0), 0.1, (40, 40))
    free = np.zeros(geo.shape, dtype=bool)
    open_plan = Plan(geo, (3.55, 2.05), cell_costs(free, CFG), GridGraph(geo.shape))
    depths, lowered = ClearWay(cfg, 0.5, lambda p: open_plan)(blind, waypoint)
    assert lowered == dataclasses.replace(cfg, d_a=0.5) and depths is blind.depths
    blocked = free.copy()
    blocked[20, 10] = True  # on the way, at (1.05, 2.05)
    closed_plan = Plan(geo, (3.55, 2.05), cell_costs(blocked, CFG), GridGraph(geo.shape))
    assert ClearWay(cfg, 0.5, lambda p: closed_plan)(blind, waypoint) == (blind.depths, cfg)
    assert set(PASSAGES) == {"none", "corridor", "clear"}


#: Four sonars for hand computation: two at (0.3, 0) looking ahead, two at (0, 0.2) looking left.
FOUR = dataclasses.replace(
    RobotSpec.from_urdf(),
    sonars=(
        SonarSpec("sonar_front_0", Region.FRONT, 0.3, 0.0, 0.2, 0.0),
        SonarSpec("sonar_front_1", Region.FRONT, 0.3, 0.0, 0.2, 0.0),
        SonarSpec("sonar_left_0", Region.LEFT, 0.0, 0.2, 0.2, math.pi / 2),
        SonarSpec("sonar_left_1", Region.LEFT, 0.0, 0.2, 0.2, math.pi / 2),
    ),
)


@pytest.mark.parametrize(
    ("pose", "ranges", "waypoint", "expected"),
    [
        # ahead on the way (1.3, 0): kept; a time-out stays one; left at (0, 1.2), 1.2 m off the
        # way: nothing there; left at (0, 0.4), 0.4 m off its start: kept (near the robot)
        (Pose(0.0, 0.0, 0.0), [1.0, 2.0, 1.0, 0.2], (2.0, 0.0), [1.0, 2.0, 2.0, 0.2]),
        # ahead beyond the waypoint (2.2, 0), 1.2 m past its end: nothing there; (1.2, 0), 0.2 m
        # past it: kept; left at (0, 0.5), 0.5 m off: nothing there, at (0, 0.4): kept
        (Pose(0.0, 0.0, 0.0), [1.9, 0.9, 0.3, 0.2], (1.0, 0.0), [2.0, 0.9, 2.0, 0.2]),
        # turned to face +y at (1, 1): the front sonars look along the way to (1, 3), (1, 2.3) and
        # (1, 2.8) on it; the left ones look along -x from (0.8, 1), (-0.2, 1) 1.2 m off, and
        # (0.4, 1) 0.6 m off: both nothing there
        (Pose(1.0, 1.0, math.pi / 2), [1.0, 1.5, 1.0, 0.4], (1.0, 3.0), [1.0, 1.5, 2.0, 2.0]),
        # a waypoint at the robot: the way is its centre, an echo within the half width of it kept
        (Pose(0.0, 0.0, 0.0), [0.1, 0.5, 0.2, 1.0], (0.0, 0.0), [0.1, 2.0, 0.2, 2.0]),
    ],
    ids=["ahead-and-left", "beyond-the-waypoint", "turned", "at-the-waypoint"],
)
def test_the_corridor_keeps_only_the_echoes_near_the_way(
    pose: Pose, ranges: list[float], waypoint: tuple[float, float], expected: list[float]
) -> None:
    got = corridor_ranges(FOUR, pose, np.array(ranges), waypoint, 0.45)
    assert got.tolist() == pytest.approx(expected)
    assert ranges == pytest.approx(list(ranges))  # the readings themselves are left as they are


def test_the_way_is_clear_only_beyond_every_obstacle_s_margins() -> None:
    """``Plan.clear_between`` (the ``clear`` passage's test of the way): clear only where every
    cell of the way costs 1, which one obstacle's cell at (1.05, 2.05) makes of the cells within
    1.0 m of it (its margin 0.35 m, its inflation to 1.0 m)."""
    geo = GridGeometry((0.0, 0.0), 0.1, (40, 40))
    occupied = np.zeros(geo.shape, dtype=bool)
    occupied[20, 10] = True
    plan = Plan(geo, (3.55, 3.55), cell_costs(occupied, CFG), GridGraph(geo.shape))
    along = Pose(0.55, 2.05, 0.0)
    assert not plan.clear_between(along, (1.55, 2.05))  # through the obstacle
    assert not plan.clear_between(Pose(0.55, 2.85, 0.0), (1.55, 2.85))  # 0.8 m off: in its inflation
    assert plan.clear_between(Pose(0.55, 3.15, 0.0), (1.55, 3.15))  # 1.1 m off: clear
    assert not plan.clear_between(along, (0.05, 2.05))  # away from it, but starting 0.5 m off it
    assert not plan.clear_between(Pose(0.55, 0.55, 0.0), (1.55, 3.55))  # the diagonal passes 0.6 m off
    assert plan.clear_between(Pose(2.55, 0.55, 0.0), (3.55, 3.55))  # one farther east: 1.8 m off
    assert plan.clear_between(Pose(3.0, 3.0, 0.0), (9.0, 9.0))  # the part outside the grid is not read


def test_the_map_bias_s_corridor_drops_the_echoes_of_a_passage_s_sides(tmp_path: Path) -> None:
    """The default passage with a reading the simulator gives: in a corridor 2.1 m wide, its walls
    0.8 m and 1.3 m from the robot's centre, every echo is of a side, off the way to the waypoint
    by more than 0.45 m, so the rules steer with nothing pressing (all five depths at the 2 m
    time-out), towards the waypoint, not away from the nearer wall as the sensed depths would."""
    world_path = tmp_path / "corridor.toml"
    world_path.write_text(
        'name = "corridor"\n[arena]\nsize = [10.0, 8.0]\n[home]\npose = [2.5, 4.0, 0.0]\n'
        "[goal]\nposition = [9.0, 4.0]\nradius = 0.4\n"
        '[[obstacles]]\nshape = "box"\ncenter = [4.5, 5.3]\nsize = [5.0, 0.2]\n'
        '[[obstacles]]\nshape = "box"\ncenter = [4.5, 3.1]\nsize = [5.0, 0.2]\n'
    )
    world = load_world(world_path)
    spec = RobotSpec.from_urdf()
    with SimRobot(world) as robot:
        reading = robot.reset(world.home)
    sensed = region_depths(reading.sonar_ranges, region_masks(spec))
    assert sensed[0] < 0.6 and sensed[4] < 1.0  # the walls' echoes, both sides
    obs = Observation(sensed, world.home, theta=0.0, goal_distance=6.1, bumped=False, reading=reading)
    bias = MapBias(bias_config("map"), spec, world.arena, world.goal)
    assert bias.map_cfg.passage == "corridor"  # the default
    bias.begin(obs)
    waypoint = bias.waypoint(world.home)
    assert 3.0 < waypoint[0] < 4.0 and 4.0 <= waypoint[1] < 4.4  # ahead, to the corridor's middle
    depths, cfg = bias.passage(obs, waypoint)
    assert depths.tolist() == [spec.sonar_max_range_m] * 5
    theta = math.atan2(waypoint[1] - world.home.y, waypoint[0] - world.home.x)
    turn = bias(obs)
    assert turn == pytest.approx(float(bias_turn_rate(np.full(5, spec.sonar_max_range_m), theta, cfg)))
    assert turn < float(bias_turn_rate(sensed, theta, cfg)) - 0.05  # less of a swerve from the wall


@pytest.mark.parametrize("passage", ["none", "corridor", "clear"])
def test_the_map_bias_drives_its_passage_s_depths_and_settings(paper_world, passage: str) -> None:
    spec = RobotSpec.from_urdf()
    cfg = BiasConfig(map=MapConfig(passage=passage))
    bias = make_bias(cfg, spec, paper_world.arena, paper_world.goal)
    assert isinstance(bias, MapBias)
    assert isinstance(make_bias(BiasConfig(), spec, paper_world.arena, paper_world.goal), FuzzyBias)
    bumpers = np.zeros(len(spec.bumpers), dtype=bool)
    reading = SimpleNamespace(sonar_ranges=np.full(spec.n_sonars, 1.2), bumpers=bumpers)
    obs = SimpleNamespace(depths=np.full(5, 1.2), pose=paper_world.home, theta=0.0, reading=reading)
    bias.begin(obs)
    waypoint = bias.waypoint(obs.pose)
    depths, used = bias.passage(obs, waypoint)
    theta = math.atan2(waypoint[1] - obs.pose.y, waypoint[0] - obs.pose.x) - obs.pose.theta
    assert bias(obs) == pytest.approx(float(bias_turn_rate(depths, theta, used)))


@pytest.mark.parametrize(
    ("settings", "fields", "message"),
    [
        (GridConfig, {"cell_m": 5.0}, "GridConfig.cell_m: expected 0.02 to 1 m"),
        (PlannerConfig, {"clearance_m": 9.0}, "PlannerConfig.clearance_m: expected 0 to 5 m"),
        (MapConfig, {"clear_d_a": 2}, "MapConfig.clear_d_a: expected 0 to 1, got 2"),
        (MapConfig, {"passage": "wide"}, "MapConfig.passage: expected one of none, corridor, clear"),
    ],
)
def test_each_part_of_the_map_s_settings_names_itself_in_its_errors(settings, fields, message) -> None:
    with pytest.raises(ValueError, match=message):
        settings(**fields)


def test_the_map_bias_s_settings_are_one_record_of_fields_as_a_run_keeps_them() -> None:
    extra = {"lookahead_m": 1.0, "passage": "corridor", "corridor_m": 0.3, "clear_d_a": 0.5}
    assert dataclasses.asdict(MapConfig()) == {**dataclasses.asdict(PlannerConfig()), **extra}


def test_a_map_run_recorded_before_timeout_free_m_reads_as_it_ran() -> None:
    """A run's record without the field freed a time-out's whole cone (2 m); one with it keeps its own."""
    recorded = dataclasses.asdict(MapConfig())
    del recorded["timeout_free_m"]
    assert BiasConfig(map=recorded).map.timeout_free_m == 2.0
    assert BiasConfig(map=dataclasses.asdict(MapConfig())).map == MapConfig()


def test_a_time_out_frees_its_cone_only_as_far_as_it_is_trusted() -> None:
    """``timeout_free_m``: a sonar that smooth walls at a glancing angle do not answer times out
    before them, so its time-out may free only the near part of its cone; an echo frees its own."""
    near = dataclasses.replace(CFG, timeout_free_m=1.0)
    grid = OccupancyGrid(ONE_SONAR, (4.0, 4.0), near)
    grid.update(AXIS, [ONE_SONAR.sonar_max_range_m], [])
    row = grid.logodds[20]
    assert row[:10] == pytest.approx(np.full(10, CFG.l_free)) and not row[10:].any()
    grid = OccupancyGrid(ONE_SONAR, (4.0, 4.0), near)
    grid.update(AXIS, [1.5], [])  # an echo at 1.5 m frees its cone up to it whatever the setting
    assert grid.logodds[20][:14] == pytest.approx(np.full(14, CFG.l_free))
    with pytest.raises(ValueError, match="timeout_free_m: expected a finite number > 0"):
        dataclasses.replace(CFG, timeout_free_m=0.0)


def test_a_diagonal_wall_one_cell_thick_is_not_crossed_between_its_cells() -> None:
    geo = GridGeometry((0.0, 0.0), 0.1, (30, 30))
    occupied = np.eye(30, dtype=bool)[::-1]  # a wall from (0, 3) m to (3, 0) m, cells touching at corners
    bare = MapConfig(margin_m=0.0, clearance_m=0.0, inflation_m=0.0)
    plan = Plan(geo, (2.55, 2.55), cell_costs(occupied, bare), GridGraph(geo.shape))
    # the only ways are through the wall's cells or between two of them: both cost a blocked cell's
    assert plan.cost_to_goal[2, 2] >= BLOCKED_COST * 0.1
    open_grid = Plan(geo, (2.55, 2.55), cell_costs(np.zeros_like(occupied), bare), GridGraph(geo.shape))
    assert open_grid.cost_to_goal[2, 2] == pytest.approx(23 * math.sqrt(2) * 0.1)
    # an axis step between two occupied cells' sides is no squeeze: a wall with a gap of one cell
    wall = np.zeros((30, 30), dtype=bool)
    wall[15, :] = True
    wall[15, 10] = False
    through = Plan(geo, (1.05, 2.55), cell_costs(wall, bare), GridGraph(geo.shape))
    assert through.cost_to_goal[5, 10] < 3.0  # straight up through the gap [m x 1]


def test_the_plan_narrows_its_clearance_only_where_the_wide_one_leaves_no_way() -> None:
    spec = RobotSpec.from_urdf()
    narrow = MapConfig(margin_m=0.0, clearance_m=0.4, least_clearance_m=0.3)
    assert narrow.clearances == (0.4, 0.3) and MapConfig().clearances == (0.35,)
    assert MapConfig(clearance_m=0.45).clearances == (0.45,)  # never narrowed unless asked
    for bad in (-0.1, 0.4):
        with pytest.raises(ValueError, match=r"least_clearance_m: expected 0 to clearance_m \(0.35 m\) or none"):
            MapConfig(least_clearance_m=bad)
    with pytest.raises(ValueError, match="corridor_m: expected more than what the narrower plan gives up"):
        MapConfig(clearance_m=0.9, least_clearance_m=0.3)  # the corridor would be 0.45 - 0.6 m wide
    # openings of 7 and 21 cells in a wall one cell thick: 0.35 m and 1.05 m from the middle
    # cell's centre to the sides' edges
    for cells, clearance in ((7, 0.3), (21, 0.4)):
        bias = MapBias(BiasConfig(map=narrow), spec, (6.0, 6.0), (2.95, 5.0))
        geo = bias.grid.geometry
        ys, xs = geo.centre(np.arange(geo.shape[0]), np.arange(geo.shape[1]))
        row = np.abs(ys - 3.05) < 0.01  # the wall at y 3.0 ... 3.1 m
        closed = (np.abs(xs - 2.95) > cells * 0.05)[None, :] & row[:, None]
        bias.grid.load(np.where(closed, narrow.l_bound, 0.0))
        plan = bias.plan(Pose(2.95, 1.0, math.pi / 2))
        assert plan.clearance_m == clearance, cells
        path = plan.path((2.95, 1.0))
        crossing = path[np.abs(path[:, 1] - 3.05) < 0.01]
        assert len(crossing) and np.all(np.abs(crossing[:, 0] - 2.95) < cells * 0.05), cells


def test_the_corridor_narrows_by_what_the_plan_gave_up_of_its_clearance() -> None:
    spec = RobotSpec.from_urdf()
    plans = {0.35: SimpleNamespace(clearance_m=0.35), 0.3: SimpleNamespace(clearance_m=0.3)}
    for kept, half in ((0.35, 0.45), (0.3, 0.4)):
        corridor = Corridor(BiasConfig(), spec, 0.45, plan=lambda pose, k=kept: plans[k], clearance_m=0.35)
        assert corridor.half_width(Pose(0.0, 0.0, 0.0)) == pytest.approx(half)


def test_a_run_that_sees_the_plan_resumes_as_it_would_have_gone_on(tmp_path: Path, paper_world) -> None:
    sees = dataclasses.replace(MAP_RUN, learner=LearnerConfig(situation="plan"))
    whole = train(paper_world, tmp_path / "whole", sees, sim_factory())
    train(paper_world, tmp_path / "split", dataclasses.replace(sees, trials=2), sim_factory())
    resumed = train(paper_world, tmp_path / "split", sees, sim_factory(), resume=True)
    assert whole.learner.net.n_inputs == 11 == resumed.learner.net.n_inputs
    n = whole.learner.net.size
    assert np.array_equal(whole.learner.net.centres[:n], resumed.learner.net.centres[:n])
    # a checkpoint of nine inputs per neuron is no network of the plan's situation
    eq3 = dataclasses.replace(MAP_RUN, trials=1, learner=LearnerConfig(situation="paper"))
    train(paper_world, tmp_path / "paper", eq3, sim_factory())
    meta = tmp_path / "paper" / checkpoint.META
    doc = json.loads(meta.read_text())
    doc["learner"]["situation"] = "plan"
    meta.write_text(json.dumps(doc))
    with pytest.raises(checkpoint.CheckpointError, match="expected 11 inputs per neuron"):
        train(paper_world, tmp_path / "paper", sees, sim_factory(), resume=True)


def test_the_map_s_settings_are_changed_by_map_and_kept_by_the_run(tmp_path: Path, capsys) -> None:
    """``--map`` changes MapConfig fields of ``--bias map``; the run records them, the benchmark's
    title and document name them; with the paper's bias, a field that is none, or no object, it is
    one line."""
    world = str(WORLDS_DIR / "open.toml")
    run = tmp_path / "t"
    flags = ["--bias", "map", "--map", '{"least_clearance_m": 0.3}']
    assert main(["train", "--world", world, *flags, "--trials", "1", "--no-figures", "--out", str(run)]) == 0
    assert json.loads((run / "learner.json").read_text())["bias"]["map"]["least_clearance_m"] == 0.3
    out = tmp_path / "bench"
    command = ["benchmark", "--worlds", world, "--seeds", "1", "--trials", "1", "--workers", "1"]
    assert main([*command, *flags, "--out", str(out), "--json"]) == 0
    document = json.loads((out / "benchmark.json").read_text())
    assert document["bias"] == "map" and document["map_changes"] == {"least_clearance_m": 0.3}
    assert "`--bias map` with `--map '{\"least_clearance_m\": 0.3}'`" in document["title"]
    capsys.readouterr()
    for bad, message in (
        (
            ["--bias", "fuzzy", "--map", '{"cell_m": 0.1}'],
            "--map: the map's settings need a bias with a map: expected --bias map with it, got --bias fuzzy",
        ),
        (["--bias", "map", "--map", '{"cells": 1}'], "--map: cells: expected one of arc_depth_m,"),
        (["--bias", "map", "--map", "0.3"], "--map: expected a JSON object of MapConfig fields, got '0.3'"),
    ):
        assert main(["train", "--world", world, *bad, "--trials", "1", "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {message}") and err.count("\n") == 1, err


def test_a_run_from_before_the_plan_s_situation_resumes_with_eq3_s(tmp_path: Path, capsys) -> None:
    """A map run recorded before ``LearnerConfig.situation`` existed saw eq. 3 alone; resumed
    without ``--learner`` it goes on so (the run's own learner settings); with another ``--learner`` it is refused with one line."""
    world = str(WORLDS_DIR / "open.toml")
    run = tmp_path / "old"
    base = ["train", "--world", world, "--bias", "map", "--no-figures", "--out", str(run)]
    assert main([*base, "--trials", "1", "--learner", '{"situation": "paper"}']) == 0
    meta = run / "learner.json"
    doc = json.loads(meta.read_text())
    del doc["learner"]["situation"], doc["learner"]["plan_weight"]  # as a run of before
    meta.write_text(json.dumps(doc))
    assert main(["train", "--world", world, "--resume", str(run), "--trials", "2", "--no-figures"]) == 0
    assert json.loads(meta.read_text())["learner"]["situation"] == "paper"
    assert json.loads(meta.read_text())["trials_done"] == 2
    capsys.readouterr()
    argv = ["train", "--world", world, "--resume", str(run), "--trials", "3", "--no-figures"]
    assert main([*argv, "--learner", '{"situation": "plan"}']) == 2
    err = capsys.readouterr().err
    assert "learner: the run has {situation: 'paper'}, resumed with {situation: 'plan'}" in err, err


@pytest.mark.parametrize(
    ("argv", "bias"),
    [
        (["train"], "map"),
        (["benchmark", "--worlds", "suite"], "map"),
        (["reproduce"], "map"),
        (["train", "--bias", "fuzzy"], "fuzzy"),
        (["reproduce", "--bias", "fuzzy", "--learner", "paper"], "fuzzy"),
    ],
)
def test_every_command_that_trains_defaults_to_the_map_bias_and_the_plan_s_situation(argv, bias) -> None:
    """One default everywhere: the map bias, the learner seeing the plan; ``--bias fuzzy
    --learner paper`` is the paper's method (eq. 3's situation, the paper's bias)."""
    from trc.cli import build_parser
    from trc.cli.backends import train_config_of

    args = build_parser().parse_args(argv)
    args.trials = args.trials or 1  # ``trc train``'s default is the run's own length, or 50
    cfg = train_config_of(args)
    assert cfg.bias == BIASES[bias]
    assert cfg.learner.situation == ("paper" if "paper" in argv else "plan")
    if bias == "map":
        assert (cfg.bias.map.corridor_m, cfg.bias.map.timeout_free_m) == (0.3, 0.5)
    args = build_parser().parse_args(["bias"])
    assert args.bias is None and DEFAULT_BIAS_NAME == "map"  # ``trc bias`` takes the same default


def test_map_alone_on_a_resume_asks_for_the_map_bias_with_those_settings(tmp_path: Path, capsys) -> None:
    """``--map`` without ``--bias`` names the map bias (the default) with its settings, on a fresh
    run as on a resumed one: a resumed run whose bias differs is refused with one line, not
    resumed with ``--map`` dropped."""
    world = str(WORLDS_DIR / "open.toml")
    for bias in ("fuzzy", "map"):
        run = tmp_path / bias
        base = ["train", "--world", world, "--no-figures", "--out", str(run)]
        assert main([*base, "--trials", "1", "--bias", bias, "--physics", "kinematic"]) == 0
        capsys.readouterr()
        assert main([*base, "--trials", "2", "--resume", "--map", '{"corridor_m": 0.45}']) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "bias" in err and err.count("\n") == 1, err
    fresh = tmp_path / "fresh"
    flags = ["--trials", "1", "--no-figures", "--physics", "kinematic", "--map", '{"corridor_m": 0.45}']
    assert main(["train", "--world", world, *flags, "--out", str(fresh)]) == 0
    assert json.loads((fresh / "learner.json").read_text())["bias"]["map"]["corridor_m"] == 0.45
