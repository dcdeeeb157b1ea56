"""Training runs: the paper's experiment (section 4) as a function the CLI and the tests call.

``train`` runs trials of the learner on a robot from the world's home, writing after every
trial, atomically: ``trials.csv``, ``trajectories.npz`` and the checkpoint (``learner.npz`` +
``learner.json``). A run resumed from its directory continues exactly as the uninterrupted run
would: the learner's state and its exploration generator's state are in the checkpoint, each
trial's simulated sensor noise is seeded from (noise seed, trial), and the simulator rebuilds
its scene on every reset. The noise setting (``TrainConfig.noise``, ``noise_seed``) is in the
checkpoint's metadata, and a run is not resumed with another.

A trial the hardware aborts (``HardwareTimeout``) is recorded as ``aborted`` and teaches the
learner nothing; after ``TrainConfig.max_aborted`` of them in a row the controller is taken to
be gone and the run stops with ``ControllerLost``, everything up to there written. Where the
robot has no truth (over CAN), ``path_length_m`` and ``final_error_m`` are written empty.
"""

from __future__ import annotations

import dataclasses
import io
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from hal import HardwareTimeout, NoiseLevel, Pose, Robot, World
from trc.experiment import checkpoint
from trc.experiment.atomic import atomic_path, write_text
from trc.method.agent import Agent, BiasController, Observation, Trial
from trc.method.bias import DEFAULT_BIAS, BiasConfig, bias_turn_rate
from trc.method.learner import Learner, LearnerConfig
from trc.method.trainer import DEFAULT_TRAINER, Outcome, TrainerConfig, f1_obstacles, f2_goal
from trc.worlds.planning import path_efficiency, shortest_path

CSV_HEADER = "trial,outcome,steps,total_reinforcement,neurons,bias_calls,path_length_m,final_error_m"
CSV, TRAJECTORIES = "trials.csv", "trajectories.npz"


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

    @property
    def sensor_seed(self) -> int:
        """The seed the trials' sensor-noise seeds come from."""
        return self.seed if self.noise_seed is None else self.noise_seed

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ValueError(f"TrainConfig.trials: expected >= 1, got {self.trials!r}")
        if self.max_aborted < 1:
            raise ValueError(f"TrainConfig.max_aborted: expected >= 1, got {self.max_aborted!r}")


class ControllerLost(HardwareTimeout):
    """Trial after trial aborted: the robot's controller does not answer any more."""


@dataclass
class TrialRow:
    """One line of ``trials.csv``."""

    trial: int
    outcome: str
    steps: int
    total_reinforcement: float
    neurons: int
    bias_calls: int
    path_length_m: float | None  # along the true path [m]; empty in the CSV without the truth
    final_error_m: float | None  # estimated against true final position [m]; likewise

    def csv(self) -> str:
        return (
            f"{self.trial},{self.outcome},{self.steps},{self.total_reinforcement:.6f},{self.neurons},"
            f"{self.bias_calls},{_optional(self.path_length_m)},{_optional(self.final_error_m)}"
        )

    @classmethod
    def parse(cls, line: str) -> TrialRow:
        f = line.split(",")
        if len(f) != 8:
            raise ValueError(f"expected 8 fields, got {len(f)} in {line!r}")
        return cls(
            int(f[0]),
            f[1],
            int(f[2]),
            float(f[3]),
            int(f[4]),
            int(f[5]),
            _parse_optional(f[6]),
            _parse_optional(f[7]),
        )


def _optional(value: float | None) -> str:
    return "" if value is None else f"{value:.4f}"


def _parse_optional(field: str) -> float | None:
    return None if field == "" else float(field)


def read_rows(path: Path) -> list[TrialRow]:
    """The rows of a ``trials.csv``."""
    lines = path.read_text().splitlines()
    if not lines or lines[0] != CSV_HEADER:
        raise ValueError(f"{path}: header: expected {CSV_HEADER!r}, got {lines[0] if lines else ''!r}")
    try:
        return [TrialRow.parse(line) for line in lines[1:] if line]
    except (IndexError, ValueError) as exc:
        raise ValueError(f"{path}: damaged row: {exc}") from None


def trial_seed(seed: int, trial: int) -> int:
    """Seed of the simulator's noise in trial ``trial`` (from 1) of a run with noise seed ``seed``."""
    return int(np.random.SeedSequence([seed, trial]).generate_state(1)[0])


