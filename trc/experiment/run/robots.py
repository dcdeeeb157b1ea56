"""The simulated robot of an experiment: a run's physics and sensor errors, in one factory.

Training, evaluation, the reproduction table, the benchmark and the comparison make their robots
through ``sim_factory``, so that every part of a run drives the same simulation.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable

from hal import NoiseLevel, Robot, SimConfig, World
from hal.simconfig import SonarModel

RobotFactory = Callable[[World], Robot]


def sim_factory(
    sim: SimConfig | None = None,
    noise: NoiseLevel = NoiseLevel.NONE,
    seed: int | None = None,
    gui: bool = False,
) -> RobotFactory:
    """Simulated robots with the physics ``sim`` (default ``SimConfig()``) and the sensor errors
    ``noise``; in PyBullet's GUI, in real time, with ``gui``.

    ``seed`` seeds the errors until a reset is seeded (training seeds every trial's).
    """
    config = sim or SimConfig()
    if gui:
        config = dataclasses.replace(config, gui=True, realtime=True)

    def make_sim(world: World) -> Robot:
        from hal.sim import SimRobot

        return SimRobot(world, config=config, noise=noise.noise(), seed=seed)

    return make_sim


def sim_flags(sim: SimConfig, default: SimConfig | None = None) -> list[str]:
    """The command-line flags that select the physics ``sim`` where it is not ``default``'s (all of
    them with ``default`` ``None``): ``--physics`` and, for the dynamic mode, ``--physics-hz`` and
    ``--solver-iterations``; ``--sonar`` where the sonar's mode differs, ``--sonar-model`` where
    its other fields do."""
    if default is not None and sim.physics() == default.physics():
        return []
    flags = []
    if default is None or sim.mode != default.mode or not sim.kinematic:
        flags = ["--physics", str(sim.mode)]
    if not sim.kinematic:
        if default is None or sim.physics_hz != default.physics_hz:
            flags += ["--physics-hz", f"{sim.physics_hz:g}"]
        if default is None or sim.solver_iterations != default.solver_iterations:
            flags += ["--solver-iterations", str(sim.solver_iterations)]
    if default is None or sim.sonar.mode != default.sonar.mode:
        flags += ["--sonar", str(sim.sonar.mode)]
    if not sim.sonar.ideal:  # the model's other fields shape only the specular sonar
        fields = dataclasses.asdict(sim.sonar)
        # the receiving command changes only the mode of its own default's model
        standard = dataclasses.asdict(default.sonar if default is not None else SonarModel())
        changed = {k: v for k, v in fields.items() if k != "mode" and v != standard[k]}
        if changed:
            flags += ["--sonar-model", json.dumps(changed)]
    return flags
