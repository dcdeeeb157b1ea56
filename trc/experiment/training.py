"""Training runs: the paper's experiment (section 4) as a function the CLI and the tests call.

``train`` runs trials of the learner on a robot from the world's home, writing after every
trial, in this order: its row, appended to ``trials.csv`` and flushed to disk; its paths, in a
file of its own, ``trajectories/trial_NNNN.npz``; and the checkpoint (``learner.json`` and the
network it names, each replaced atomically). So the checkpoint never counts a trial the other two
lack, and what a trial writes does not grow with the trials run before it (a resumed run drops
the rows and paths of a trial written before a kill that the checkpoint lacks). The run's first
checkpoint (no trial yet) is written before its first trial, so a directory with trials but no
checkpoint has lost it and is refused. A run resumed from its
directory continues exactly as the uninterrupted run would: the learner's state and its
exploration generator's state are in the checkpoint, each trial's simulated sensor noise is
seeded from (noise seed, trial), and the simulator starts every trial from the scene a fresh
build gives. The noise setting (``TrainConfig.noise``, ``noise_seed``) and the simulation's
physics (``TrainConfig.sim``) are in the checkpoint's metadata, and a run is not resumed with
others. One process at a time writes into a run directory
(``trc.experiment.runlock``).

A trial the hardware aborts (``HardwareTimeout``) is recorded as ``aborted`` and teaches the
learner nothing; after ``TrainConfig.max_aborted`` of them in a row the controller is taken to
be gone and the run stops with ``ControllerLost``, everything up to there written (the aborted
trials at the end of a resumed run's ``trials.csv`` count toward them). Where the robot has no
truth (over CAN), ``path_length_m``, ``final_error_m`` and ``contacts`` are written empty.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import sys
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from hal import HardwareTimeout, NoiseLevel, Pose, Robot, SimConfig, World
from hal.noise import check_seed
from trc.experiment import checkpoint
from trc.experiment.atomic import remove_leftovers, write_bytes
from trc.experiment.progress import Progress
from trc.experiment.runlock import run_lock
from trc.method.agent import Agent, BiasController, Observation, Trial
from trc.method.bias import DEFAULT_BIAS, BiasConfig, bias_turn_rate
from trc.method.learner import Learner, LearnerConfig
from trc.method.trainer import DEFAULT_TRAINER, Outcome, TrainerConfig, f1_obstacles, f2_goal
from trc.worlds.planning import path_efficiency, shortest_path

CSV_HEADER = "trial,outcome,steps,total_reinforcement,neurons,bias_calls,path_length_m,final_error_m,contacts"
CSV, TRAJECTORIES = "trials.csv", "trajectories"  # the trials' table; the directory of their paths
LEGACY_TRAJECTORIES = "trajectories.npz"  # every trial's paths in one file, as earlier runs kept them
RUN_FILES = (CSV, TRAJECTORIES, LEGACY_TRAJECTORIES)  # written only once the run's first checkpoint exists
#: The simulation of runs recorded before their checkpoint named it (format 3 without "sim").
LEGACY_SIM = SimConfig(physics_hz=240.0, solver_iterations=50)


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
        records of a sweep: ``trc.experiment.records``)."""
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
    # control periods that ended with the robot touching something but no bumper pressed (the
    # simulator's truth; None, written empty, where the backend has none)
    contacts: int | None = None

    def csv(self) -> str:
        return (
            f"{self.trial},{self.outcome},{self.steps},{self.total_reinforcement:.6f},{self.neurons},"
            f"{self.bias_calls},{_optional(self.path_length_m)},{_optional(self.final_error_m)},"
            f"{'' if self.contacts is None else self.contacts}"
        )

    @classmethod
    def parse(cls, line: str) -> TrialRow:
        f = line.split(",")
        if len(f) != 9:
            raise ValueError(f"expected 9 fields, got {len(f)} in {line!r}")
        return cls(
            int(f[0]),
            f[1],
            int(f[2]),
            float(f[3]),
            int(f[4]),
            int(f[5]),
            _parse_optional(f[6]),
            _parse_optional(f[7]),
            int(f[8]) if f[8] else None,
        )


def _optional(value: float | None) -> str:
    return "" if value is None else f"{value:.4f}"


def _parse_optional(field: str) -> float | None:
    return None if field == "" else float(field)