def evaluation_seed(seed: int, start: int) -> int:
    """Seed of the simulator's noise in the evaluation runs from start ``start`` (0: home)."""
    return int(np.random.SeedSequence([seed, 0, start]).generate_state(1)[0])


def make_learner(world: World, cfg: TrainConfig) -> Learner:
    """A fresh learner for ``world``, seeded from ``cfg.seed``."""
    trainer, bias_cfg = cfg.trainer, cfg.bias

    def bias(obs: Observation) -> float:
        return float(bias_turn_rate(obs.depths, obs.theta, bias_cfg))

    def terms(obs: Observation) -> float:
        return f1_obstacles(obs.depths, obs.bumped, trainer) + f2_goal(obs.theta, trainer)

    return Learner(
        cfg.learner,
        world.arena,
        None if cfg.no_bias else bias,
        terms,
        np.random.default_rng(cfg.seed),
    )


def _meta(world: World, cfg: TrainConfig, rows: int) -> dict[str, Any]:
    return {
        "world": world.path,
        "world_name": world.name,
        "seed": cfg.seed,
        "no_bias": cfg.no_bias,
        "noise": cfg.noise.value,
        "noise_seed": cfg.sensor_seed,
        "trials_recorded": rows,
        "trainer": dataclasses.asdict(cfg.trainer),
        "bias": dataclasses.asdict(cfg.bias),
    }


def _write_trajectories(path: Path, paths: dict[str, np.ndarray]) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **paths)  # type: ignore[arg-type]
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())


def _load_trajectories(path: Path) -> dict[str, np.ndarray]:
    if not path.exists():
        return {}
    with np.load(path) as data:
        return {k: np.array(data[k]) for k in data.files}


@dataclass
class TrainResult:
    rows: list[TrialRow]
    learner: Learner
    out: Path


def train(
    world: World,
    out: str | Path,
    cfg: TrainConfig,
    robot_factory: Callable[[World], Robot],
    resume: bool = False,
    progress: TextIO | None = None,
) -> TrainResult:
    """Train for ``cfg.trials`` trials in all (with ``resume``, the ones still missing)."""
    out = Path(out)
    learner = make_learner(world, cfg)
    rows: list[TrialRow] = []
    paths: dict[str, np.ndarray] = {}
    if resume and (out / checkpoint.META).exists():
        meta = checkpoint.restore(out, learner)
        meta.setdefault("noise", NoiseLevel.NONE.value)  # runs recorded before the noise option
        meta.setdefault("noise_seed", meta.get("seed"))
        checks = (
            ("seed", cfg.seed),
            ("no_bias", cfg.no_bias),
            ("world_name", world.name),
            ("learner", dataclasses.asdict(cfg.learner)),
            ("noise", cfg.noise.value),
            ("noise_seed", cfg.sensor_seed),
        )
        for key, want in checks:
            if meta.get(key) != want:
                raise ValueError(
                    f"{out / checkpoint.META}: {key}: the run has {meta.get(key)!r}, resumed with {want!r}"
                )
        rows = read_rows(out / CSV)[: int(meta["trials_recorded"])]
        paths = _load_trajectories(out / TRAJECTORIES)
    elif not resume and (out / CSV).exists():
        raise ValueError(f"{out}: holds a run already; pass --resume to continue it or choose another --out")
    with robot_factory(world) as robot:
        agent = Agent(robot, world, trainer=cfg.trainer)
        aborted: list[Trial] = []  # the aborted trials in a row up to the last one
        for n in range(len(rows) + 1, cfg.trials + 1):
            before = learner.snapshot()
            trial = agent.run_trial(learner, seed=trial_seed(cfg.sensor_seed, n))
            if trial.outcome is Outcome.ABORTED:  # the hardware stopped answering: learn nothing
                learner.restore(before)
                trial.neurons = learner.net.size
                aborted.append(trial)
            else:
                aborted.clear()
            rows.append(
                TrialRow(
                    n,
                    trial.outcome.value,
                    trial.steps,
                    trial.total_reinforcement,
                    trial.neurons,
                    trial.bias_calls,
                    trial.path_length_m,
                    trial.final_error_m,
                )
            )
            if trial.true_path is not None:
                paths[f"true_{n:04d}"] = trial.true_path
            paths[f"estimated_{n:04d}"] = trial.estimated_path
            write_text(out / CSV, "\n".join([CSV_HEADER, *(r.csv() for r in rows)]) + "\n")
            _write_trajectories(out / TRAJECTORIES, paths)
            checkpoint.save(out, learner, _meta(world, cfg, len(rows)))
            if progress is not None:
                _progress(progress, rows[-1], cfg.trials)
            if len(aborted) >= cfg.max_aborted:
                if progress is not None:
                    progress.write("\n")
                raise ControllerLost(
                    f"the controller is lost: trials {n - len(aborted) + 1}-{n} aborted in a row "
                    f"(last: {trial.aborted_by or 'no reason given'}); {out} holds trials 1-{n} and the "
                    f"checkpoint: start the controller again and resume the run (--resume)"
                )
    if progress is not None:
        progress.write("\n")
    return TrainResult(rows, learner, out)


