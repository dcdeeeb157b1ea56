"""The specular sonar (``SonarModel``): what a smooth wall, a corner and a cylinder echo, and what
they send away."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from hal import Obstacle, Pose, SensorNoise, SimConfig, World
from hal.sim import SimRobot
from hal.sim.sonar import RayFate, echoing_corners, in_beam, incidence_cosines, reflect
from hal.simconfig import PhysicsMode, SonarMode, SonarModel
from tests.worlds import small_world

SPECULAR = SonarModel(mode=SonarMode.SPECULAR)

#: One box and one cylinder in the middle of a large arena
BOX_WORLD = small_world(
    "box",
    (12.0, 12.0),
    Pose(2.0, 2.0, 0.0),
    (11.0, 11.0),
    Obstacle("box", (6.0, 6.0), (1.0, 1.0)),
    Obstacle("cylinder", (9.0, 3.0), radius=0.3),
)


@pytest.fixture(params=list(PhysicsMode))
def mode(request: pytest.FixtureRequest) -> PhysicsMode:
    return PhysicsMode(request.param)


def robot(world: World, mode: PhysicsMode, sonar: SonarModel = SPECULAR, **kwargs: object) -> SimRobot:
    return SimRobot(world, config=SimConfig(mode=mode, sonar=sonar), **kwargs)  # type: ignore[arg-type]


def front(robot: SimRobot, pose: Pose) -> float:
    """The front sonar's reading at ``pose``."""
    reading = robot.reset(pose)
    return float(reading.sonar_ranges[robot.spec.sonar_names.index("sonar_front_1")])


def test_the_geometry() -> None:
    d = np.array([[1.0, 0.0, 0.0], [math.cos(1.0), math.sin(1.0), 0.0]])
    n = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert incidence_cosines(d, n) == pytest.approx([1.0, math.cos(1.0)])
    assert reflect(d, n) == pytest.approx(np.array([[-1.0, 0.0, 0.0], [-math.cos(1.0), math.sin(1.0), 0.0]]))
    sensors, axes = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    points = np.array([[[1.0, 0.1], [1.0, 0.5], [3.0, 0.0], [-1.0, 0.0]]])
    assert in_beam(sensors, axes, points, math.radians(10), 2.0).tolist() == [[True, False, False, False]]


def test_a_wall_met_head_on_echoes_and_at_60_degrees_does_not(open_world: World, mode: PhysicsMode) -> None:
    """Head on, the west wall echoes as the ideal sonar has it; 60 degrees off its normal it sends
    every ray away (none comes back within the time-out), where the ideal sonar reads about 1 m."""
    with robot(open_world, mode) as specular, robot(open_world, mode, SonarModel()) as ideal:
        head_on = Pose(1.5, 4.0, math.pi)
        assert front(specular, head_on) == front(ideal, head_on) == pytest.approx(1.2, abs=0.01)
        glancing = Pose(0.8, 4.0, math.pi - math.radians(60))
        assert front(ideal, glancing) < 1.5
        assert front(specular, glancing) == specular.spec.sonar_max_range_m
        trace = specular._specular.trace()  # type: ignore[union-attr]
        k = specular.config.rays_per_sonar
        i = specular.spec.sonar_names.index("sonar_front_1")
        assert set(trace.fate[i * k : (i + 1) * k]) == {RayFate.AWAY}


def test_a_smooth_wall_is_heard_while_its_normal_lies_within_15_degrees_of_the_beam(
    open_world: World, mode: PhysicsMode
) -> None:
    """The sources' 15 degrees are the beam's: 5 degrees per ray over a fan 5 degrees apart hears
    the west wall 1.2 m away until the sonar's axis is 15 degrees off its normal, at nearly the
    perpendicular distance, and not beyond; a ray's own 15 degrees would hear it out to 25."""
    with robot(open_world, mode) as specular:
        for off, want in ((0.0, 1.2), (8.0, 1.2), (14.0, 1.2), (16.0, 2.0), (20.0, 2.0)):
            reading = front(specular, Pose(1.5, 4.0, math.pi - math.radians(off)))
            assert reading == pytest.approx(want, rel=0.012), off
    with robot(open_world, mode, SonarModel(mode=SonarMode.SPECULAR, critical_angle_deg=15.0)) as wide:
        assert front(wide, Pose(1.5, 4.0, math.pi - math.radians(20.0))) < 1.3