def read_rows(path: Path) -> list[TrialRow]:
    """The rows of a ``trials.csv``."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: damaged: not UTF-8 text ({exc.reason} at offset {exc.start})") from None
    return parse_rows(text, path)


def parse_rows(text: str, path: Path) -> list[TrialRow]:
    """The rows of the text of the ``trials.csv`` at ``path`` (for messages)."""
    lines = text.splitlines()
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
        "world": str(Path(world.path).resolve()) if world.path else "",
        "world_name": world.name,
        "world_sha256": world.digest(),
        "seed": cfg.seed,
        "no_bias": cfg.no_bias,
        "trials_recorded": rows,
        "trainer": dataclasses.asdict(cfg.trainer),
        "bias": dataclasses.asdict(cfg.bias),
        "noise": cfg.noise.value,
        "noise_seed": cfg.sensor_seed,
        "sim": cfg.sim.physics(),
    }


@dataclass(frozen=True)
class RunInfo:
    """What a checkpoint's metadata says of its run, checked field by field."""

    world: str  # the world file's absolute path
    world_name: str
    world_sha256: str  # ``World.digest()`` of the run's world (``World.matches_digest`` checks it)
    seed: int
    no_bias: bool
    trials_recorded: int  # rows of trials.csv the checkpoint covers
    trials_done: int  # trials the learner learned from (the aborted ones not)
    trainer: TrainerConfig
    bias: BiasConfig
    noise: NoiseLevel
    noise_seed: int
    sim: SimConfig = LEGACY_SIM  # the physics of the simulated robot (``LEGACY_SIM`` where unrecorded)

    @classmethod
    def from_meta(cls, meta: dict[str, Any], where: str | Path) -> RunInfo:
        """From ``checkpoint.read_meta``'s dict; a ``CheckpointError`` naming the field otherwise."""
        req = checkpoint.require
        trainer_fields, bias_fields = req(meta, "trainer", "dict", where), req(meta, "bias", "dict", where)
        try:
            trainer = TrainerConfig(**trainer_fields)
        except (TypeError, ValueError) as exc:
            raise checkpoint.CheckpointError(f"{where}: trainer: {exc}") from None
        try:
            bias = BiasConfig(**bias_fields)
        except (TypeError, ValueError) as exc:
            raise checkpoint.CheckpointError(f"{where}: bias: {exc}") from None
        try:
            noise = NoiseLevel(req(meta, "noise", "str", where))
        except ValueError:
            raise checkpoint.CheckpointError(
                f"{where}: noise: expected one of {', '.join(NoiseLevel)}, got {meta['noise']!r}"
            ) from None
        sim = LEGACY_SIM
        if "sim" in meta:
            try:
                sim = SimConfig(**req(meta, "sim", "dict", where))
            except (TypeError, ValueError) as exc:
                raise checkpoint.CheckpointError(f"{where}: sim: {exc}") from None
        info = cls(
            world=req(meta, "world", "str", where),
            world_name=req(meta, "world_name", "str", where),
            world_sha256=req(meta, "world_sha256", "str", where),
            seed=req(meta, "seed", "int", where),
            no_bias=req(meta, "no_bias", "bool", where),
            trials_recorded=req(meta, "trials_recorded", "int", where),
            trials_done=req(meta, "trials_done", "int", where),
            trainer=trainer,
            bias=bias,
            noise=noise,
            noise_seed=req(meta, "noise_seed", "int", where),
            sim=sim,
        )
        if info.trials_done > info.trials_recorded:
            raise checkpoint.CheckpointError(
                f"{where}: trials_done: expected at most trials_recorded ({info.trials_recorded}), "
                f"got {info.trials_done}"
            )
        return info

    def train_config(self, trials: int = 1, learner: LearnerConfig | None = None) -> TrainConfig:
        """A ``TrainConfig`` with the run's seed, bias setting, trainer and bias."""
        return TrainConfig(
            trials=max(trials, 1),
            seed=self.seed,
            no_bias=self.no_bias,
            learner=learner or LearnerConfig(),
            trainer=self.trainer,
            bias=self.bias,
            noise=self.noise,
            noise_seed=self.noise_seed,
            sim=self.sim,
        )


