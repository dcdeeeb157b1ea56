"""The simulator's kinematic mode: its motion model, its contacts along the motion, and how close it
drives to the dynamic mode."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from hal import Command, Obstacle, Pose, SimConfig, World
from hal.sim import PhysicsMode, SimRobot
from hal.sim.kinematic import arcs, increments, lag_integral, lag_value, steps_for
from tests.worlds import small_world

KINEMATIC = SimConfig(mode=PhysicsMode.KINEMATIC)

#: A wall 1 cm thick across the arena
THIN_WALL = small_world(
    "thin", (8.0, 6.0), Pose(1.0, 3.0, 0.0), (7.0, 3.0), Obstacle("box", (2.0, 3.0), (0.01, 6.0))
)


def test_the_lag_integrates_to_its_value() -> None:
    """The closed form of the lag's integral equals a fine numerical integral of its value."""
    for x0, target, tau in ((0.0, 0.3, 0.028), (0.3, -0.1, 0.0044), (0.2, 0.2, 0.01)):
        t = np.linspace(0.1, 0.4, 30001)
        numeric = np.trapezoid([lag_value(x0, target, tau, float(s)) for s in t], t)
        assert lag_integral(x0, target, tau, 0.1, 0.4) == pytest.approx(numeric, rel=1e-7, abs=1e-12)
    assert lag_integral(1.0, 0.3, 0.0, 0.0, 0.5) == pytest.approx(0.15)  # no lag: the target at once
    assert lag_value(1.0, 0.3, 0.0, 0.0) == 0.3


def test_arcs_are_exact_for_any_number_of_steps() -> None:
    """A constant speed and turn rate drive the same circle point whether the period is one arc or
    many: the arcs are exact, not an Euler approximation."""
    v, w, period = 0.3, math.pi / 9, 0.5
    one = arcs(1.0, 2.0, 0.5, *increments(v, w, v, w, 0.0, 0.0, period, 1))[-1]
    many = arcs(1.0, 2.0, 0.5, *increments(v, w, v, w, 0.0, 0.0, period, 17))[-1]
    r, dth = v / w, w * period  # the circle's radius and the heading change
    cx, cy = 1.0 - r * math.sin(0.5), 2.0 + r * math.cos(0.5)  # its centre, left of the heading
    exact = (cx + r * math.sin(0.5 + dth), cy - r * math.cos(0.5 + dth), 0.5 + dth)
    assert one == pytest.approx(exact, abs=1e-12)
    assert many == pytest.approx(exact, abs=1e-12)
    straight = arcs(0.0, 0.0, 0.0, [0.1, 0.1], [0.0, 0.0])
    assert straight[-1] == pytest.approx((0.2, 0.0, 0.0))
    assert steps_for(0.2, 0.02) == 10 and steps_for(0.0, 0.02) == 1 and steps_for(0.201, 0.02) == 11


def test_a_thin_wall_stops_the_robot_at_its_top_speed() -> None:
    """A wall 1 cm thick, met at the robot's top speed (25 cm a period): the robot is stopped at it,
    its front bumper pressed, and never passes; nothing of it is inside the wall at a reading."""
    with SimRobot(THIN_WALL, config=KINEMATIC) as robot:
        robot.reset(THIN_WALL.home)
        front = robot.spec.bumper_names.index("bumper_front")
        pressed_at = None
        for k in range(12):
            reading = robot.step(Command(robot.spec.max_speed_mps, 0.0))
            assert robot.true_pose().x <= 1.995 - 0.31 + 0.003  # the bumpers stay before the wall
            if reading.bumpers[front] and pressed_at is None:
                pressed_at = k
        assert pressed_at is not None and robot.touching
        assert robot.true_pose().x == pytest.approx(1.995 - 0.31, abs=0.003)
        assert robot.true_pose().theta == pytest.approx(0.0, abs=1e-12)