def test_a_bounce_is_heard_at_its_two_legs(mode: PhysicsMode) -> None:
    """A mirror 45 degrees across the front sonar's axis, 0.5 m ahead, sends the pulse north to a
    face square to it 0.6 m on, which sends it back the way it came: the sonar reads the two legs
    together (about 1.07 m), and without ``bounce`` the time-out (nothing else is in its beam)."""
    world = small_world(
        "mirror",
        (10.0, 10.0),
        Pose(1.0, 1.0, 0.0),
        (9.0, 9.0),
        Obstacle("box", (4.5, 5.0), (0.05, 1.0), yaw=math.radians(-45.0)),
        Obstacle("box", (4.5, 5.8), (1.0, 0.4)),
    )
    pose = Pose(4.0 - 0.3, 5.0, 0.0)  # the front sonar at (4.0, 5.0), pointing east
    flat = SonarModel(mode=SonarMode.SPECULAR, bounce=False)
    with robot(world, mode) as specular, robot(world, mode, flat) as no_bounce, robot(world, mode, SonarModel()) as ideal:
        assert front(ideal, pose) < 0.5  # the mirror itself, nearest where the fan meets it
        assert front(no_bounce, pose) == no_bounce.spec.sonar_max_range_m
        assert front(specular, pose) == pytest.approx(0.475 + 0.6, abs=0.03)
        trace = specular._specular.trace()  # type: ignore[union-attr]
        k = specular.config.rays_per_sonar
        i = specular.spec.sonar_names.index("sonar_front_1")
        assert RayFate.BOUNCE in set(trace.fate[i * k : (i + 1) * k])


def test_a_concave_corner_answers_from_any_side(
    open_world: World, mode: PhysicsMode) -> None:
    """Aimed into the arena's south-west corner from three sides, its walls met at 30 to 60
    degrees, the front sonar hears the corner itself: the two walls return the pulse."""
    with robot(open_world, mode) as specular:
        for heading in (-135.0, -120.0, -150.0):
            theta = math.radians(heading)  # the front sonar 1 m from the corner, pointing at it
            pose = Pose(-1.3 * math.cos(theta), -1.3 * math.sin(theta), theta)
            assert front(specular, pose) == pytest.approx(1.0, abs=0.02), heading


def test_a_convex_corner_and_a_cylinder_echo_from_any_angle(mode: PhysicsMode) -> None:
    """A box's corner, aimed at along its diagonal and off it (its faces 30 to 60 degrees off the
    rays), and a cylinder's side, echo at their distance."""
    with robot(BOX_WORLD, mode) as specular:
        for off in (0.0, 15.0, -15.0):
            theta = math.radians(225.0 + off)  # towards the box's corner at (6.5, 6.5)
            sensor = (6.5 - 1.2 * math.cos(theta), 6.5 - 1.2 * math.sin(theta))
            pose = Pose(sensor[0] - 0.3 * math.cos(theta), sensor[1] - 0.3 * math.sin(theta), theta)
            assert front(specular, pose) == pytest.approx(1.2, abs=0.02), off
        # the cylinder 8 degrees off the sonar's axis, 1.5 m to its centre: no ray meets its side
        # within 5 degrees of the normal (the nearest, 2 degrees off the centre, 10 degrees)
        off = math.radians(8.0)
        sensor = (9.0 - 1.5 * math.cos(off), 3.0 - 1.5 * math.sin(off))
        pose = Pose(sensor[0] - 0.3, sensor[1], 0.0)
        assert front(specular, pose) == pytest.approx(1.5 - 0.3, abs=0.01)
    with robot(BOX_WORLD, mode, SonarModel(mode=SonarMode.SPECULAR, edges=False)) as plain:
        assert front(plain, pose) > 1.3  # its side sends every ray away


def test_no_echo_is_the_time_out_exactly_under_noise(open_world: World, mode: PhysicsMode) -> None:
    """Where nothing echoes, the reading is the time-out to the bit, with sensor noise too; the
    same seed gives the same readings."""
    for sonar in (SonarModel(), SPECULAR):
        readings = []
        for _ in range(2):
            with robot(open_world, mode, sonar, noise=SensorNoise.realistic(), seed=3) as r:
                reading = r.reset(Pose(5.0, 4.0, 0.0))  # 4.7 m to the east wall, 3.7 m to the sides
                assert np.all(reading.sonar_ranges == r.spec.sonar_max_range_m)
                near = r.reset(Pose(1.5, 4.0, math.pi))  # the west wall 1.2 m ahead
                readings.append(near.sonar_ranges.copy())
                assert np.any((near.sonar_ranges < 1.3) & (near.sonar_ranges != 1.2))  # noisy echoes
        assert np.array_equal(readings[0], readings[1])


