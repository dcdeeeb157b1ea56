"""Choosing the robot from the command line: the simulator, or a controller on a CAN bus.

``add_backend_arguments`` and ``robot_factory`` pick the backend; ``add_noise_arguments`` and
``noise_of`` give the simulated robot (and the in-process mock controller) its sensor errors, and
``add_sim_arguments`` and ``sim_of`` its physics (``trc.experiment.run.robots.sim_factory``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from hal import Backend, NoiseLevel, Robot, RobotSpec, SimConfig, World
from hal.simconfig import MAX_PHYSICS_HZ, MAX_SOLVER_ITERATIONS, PhysicsMode, SonarMode, SonarModel
from trc.cli.arguments import add_bias_argument, add_choice_argument, add_learner_argument
from trc.experiment.run.robots import RobotFactory, sim_factory
from trc.method.learner.presets import check_fields, json_object

__all__ = ["RobotFactory", "sim_factory"]


def add_backend_arguments(parser: argparse.ArgumentParser, *, from_run: bool = False) -> None:
    """``--backend`` and the bus's settings; the simulation's physics (``add_sim_arguments``)."""
    group = parser.add_argument_group("robot backend")
    add_choice_argument(
        group, "--backend", Backend, Backend.SIM, "sim (PyBullet, default) or can (a controller on a CAN bus)"
    )
    group.add_argument(
        "--interface",
        help="python-can interface, e.g. socketcan or virtual "
        "(default: python-can's configuration; virtual with --mock)",
    )
    group.add_argument("--channel", help="CAN channel, e.g. vcan0 (default: python-can's configuration)")
    group.add_argument("--bitrate", type=int, help="CAN bitrate [bit/s]")
    group.add_argument("--mock", action="store_true", help="start a mock controller in this process")
    group.add_argument(
        "--can-log",
        type=Path,
        metavar="FILE",
        help="record all CAN traffic (.asc, .blf, .log); an existing FILE is kept and the "
        "recording goes to FILE's name numbered, e.g. run.1.asc",
    )
    add_sim_arguments(parser, from_run=from_run)


def add_noise_arguments(
    parser: argparse.ArgumentParser, *, from_run: bool = False, seed_default: str = "the run's --seed"
) -> None:
    """``--noise none|realistic`` and ``--noise-seed S``.

    With ``from_run`` both default to ``None``, for the caller to take a run's own setting;
    ``seed_default`` says in the help what a missing ``--noise-seed`` means.
    """
    group = parser.add_argument_group("sensor noise of the simulated robot")
    add_choice_argument(
        group,
        "--noise",
        NoiseLevel,
        None if from_run else NoiseLevel.NONE,
        "none (default" + (": the run's" if from_run else "") + ") or realistic "
        "(hal.SensorNoise.realistic(): sonar, gyro noise and bias, wheel radii); for an external "
        "CAN controller, what it was started with (trc mock-controller --noise)",
    )
    group.add_argument(
        "--noise-seed",
        type=int,
        metavar="S",
        help=f"seed of the sensor errors; each trial's comes from (S, trial) (default: {seed_default})",
    )


def noise_of(args: argparse.Namespace) -> tuple[NoiseLevel, int | None]:
    """The sensor noise the arguments ask for, and its seed (``None``: the run's seed)."""
    from hal.noise import check_seed

    seed = check_seed(getattr(args, "noise_seed", None), "--noise-seed")
    return getattr(args, "noise", None) or NoiseLevel.NONE, seed


def add_sim_arguments(
    parser: argparse.ArgumentParser, *, from_run: bool = False, mode: PhysicsMode = PhysicsMode.DYNAMIC
) -> None:
    """``--physics dynamic|kinematic``, and the dynamic mode's ``--physics-hz HZ`` and
    ``--solver-iterations N``: the simulation's physics, ``mode`` by default (with ``from_run``,
    the run's own); ``--sonar`` and ``--sonar-model``: what its sonars hear."""
    default = SimConfig()
    run = "the run's; else " if from_run else ""
    group = parser.add_argument_group("physics of the simulated robot")
    add_choice_argument(
        group,
        "--physics",
        PhysicsMode,
        None,
        f"dynamic (PyBullet's physics) or kinematic (the pose from the commanded wheel speeds, "
        f"contacts by collision detection; docs/physics.md) (default {run}{mode})",
    )
    group.add_argument(
        "--physics-hz",
        type=float,
        metavar="HZ",
        default=None,
        help="the dynamic mode's physics steps per second, a whole number of them per 0.5 s control "
        f"period, at most {MAX_PHYSICS_HZ:g} (default {run}{default.physics_hz:g}, chosen by "
        "measurement: docs/physics.md)",
    )
    group.add_argument(
        "--solver-iterations",
        type=int,
        metavar="N",
        default=None,
        help=f"the dynamic mode's PyBullet solver iterations per physics step, at most "
        f"{MAX_SOLVER_ITERATIONS} (default {run}{default.solver_iterations})",
    )
    add_choice_argument(
        group,
        "--sonar",
        SonarMode,
        None,
        f"ideal (the nearest hit of each sonar's rays) or specular (smooth surfaces met at a glancing "
        f"angle send the pulse away: hal.simconfig.SonarModel) (default {run}ideal)",
    )
    group.add_argument(
        "--sonar-model",
        metavar="JSON",
        default=None,
        help="the sonar model's fields other than its mode changed from the defaults "
        "(hal.simconfig.SonarModel; docs/robot.md), e.g. '{\"critical_angle_deg\": 10, \"bounce\": false}'",
    )
    parser.set_defaults(physics_default=mode)


def sonar_model_of(base: SonarModel, mode: SonarMode | None, changes: str | None) -> SonarModel:
    """``base`` with its ``mode`` (``--sonar``) and the fields of the JSON object ``changes``
    (``--sonar-model``) where given; a one-line ``ValueError`` naming the flag otherwise."""
    model = base if mode is None else dataclasses.replace(base, mode=mode)
    if changes is None:
        return model
    fields = json_object(changes, "--sonar-model", "a JSON object of SonarModel fields")
    if "mode" in fields:
        raise ValueError("--sonar-model: mode: the sonar's mode is --sonar's")
    check_fields(SonarModel, fields, "--sonar-model")
    try:
        model = dataclasses.replace(model, **fields)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--sonar-model: {str(exc).removeprefix('SonarModel.')}") from None
    if model.ideal and fields:
        raise ValueError(
            "--sonar-model: the model's fields shape only the specular sonar: give --sonar specular"
        )
    return model


def sim_of(args: argparse.Namespace, run: SimConfig | None = None) -> SimConfig:
    """The simulation the arguments ask for; where they leave a figure out (``None``), ``run``'s
    (else the command's default mode with the figures of ``SimConfig``)."""
    base = run or SimConfig(mode=getattr(args, "physics_default", PhysicsMode.DYNAMIC))
    mode = getattr(args, "physics", None) or base.mode
    hz = getattr(args, "physics_hz", None)
    iterations = getattr(args, "solver_iterations", None)
    if mode is PhysicsMode.KINEMATIC and (hz is not None or iterations is not None):
        flag = "--physics-hz" if hz is not None else "--solver-iterations"
        raise ValueError(
            f"{flag}: the kinematic mode takes no physics steps (give it with --physics dynamic)"
        )
    sonar = sonar_model_of(base.sonar, getattr(args, "sonar", None), getattr(args, "sonar_model", None))
    try:
        sim = dataclasses.replace(
            base,
            sonar=sonar,
            mode=mode,
            physics_hz=base.physics_hz if hz is None else hz,
            solver_iterations=base.solver_iterations if iterations is None else iterations,
        )
        sim.substeps(RobotSpec.control_period_s)  # the spec's control period, as its field's default
        return sim
    except ValueError as exc:
        text = str(exc).replace("SimConfig.physics_hz", "--physics-hz")
        raise ValueError(text.replace("SimConfig.solver_iterations", "--solver-iterations")) from None


def robot_factory(args: argparse.Namespace, gui: bool = False, sim: SimConfig | None = None) -> RobotFactory:
    """A function making the robot the arguments ask for, in a given world: simulated with ``sim``
    (a run's own, ``sim_of``'s with it), else with what the arguments ask for."""
    noise, noise_seed = noise_of(args)
    sim = sim_of(args) if sim is None else sim
    if getattr(args, "backend", Backend.SIM) == Backend.SIM:
        return sim_factory(sim, noise, noise_seed, gui=gui)

    def make_can(world: World) -> Robot:
        from hal.canbus import CanRobot

        robot: CanRobot
        if args.mock:
            from hal.mock import mock_robot

            robot = mock_robot(
                world,
                args.interface or "virtual",
                args.channel or "vcan0",
                args.bitrate,
                robot_kwargs={"log": args.can_log},
                noise=noise.noise(),
                noise_seed=noise_seed,
                sim_config=sim,
            )
        else:
            robot = CanRobot(
                interface=args.interface, channel=args.channel, bitrate=args.bitrate, log=args.can_log
            )
        if robot.log_path is not None and robot.log_path != args.can_log:
            print(
                f"note: {args.can_log} exists; recording the CAN traffic in {robot.log_path}", file=sys.stderr
            )
        return robot

    return make_can


def add_run_arguments(
    parser: argparse.ArgumentParser,
    noise_seed_default: str = "the run's --seed",
    *,
    sim: bool = True,
    mode: PhysicsMode = PhysicsMode.DYNAMIC,
) -> None:
    """What a training run takes besides its length and seed: ``--no-bias``, ``--learner``, the
    sensor noise and (with ``sim``) the physics, ``mode`` by default."""
    parser.add_argument(
        "--no-bias", action="store_true", help="zero prototypes instead of the bias component"
    )
    add_bias_argument(parser)
    add_learner_argument(parser)
    add_noise_arguments(parser, seed_default=noise_seed_default)
    if sim:
        add_sim_arguments(parser, mode=mode)


def train_config_of(args: argparse.Namespace, run_sim: SimConfig | None = None, **fields: Any) -> Any:
    """The ``TrainConfig`` the arguments of ``add_run_arguments`` and ``--trials`` ask for, with
    ``fields`` besides (``seed``, ``max_aborted``); the physics where the arguments leave a figure
    out ``run_sim``'s (a resumed run's own), else the command's default."""
    from trc.experiment.run.config import TrainConfig
    from trc.method.learner.presets import learner_config
    from trc.method.map.biases import DEFAULT_BIAS_NAME, bias_config

    noise, noise_seed = noise_of(args)
    return TrainConfig(
        trials=args.trials,
        no_bias=args.no_bias,
        bias=bias_config(args.bias or DEFAULT_BIAS_NAME, map_changes=args.map),
        learner=learner_config(args.learner),
        noise=noise,
        noise_seed=noise_seed,
        sim=sim_of(args, run_sim),
        **fields,
    )