def test_a_wall_met_at_an_angle_is_slid_along_and_never_entered(open_world: World) -> None:
    """Driving into the north wall at 30 degrees, the robot slides along it (its base has no
    friction, as in the dynamic mode), its left bumpers pressed, its body never inside the wall."""
    with SimRobot(open_world, config=KINEMATIC) as robot:
        robot.reset(Pose(2.0, 7.0, math.radians(30)))
        xs = []
        hit = set()
        for _ in range(10):
            reading = robot.step(Command(0.3, 0.0))
            hit |= {n for n, b in zip(robot.spec.bumper_names, reading.bumpers, strict=True) if b}
            xs.append(robot.true_pose().x)
            assert min(cp[8] for cp in robot.motion.touches()) >= -1e-6 if robot.touching else True
        assert {"bumper_left_corner"} <= hit
        assert xs[-1] - xs[-4] == pytest.approx(3 * 0.5 * 0.3 * math.cos(math.radians(30)), rel=0.1)


def test_pressed_against_a_wall_the_wheels_spin(open_world: World) -> None:
    """A robot held by a wall does not move, but its encoders count what its wheels turn, as the
    dynamic mode's wheels spin on the floor."""
    with SimRobot(open_world, config=KINEMATIC) as robot:
        robot.reset(Pose(0.4, 4.0, math.pi))  # 9 cm from the west wall, facing it
        for _ in range(3):
            before = robot.step(Command(0.3, 0.0))
        after = robot.step(Command(0.3, 0.0))
        assert robot.true_pose().x == pytest.approx(0.31, abs=1e-6)
        travel = (after.encoder_ticks - before.encoder_ticks) * robot.spec.meters_per_tick
        assert travel == pytest.approx([0.15, 0.15], rel=0.02)


def test_finer_contact_checks_change_little(paper_world: World) -> None:
    """The contacts come from checks at most ``collision_step_m`` of motion apart: a check every
    5 mm finds the same bumper presses in the same periods as every 2 cm, within a centimetre."""

    def drive(step: float) -> list[tuple[int, bytes, Pose]]:
        config = dataclasses.replace(KINEMATIC, collision_step_m=step)
        with SimRobot(paper_world, config=config) as robot:
            robot.reset(Pose(3.4, 4.0, 0.0))  # 1.1 m before the box, facing it
            out = []
            for k in range(12):
                reading = robot.step(Command(0.3, 0.2 * math.sin(k / 3)))
                out.append((k, reading.bumpers.tobytes(), robot.true_pose()))
            return out

    coarse, fine = drive(0.02), drive(0.005)
    assert [c[1] for c in coarse] == [f[1] for f in fine]
    assert any(np.frombuffer(c[1], dtype=bool).any() for c in coarse)
    for c, f in zip(coarse, fine, strict=True):
        assert math.hypot(c[2].x - f[2].x, c[2].y - f[2].y) < 0.01


@pytest.mark.parametrize("turn", [0.0, math.pi / 9, -0.2])
def test_the_kinematic_mode_drives_as_the_dynamic_mode(open_world: World, turn: float) -> None:
    """From rest, ten periods of a command: the kinematic mode's pose, encoder ticks and gyro are
    the dynamic mode's within what the wheel model leaves (a centimetre, a hundredth of a radian,
    0.2 % of the wheels' turns, what they slip, and a tick)."""
    start = Pose(3.0, 3.0, 0.0)
    out = {}
    for mode in PhysicsMode:
        with SimRobot(open_world, config=SimConfig(mode=mode)) as robot:
            first = robot.reset(start)
            for _ in range(10):
                reading = robot.step(Command(0.3, turn))
            out[mode] = (robot.true_pose(), reading.encoder_ticks - first.encoder_ticks, reading.gyro_z)
    (dyn, dyn_ticks, dyn_gyro), (kin, kin_ticks, kin_gyro) = (
        out[PhysicsMode.DYNAMIC],
        out[PhysicsMode.KINEMATIC],
    )
    assert math.hypot(dyn.x - kin.x, dyn.y - kin.y) < 0.01
    assert abs(dyn.theta - kin.theta) < 0.01
    assert np.all(np.abs(dyn_ticks - kin_ticks) <= 0.002 * np.abs(dyn_ticks) + 1)
    assert kin_gyro == pytest.approx(dyn_gyro, abs=0.002)