def _plain(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples as lists), for comparisons with metadata."""
    return json.loads(json.dumps(value))


def _differences(have: dict[str, Any], want: dict[str, Any]) -> str:
    keys = sorted(set(have) | set(want))
    changed = [k for k in keys if have.get(k) != want.get(k)]
    a = ", ".join(f"{k}: {have.get(k)!r}" for k in changed)
    b = ", ".join(f"{k}: {want.get(k)!r}" for k in changed)
    return f"the run has {{{a}}}, resumed with {{{b}}}"


def check_same_run(
    meta_path: Path, meta: dict[str, Any], run: RunInfo, world: World, cfg: TrainConfig
) -> None:
    """Refuse to resume a run in another world or with other settings (one line each)."""
    for key, have, want in (
        ("seed", run.seed, cfg.seed),
        ("no_bias", run.no_bias, cfg.no_bias),
        ("noise", run.noise.value, cfg.noise.value),
        ("noise_seed", run.noise_seed, cfg.sensor_seed),
    ):
        if have != want:
            raise ValueError(f"{meta_path}: {key}: the run has {have!r}, resumed with {want!r}")
    if not world.matches_digest(run.world_sha256):
        what = (
            f"the run is in {run.world_name!r} ({run.world}), resumed in {world.name!r} ({world.path})"
            if run.world_name != world.name
            else f"{world.path} is not the run's world {run.world}: its task differs (an edited "
            "arena, home, goal, obstacle or start, or another file with the same name)"
        )
        raise ValueError(f"{meta_path}: world: {what}")
    for key, have_dict, want_dict in (
        ("learner", meta.get("learner"), dataclasses.asdict(cfg.learner)),
        ("trainer", dataclasses.asdict(run.trainer), dataclasses.asdict(cfg.trainer)),
        ("bias", dataclasses.asdict(run.bias), dataclasses.asdict(cfg.bias)),
        ("sim", run.sim.physics(), cfg.sim.physics()),
    ):
        have, want = _plain(have_dict), _plain(want_dict)
        if have != want:
            raise ValueError(f"{meta_path}: {key}: {_differences(have, want)}")


def trajectory_path(out: str | Path, trial: int) -> Path:
    """The file of trial ``trial``'s paths in run directory ``out``."""
    return Path(out) / TRAJECTORIES / f"trial_{trial:04d}.npz"


def write_trajectory(out: Path, trial: int, estimated: np.ndarray, true: np.ndarray | None) -> None:
    """Trial ``trial``'s paths, ``estimated`` and (where the robot has a truth) ``true``, each
    ``(steps + 1, 3)`` x [m], y [m], theta [rad], in a file of their own, written once."""
    arrays = {"estimated": estimated} if true is None else {"estimated": estimated, "true": true}
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    write_bytes(trajectory_path(out, trial), buf.getvalue())


def load_trajectories(out: str | Path, trials: int) -> dict[str, np.ndarray]:
    """The paths of trials 1..``trials`` of the run in ``out``: ``estimated_0001``, ``true_0001``
    (where the robot had a truth), ..."""
    paths: dict[str, np.ndarray] = {}
    for n in range(1, trials + 1):
        path = trajectory_path(out, n)
        if not path.exists():
            raise ValueError(f"{path}: missing, though the checkpoint counts {trials} trials")
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path}: damaged: not a zip archive (.npz)")
        try:
            with np.load(path) as data:
                if "estimated" not in data.files:
                    raise ValueError(f"{path}: estimated: missing")
                paths[f"estimated_{n:04d}"] = np.array(data["estimated"])
                if "true" in data.files:
                    paths[f"true_{n:04d}"] = np.array(data["true"])
        except ValueError as exc:
            if str(exc).startswith(str(path)):
                raise
            raise ValueError(f"{path}: damaged: {exc}") from None
        except Exception as exc:  # numpy and zipfile raise many kinds on a damaged archive
            raise ValueError(f"{path}: damaged: {type(exc).__name__}: {exc}") from None
    return paths


