"""What defines a training run besides the world and the robot (``TrainConfig``), and the seeds of
its trials' sensor errors."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hal import NoiseLevel, SimConfig
from hal.noise import check_seed
from trc.method.bias import DEFAULT_BIAS, BiasConfig
from trc.method.learner.config import LearnerConfig
from trc.method.trainer import DEFAULT_TRAINER, TrainerConfig


@dataclass(frozen=True)
class TrainConfig:
    """Everything that defines a training run besides the world and the robot."""

    trials: int = 50
    seed: int = 0
    no_bias: bool = False  # replace the bias component by a zero prototype
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    trainer: TrainerConfig = DEFAULT_TRAINER
    bias: BiasConfig = DEFAULT_BIAS
    max_aborted: int = 3  # aborted trials in a row after which the run stops (the controller is gone)
    noise: NoiseLevel = NoiseLevel.NONE  # the simulated robot's sensor errors (the robot factory's)
    noise_seed: int | None = None  # seed of the sensor errors; None: ``seed``
    # the simulation's physics (the robot factory's; over CAN, what the controller was started with)
    sim: SimConfig = field(default_factory=SimConfig)

    def settings(self) -> dict[str, Any]:
        """What shapes the run's trials besides its length and its seed, as plain data (for the
        records of a sweep: ``trc.experiment.sweep.records``)."""
        return {
            "no_bias": self.no_bias,
            "learner": dataclasses.asdict(self.learner),
            "trainer": dataclasses.asdict(self.trainer),
            "bias": dataclasses.asdict(self.bias),
            "noise": self.noise.value,
            "noise_seed": self.noise_seed,
            "sim": self.sim.physics(),
        }

    @property
    def sensor_seed(self) -> int:
        """The seed the trials' sensor-noise seeds come from."""
        return self.seed if self.noise_seed is None else self.noise_seed

    def __post_init__(self) -> None:
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise ValueError(f"TrainConfig.trials: expected an integer >= 1, got {self.trials!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"TrainConfig.seed: expected an integer >= 0, got {self.seed!r}")
        check_seed(self.noise_seed, "TrainConfig.noise_seed")
        if self.max_aborted < 1:
            raise ValueError(f"TrainConfig.max_aborted: expected >= 1, got {self.max_aborted!r}")


def trial_seed(seed: int, trial: int) -> int:
    """Seed of the simulator's noise in trial ``trial`` (from 1) of a run with noise seed ``seed``."""
    return int(np.random.SeedSequence([seed, trial]).generate_state(1)[0])


def evaluation_seed(seed: int, start: int) -> int:
    """Seed of the simulator's noise in the evaluation runs from start ``start`` (0: home)."""
    return int(np.random.SeedSequence([seed, 0, start]).generate_state(1)[0])