def test_the_model_is_a_setting_recorded_with_the_physics() -> None:
    sim = SimConfig(sonar=SPECULAR)
    assert sim.physics()["sonar"] == {
        "mode": "specular",
        "critical_angle_deg": 5.0,
        "bounce": True,
        "edges": True,
    }
    assert SimConfig(**sim.physics()) == sim
    assert "sonar" not in SimConfig().physics()  # the ideal sonar: as runs recorded before the model
    with pytest.raises(ValueError, match="SonarModel.critical_angle_deg: expected a number from 0 to 90"):
        SonarModel(critical_angle_deg=120.0)
    with pytest.raises(ValueError, match="SonarModel.mode: expected one of ideal, specular, got 'fuzzy'"):
        SonarModel(mode="fuzzy")  # type: ignore[arg-type]


def test_a_reading_that_follows_only_what_could_be_nearer_reads_as_the_whole_trace() -> None:
    """The reading (``SpecularSonar.ranges``) follows only the second legs and corners that could
    come before a sonar's nearest direct echo; it equals the whole trace's at every pose of a walk
    through boxes, cylinders and concave corners."""
    from hal import WORLDS_DIR, load_world

    rng = np.random.default_rng(5)
    yawed = [load_world(WORLDS_DIR / "suite" / f"suite_{k:02d}_{kind}.toml") for k, kind in ((1, "boxes"), (3, "staggered"))]
    assert any(o.yaw for w in yawed for o in w.obstacles)  # boxes turned: corners off 90 degrees
    for world in (BOX_WORLD, load_world(WORLDS_DIR / "paper.toml"), load_world(WORLDS_DIR / "bias_trap.toml"), *yawed):
        with robot(world, PhysicsMode.KINEMATIC) as r:
            specular = r._specular
            assert specular is not None
            checked = 0
            for _ in range(60):
                x, y = rng.uniform(0.5, world.arena[0] - 0.5), rng.uniform(0.5, world.arena[1] - 0.5)
                pose = Pose(x, y, rng.uniform(-math.pi, math.pi))
                if world.start_problem(pose) is not None:
                    continue
                r.reset(pose)
                whole = specular.trace()
                assert np.array_equal(specular.ranges(), whole.ranges), pose
                checked += int((whole.fate == RayFate.BOUNCE).any() or bool(whole.edges))
            assert checked > 5  # bounces and corners among the poses


def test_the_corners_that_echo_from_any_angle() -> None:
    """Two boxes side by side make one face: the corners they share echo no more than a wall does.
    A box against the arena's wall meets it in two concave corners, and the arena's own corners
    are concave: they echo (a corner reflector), as the boxes' corners in the open do (convex);
    where one box's side crosses another's, that is a corner too."""
    # the second box's west face on the first's east face; the third against the west wall
    boxes = [Obstacle("box", centre, (1.0, 1.0)) for centre in ((5.0, 5.0), (6.0, 5.0), (0.5, 8.0))]
    world = small_world("touching", (10.0, 10.0), Pose(2.0, 2.0, 0.0), (9.0, 9.0), *boxes)
    with robot(world, PhysicsMode.KINEMATIC) as r:
        corners = {(round(x, 3), round(y, 3)) for x, y in r._specular._corners}  # type: ignore[union-attr]
    convex = {(4.5, 4.5), (4.5, 5.5), (6.5, 4.5), (6.5, 5.5), (1.0, 7.5), (1.0, 8.5)}
    concave = {(0.0, 7.5), (0.0, 8.5), (0.0, 0.0), (10.0, 0.0), (0.0, 10.0), (10.0, 10.0)}
    assert corners == convex | concave
    crossed = [Obstacle("box", (3.0, 3.0), (2.0, 0.4)), Obstacle("box", (3.0, 3.0), (0.4, 2.0))]  # a plus
    plus = {tuple(np.round(c, 3)) for c in echoing_corners((10.0, 10.0), crossed)}
    assert {(2.8, 2.8), (3.2, 3.2), (2.8, 3.2), (3.2, 2.8)} <= plus  # where the arms meet: concave
    assert (2.0, 2.8) in plus and (3.0, 3.0) not in plus  # an arm's end in the open; inside: none
    # a corner sunk 1 mm into a neighbour is buried, no corner; where the sides cross, concave ones
    sunk = [Obstacle("box", (3.0, 3.0), (1.0, 1.0)), Obstacle("box", (3.749, 3.0), (0.5, 0.4))]
    kept = {tuple(np.round(c, 4)) for c in echoing_corners((10.0, 10.0), sunk)}
    assert (3.499, 2.8) not in kept and (3.499, 3.2) not in kept
    assert {(3.5, 2.8), (3.5, 3.2), (3.999, 2.8), (3.999, 3.2), (2.5, 2.5), (3.5, 3.5)} <= kept