def _split_legacy_trajectories(out: Path) -> None:
    """A run of an earlier trc kept every trial's paths in one ``trajectories.npz``, rewritten
    after every trial: give each trial its file."""
    legacy = out / LEGACY_TRAJECTORIES
    if not legacy.exists() or (out / TRAJECTORIES).exists():
        return
    try:
        with np.load(legacy) as data:
            arrays = {k: np.array(data[k]) for k in data.files}
    except Exception as exc:  # numpy and zipfile raise many kinds on a damaged archive
        raise ValueError(f"{legacy}: damaged: {type(exc).__name__}: {exc}") from None
    for key in sorted(k for k in arrays if k.startswith("estimated_")):
        n = int(key.removeprefix("estimated_"))
        write_trajectory(out, n, arrays[key], arrays.get(f"true_{n:04d}"))
    legacy.unlink()


def _check_trajectories(out: Path, trials: int) -> None:
    """Refuse a run whose trajectory files of trials 1..``trials`` are missing or damaged; remove
    the files of later trials (written before a kill, for trials the checkpoint lacks)."""
    _split_legacy_trajectories(out)
    load_trajectories(out, trials)
    directory = out / TRAJECTORIES
    for path in directory.glob("trial_*.npz"):
        number = path.stem.removeprefix("trial_")
        if number.isdigit() and int(number) > trials:
            path.unlink(missing_ok=True)