def _progress(stream: TextIO, row: TrialRow, total: int) -> None:
    width = 30
    done = round(width * row.trial / total)
    stream.write(
        f"\r[{'#' * done}{'.' * (width - done)}] trial {row.trial}/{total}  {row.outcome:<17} "
        f"R = {row.total_reinforcement:8.2f}  neurons {row.neurons:4d}"
    )
    stream.flush()


# -- evaluation -------------------------------------------------------------------------------------
def greedy_trial(agent: Agent, learner: Learner, start: Pose, seed: int | None = None) -> Trial:
    """A deterministic run (sigma = 0, no learning) of ``learner`` from ``start`` (``seed``: the
    robot's noise)."""
    learner.greedy = True
    try:
        return agent.run_trial(learner, start, seed=seed)
    finally:
        learner.greedy = False


def bias_trial(agent: Agent, start: Pose, cfg: BiasConfig = DEFAULT_BIAS, seed: int | None = None) -> Trial:
    """A run of the bias component alone from ``start`` (``seed``: the robot's noise)."""
    return agent.run_trial(BiasController(cfg), start, seed=seed)


def starts_of(world: World) -> list[tuple[str, Pose]]:
    return [("home", world.home), *((f"start{i}", s) for i, s in enumerate(world.starts))]


def efficiency_of(trial: Trial, shortest_m: float) -> float | None:
    """Path efficiency (shortest / driven length) of a trial that reached the goal, else ``None``."""
    if trial.outcome is not Outcome.GOAL:
        return None
    return path_efficiency(shortest_m, trial.path_length_m)


def record(name: str, start: Pose, trial: Trial, world: World) -> dict[str, Any]:
    """A run's figures for reports, with the shortest path from its start and its efficiency."""
    shortest = shortest_path(world, start).length_m
    efficiency = efficiency_of(trial, shortest)
    return {
        "start": name,
        "outcome": trial.outcome.value,
        "steps": trial.steps,
        "path_length_m": None if trial.path_length_m is None else round(trial.path_length_m, 4),
        "total_reinforcement": round(trial.total_reinforcement, 4),
        "shortest_path_m": round(shortest, 4) if math.isfinite(shortest) else None,
        "path_efficiency": None if efficiency is None else round(efficiency, 4),
    }


@dataclass(frozen=True)
class Evaluation:
    """A greedy run of the learner and a run of the bias alone from one start."""

    start: str  # "home", "start0", ...
    pose: Pose
    greedy: Trial
    bias: Trial


def evaluate(
    world: World,
    learner: Learner,
    robot_factory: Callable[[World], Robot],
    noise_seed: int = 0,
    home_only: bool = False,
) -> list[Evaluation]:
    """Greedy runs of ``learner`` and runs of the bias alone, from home and every start.

    Both runs from one start meet the same sensor errors, seeded from (``noise_seed``, start).
    """
    starts = starts_of(world)[:1] if home_only else starts_of(world)
    with robot_factory(world) as robot:
        agent = Agent(robot, world)
        runs = []
        for k, (name, pose) in enumerate(starts):
            seed = evaluation_seed(noise_seed, k)
            greedy = greedy_trial(agent, learner, pose, seed)
            runs.append(Evaluation(name, pose, greedy, bias_trial(agent, pose, seed=seed)))
        return runs


def success(outcome: str) -> bool:
    return outcome == Outcome.GOAL.value


def default_progress() -> TextIO:
    return sys.stderr