@pytest.mark.parametrize("distance", [1.0, 1.7])
def test_a_concave_corner_is_heard_wherever_the_beam_holds_it(open_world: World, distance: float) -> None:
    """The arena's south-west corner, its walls 30 to 60 degrees off the beam, is heard at its
    distance with the sonar's axis anywhere within 8 degrees of it, between the rays too."""
    with robot(open_world, PhysicsMode.KINEMATIC) as specular:
        for off in np.arange(0.0, 8.01, 0.5):
            theta = math.radians(-120.0 + off)  # the front sonar at ``distance`` from the corner
            to = math.radians(-120.0)
            sonar = distance * -math.cos(to), distance * -math.sin(to)
            pose = Pose(sonar[0] - 0.3 * math.cos(theta), sonar[1] - 0.3 * math.sin(theta), theta)
            assert front(specular, pose) == pytest.approx(distance, abs=0.03), off


def test_the_model_s_fields_come_from_the_command_line_and_go_back_to_it() -> None:
    import argparse

    from trc.cli.backends import add_sim_arguments, sim_of
    from trc.experiment.run.robots import sim_flags

    parser = argparse.ArgumentParser()
    add_sim_arguments(parser)
    changes = '{"critical_angle_deg": 10, "bounce": false}'
    sim = sim_of(parser.parse_args(["--sonar", "specular", "--sonar-model", changes]))
    assert sim.sonar == SonarModel(mode=SonarMode.SPECULAR, critical_angle_deg=10.0, bounce=False)
    # what a mock controller's process is started with (trc bench can) is this model again
    assert sim_of(parser.parse_args(sim_flags(sim))) == sim
    assert "--sonar-model" not in sim_flags(SimConfig(sonar=SPECULAR))
    for bad, message in (
        ("[1]", "--sonar-model: expected a JSON object of SonarModel fields, got '[1]'"),
        ('{"angle": 3}', "--sonar-model: angle: expected one of bounce, critical_angle_deg, edges, mode"),
        ('{"mode": "ideal"}', "--sonar-model: mode: the sonar's mode is --sonar's"),
        ('{"critical_angle_deg": 120}', "--sonar-model: critical_angle_deg: expected a number from 0 to 90"),
    ):
        with pytest.raises(ValueError, match=re.escape(message)):
            sim_of(parser.parse_args(["--sonar", "specular", "--sonar-model", bad]))
    with pytest.raises(ValueError, match="--sonar-model: the model's fields shape only the specular sonar"):
        sim_of(parser.parse_args(["--sonar-model", changes]))


def test_the_picture_draws_every_ray_by_its_fate(open_world: World, tmp_path: Path) -> None:
    """``trc sense --out`` writes the picture; each ray is one line from its sonar, a second leg
    dashed where a ray was sent away, and the legend names the fates that occurred."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trc.cli import main
    from trc.worlds.drawing import draw_sonar_rays

    pose = Pose(1.2, 0.9, math.radians(-150.0))  # the south-west corner ahead, walls met obliquely
    with robot(open_world, PhysicsMode.KINEMATIC) as specular:
        specular.reset(pose)
        trace = specular.sonar_trace()
    fig, ax = plt.subplots()
    draw_sonar_rays(ax, trace)
    legs = int(np.sum(~np.isnan(trace.bounce_end[:, 0]) & (trace.fate >= RayFate.AWAY)))
    assert len(ax.lines) == len(trace.start) + legs + (1 if trace.edges else 0)
    labels = {t.get_text() for t in ax.legend().get_texts()}
    assert len(labels) == len({int(f) for f in trace.fate}) + (1 if trace.edges else 0) and legs > 0
    plt.close(fig)
    out = tmp_path / "rays.png"
    argv = ["sense", "--world", str(open_world.path), "--pose", "1.2", "0.9", "-150", "--sonar", "specular"]
    assert main([*argv, "--physics", "kinematic", "--out", str(out), "--json"]) == 0
    assert out.stat().st_size > 10_000 and out.read_bytes()[:4] == b"\x89PNG"