def test_the_mode_is_a_setting_recorded_with_its_own_figures() -> None:
    """A kinematic configuration records its mode and its wheel model, not the solver's figures,
    and reads back as itself; an unknown mode or a figure out of range is one clear error."""
    kinematic = KINEMATIC.physics()
    assert kinematic["mode"] == "kinematic" and "physics_hz" not in kinematic and "speed_lag_s" in kinematic
    assert SimConfig(**kinematic) == KINEMATIC
    dynamic = SimConfig().physics()
    assert dynamic["mode"] == "dynamic" and "speed_lag_s" not in dynamic
    assert SimConfig(**dynamic) == SimConfig()
    assert SimConfig(**{k: v for k, v in dynamic.items() if k != "mode"}) == SimConfig()  # recorded before
    with pytest.raises(ValueError, match=r"SimConfig.mode: expected one of dynamic, kinematic, got 'stage'"):
        SimConfig(mode="stage")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="SimConfig.speed_lag_s"):
        SimConfig(speed_lag_s=-0.1)
    with pytest.raises(ValueError, match="SimConfig.collision_step_m"):
        SimConfig(collision_step_m=0.0)
    with pytest.raises(ValueError, match=r"SimConfig.physics_hz: expected a finite number > 0 and <= 1000"):
        SimConfig(physics_hz=1e9)
    assert KINEMATIC.describe() == "kinematic" and SimConfig().describe() == "120 Hz / 20 iterations"