def append_row(path: Path, row: TrialRow) -> None:
    """Add ``row`` to the ``trials.csv`` at ``path`` (created with its header), on disk before this
    returns: a trial's cost does not grow with the trials before it."""
    new = not path.exists()
    with open(path, "a", encoding="utf-8") as fh:
        if new:
            fh.write(CSV_HEADER + "\n")
        fh.write(row.csv() + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def _resumed_rows(path: Path, run: RunInfo) -> list[TrialRow]:
    """The checkpoint's trials from ``trials.csv``; refused when the file has fewer. Lines after
    them (a trial written before a kill that the checkpoint lacks, or its torn end) are dropped
    from the file."""
    n = run.trials_recorded
    data = path.read_bytes() if path.exists() else b""
    lines = data.split(b"\n")
    head = b"".join(line + b"\n" for line in lines[: n + 1]) if len(lines) > n + 1 else data
    try:
        rows = parse_rows(head.decode("utf-8"), path) if data else []
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: damaged: not UTF-8 text ({exc.reason} at offset {exc.start})") from None
    if len(rows) < n:
        raise ValueError(
            f"{path}: holds {len(rows)} trials, the checkpoint {n}: trials are missing, so the run "
            "cannot be resumed"
        )
    for k, row in enumerate(rows, 1):
        if row.trial != k:
            raise ValueError(f"{path}: row {k}: expected trial {k}, got {row.trial}")
    if head != data:
        write_bytes(path, head)
    return rows


def trailing_aborted(rows: list[TrialRow]) -> int:
    """How many of the last ``rows`` in a row are aborted trials."""
    n = 0
    for row in reversed(rows):
        if row.outcome != Outcome.ABORTED.value:
            break
        n += 1
    return n


def prepare_run_dir(out: str | Path) -> Path:
    """``out`` as a run directory: created if missing, refused if it is a file."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: expected a run directory, got a file")
    out.mkdir(parents=True, exist_ok=True)
    return out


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
    on_trial: Callable[[TrialRow], None] | None = None,
) -> TrainResult:
    """Train for ``cfg.trials`` trials in all (with ``resume``, the ones still missing; where
    ``out`` holds no run yet, a note on stderr says so and the run starts).

    ``progress``: a stream for a progress bar (plain lines when it is not a terminal);
    ``on_trial``: called with each trial's row once everything of it is written.
    """
    out = prepare_run_dir(out)
    with run_lock(out):
        remove_leftovers(out, [CSV, LEGACY_TRAJECTORIES, checkpoint.META, checkpoint.NPZ_GLOB])
        remove_leftovers(out / TRAJECTORIES, ["trial_*.npz"])
        learner = make_learner(world, cfg)
        rows: list[TrialRow] = []
        meta_path = out / checkpoint.META
        present = [name for name in RUN_FILES if (out / name).exists()]
        if meta_path.exists() or present:
            if not resume:
                raise ValueError(
                    f"{out}: holds a run already; pass --resume to continue it or choose another --out"
                )
            if not meta_path.exists():
                raise ValueError(
                    f"{meta_path}: missing, though {' and '.join(present)} hold a run: its checkpoint is "
                    "lost, so it cannot be resumed (move the files away to start afresh)"
                )
            meta = checkpoint.restore(out, learner)
            run = RunInfo.from_meta(meta, meta_path)
            check_same_run(meta_path, meta, run, world, cfg)
            rows = _resumed_rows(out / CSV, run)
            _check_trajectories(out, run.trials_recorded)
        else:
            if resume:  # a directory never written into, or a mistyped one: say so, then start
                print(f"note: {out} holds no run yet: starting one", file=sys.stderr)
            checkpoint.save(out, learner, _meta(world, cfg, 0))  # the run's first checkpoint
        _run_trials(world, out, cfg, robot_factory, learner, rows, progress, on_trial)
    return TrainResult(rows, learner, out)


def _run_trials(
    world: World,
    out: Path,
    cfg: TrainConfig,
    robot_factory: Callable[[World], Robot],
    learner: Learner,
    rows: list[TrialRow],
    progress: TextIO | None,
    on_trial: Callable[[TrialRow], None] | None = None,
) -> None:
    if len(rows) >= cfg.trials:
        return
    bar = (
        Progress(cfg.trials, "trial", desc=world.name, initial=len(rows), stream=progress)
        if progress is not None
        else None
    )
    try:
        with robot_factory(world) as robot:
            agent = Agent(robot, world, trainer=cfg.trainer)
            # the aborted trials in a row up to the last one, counting those the run recorded
            # before it was resumed: a controller still gone stops the run at its first trial
            aborted = trailing_aborted(rows)
            for n in range(len(rows) + 1, cfg.trials + 1):
                before = learner.snapshot()
                trial = agent.run_trial(learner, seed=trial_seed(cfg.sensor_seed, n))
                if trial.outcome is Outcome.ABORTED:  # the hardware stopped answering: learn nothing
                    learner.restore(before)
                    trial.neurons = learner.net.size
                    aborted += 1
                else:
                    aborted = 0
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
                        trial.contacts,
                    )
                )
                append_row(out / CSV, rows[-1])
                write_trajectory(out, n, trial.estimated_path, trial.true_path)
                checkpoint.save(out, learner, _meta(world, cfg, len(rows)))
                if on_trial is not None:
                    on_trial(rows[-1])
                if bar is not None:
                    r = rows[-1]
                    bar.update(f"{r.outcome:<17} R = {r.total_reinforcement:8.2f}  neurons {r.neurons:4d}")
                if aborted >= cfg.max_aborted:
                    raise ControllerLost(
                        f"the controller is lost: trials {n - aborted + 1}-{n} aborted in a row "
                        f"(last: {trial.aborted_by or 'no reason given'}); {out} holds trials 1-{n} and "
                        "the checkpoint: start the controller again and resume the run (--resume)"
                    )
    finally:
        if bar is not None:
            bar.close()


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


def record(name: str, start: Pose, trial: Trial, world: World) -> dict[str, Any]:
    """A run's figures for reports, with the shortest path from its start and its efficiency."""
    shortest = shortest_path(world, start).length_m
    efficiency = path_efficiency(shortest, trial.path_length_m, reached=trial.outcome is Outcome.GOAL)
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
    run: TrainConfig,
    *,
    home_only: bool = False,
) -> list[Evaluation]:
    """Greedy runs of ``learner`` and runs of the bias alone, from home (and every start), with
    the settings of the run that trained it (``run``: its trainer, for the rewards and the trial
    ends, and its bias; ``RunInfo.train_config`` gives them for a run on disk).

    Both runs from one start meet the same sensor errors, seeded from (the run's noise seed,
    start); ``robot_factory`` makes the robot (the run's physics and noise are the caller's to
    give it, ``trc.experiment.robots.sim_factory``).
    """
    noise_seed, trainer, bias = run.sensor_seed, run.trainer, run.bias
    starts = starts_of(world)[:1] if home_only else starts_of(world)
    with robot_factory(world) as robot:
        agent = Agent(robot, world, trainer=trainer)
        runs = []
        for k, (name, pose) in enumerate(starts):
            seed = evaluation_seed(noise_seed, k)
            greedy = greedy_trial(agent, learner, pose, seed)
            runs.append(Evaluation(name, pose, greedy, bias_trial(agent, pose, bias, seed=seed)))
        return runs


def success(outcome: str) -> bool:
    return outcome == Outcome.GOAL.value