# -- the command line -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (
            ["--physics", "kinematic", "--physics-hz", "240"],
            "error: --physics-hz: the kinematic mode takes no",
        ),
        (
            ["--physics", "kinematic", "--solver-iterations", "50"],
            "error: --solver-iterations: the kinematic mode",
        ),
        (
            ["--physics-hz", "1e9"],
            "error: --physics-hz: expected a finite number > 0 and <= 1000 [Hz], got 1000000000.0",
        ),
        (["--solver-iterations", "100000"], "error: --solver-iterations: expected an integer from 1 to 1000"),
    ],
)
def test_physics_that_cannot_be_is_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], message: str
) -> None:
    from trc.cli import main

    out = tmp_path / "run"
    assert main(["train", "--trials", "1", "--out", str(out), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1, err
    assert not out.exists()


def test_an_unknown_mode_is_refused_by_its_choices_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from trc.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(["sense", "--physics", "stage"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err == (
        "trc sense: error: argument --physics: expected one of dynamic, kinematic, got 'stage' "
        "(usage: trc sense --help)\n"
    )


def test_a_kinematic_run_records_its_mode_and_resumes_only_in_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """``trc train --physics kinematic --sonar specular`` records the simulation; resumed under the
    dynamic mode it is refused with one line naming the mode, its files as they were; resumed
    without a word of the physics it goes on in its own, as with ``--physics kinematic``; ``trc
    evaluate`` drives it in its own simulation, every figure of it."""
    import json

    import trc.cli.backends
    from trc.cli import main

    made: list[SimConfig] = []
    factory = trc.cli.backends.sim_factory
    monkeypatch.setattr(trc.cli.backends, "sim_factory", lambda sim, *a, **k: made.append(sim) or factory(sim, *a, **k))
    out = tmp_path / "run"
    base = ["train", "--trials", "2", "--out", str(out), "--no-figures", "--json"]
    assert main([*base, "--physics", "kinematic", "--sonar", "specular"]) == 0
    meta = json.loads((out / "learner.json").read_text())
    assert meta["sim"]["mode"] == "kinematic" and meta["sim"]["sonar"]["mode"] == "specular"
    recorded = made[-1]
    files = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main([*base[:2], "3", *base[3:], "--resume", "--physics", "dynamic"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "learner.json: sim:" in err and "mode: 'kinematic'" in err, err
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()} == files
    assert main([*base[:2], "3", *base[3:], "--resume"]) == 0
    assert json.loads(capsys.readouterr().out)["trials"] == 3 and made[-1] == recorded
    assert main([*base[:2], "4", *base[3:], "--resume", "--physics", "kinematic"]) == 0
    assert json.loads(capsys.readouterr().out)["trials"] == 4 and made[-1] == recorded
    # the model's fields on resuming: the run's own accepted, without --sonar; others refused
    own = '{"critical_angle_deg": 5.0}'
    assert main([*base[:2], "5", *base[3:], "--resume", "--sonar-model", own]) == 0
    assert json.loads(capsys.readouterr().out)["trials"] == 5 and made[-1] == recorded
    assert main([*base[:2], "6", *base[3:], "--resume", "--sonar-model", '{"bounce": false}']) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "learner.json: sim:" in err and "bounce" in err, err
    made.clear()
    assert main(["evaluate", str(out), "--json"]) == 0
    assert made and all(sim == recorded for sim in made)
    evaluated = json.loads(capsys.readouterr().out)[0]
    assert evaluated["outcome"] in {"goal", "collision", "virtual_collision", "step_limit"}


def test_the_flags_of_a_simulation_name_its_mode_rate_and_sonar() -> None:
    from hal.simconfig import SonarMode, SonarModel
    from trc.experiment.run.robots import sim_flags

    kinematic = SimConfig(mode=PhysicsMode.KINEMATIC)
    specular = dataclasses.replace(kinematic, sonar=SonarModel(mode=SonarMode.SPECULAR))
    assert sim_flags(kinematic, SimConfig()) == ["--physics", "kinematic"]
    assert sim_flags(specular, SimConfig()) == ["--physics", "kinematic", "--sonar", "specular"]
    assert sim_flags(specular, kinematic) == ["--sonar", "specular"]
    assert sim_flags(SimConfig(), SimConfig()) == []
    # an ideal sonar's other fields shape nothing: no --sonar-model, which would be refused
    odd_ideal = SimConfig(sonar=SonarModel(critical_angle_deg=10.0))
    assert "--sonar-model" not in sim_flags(odd_ideal) and sim_flags(odd_ideal, SimConfig()) == []
    odd_specular = SonarModel(mode=SonarMode.SPECULAR, critical_angle_deg=10.0)
    assert sim_flags(SimConfig(), SimConfig(sonar=odd_specular)) == ["--physics", "dynamic", "--sonar", "ideal"]
    assert sim_flags(SimConfig()) == [
        "--physics", "dynamic", "--physics-hz", "120", "--solver-iterations", "20", "--sonar", "ideal"
    ]


@pytest.mark.parametrize(
    ("argv", "mode"),
    [
        (["benchmark", "--worlds", "suite"], PhysicsMode.KINEMATIC),
        (["compare", "--world", "paper"], PhysicsMode.KINEMATIC),
        (["train"], PhysicsMode.DYNAMIC),
        (["reproduce"], PhysicsMode.DYNAMIC),
        (["sense"], PhysicsMode.DYNAMIC),
        (["benchmark", "--worlds", "suite", "--physics", "dynamic"], PhysicsMode.DYNAMIC),
    ],
)
def test_the_sweeps_over_many_worlds_default_to_the_kinematic_mode(argv: list[str], mode: PhysicsMode) -> None:
    from trc.cli import build_parser
    from trc.cli.backends import sim_of

    assert sim_of(build_parser().parse_args(argv)).mode is mode
