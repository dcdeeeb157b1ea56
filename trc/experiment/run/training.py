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
(``trc.experiment.run.lock``).

A trial the hardware aborts (``HardwareTimeout``) is recorded as ``aborted`` and teaches the
learner nothing; after ``TrainConfig.max_aborted`` of them in a row the controller is taken to
be gone and the run stops with ``ControllerLost``, everything up to there written (the aborted
trials at the end of a resumed run's ``trials.csv`` count toward them). Where the robot has no
truth (over CAN), ``path_length_m``, ``final_error_m`` and ``contacts`` are written empty.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from hal import HardwareTimeout, Robot, RobotSpec, World
from trc.experiment.atomic import remove_leftovers, write_bytes
from trc.experiment.progress import Progress
from trc.experiment.run import checkpoint
from trc.experiment.run.config import TrainConfig, trial_seed
from trc.experiment.run.files import (
    CSV,
    ONE_FILE_TRAJECTORIES,
    RUN_FILES,
    TRAJECTORIES,
    TrialRow,
    append_row,
    check_trajectories,
    encode_trajectory,
    prepare_run_dir,
    resumed_rows,
    trailing_aborted,
    trajectory_path,
)
from trc.experiment.run.info import RunInfo, check_same_run, run_meta
from trc.experiment.run.lock import run_lock
from trc.method.agent import Agent, check_limits
from trc.method.bias import Bias, make_bias
from trc.method.learner.learner import Learner
from trc.method.memory import TooBig
from trc.method.observation import Observation
from trc.method.trainer import Outcome, f1_obstacles, f2_goal


class ControllerLost(HardwareTimeout):
    """Trial after trial aborted: the robot's controller does not answer any more."""


def make_learner(
    world: World, cfg: TrainConfig, spec: RobotSpec | None = None, bias: Bias | None = None
) -> Learner:
    """A fresh learner for ``world``, seeded from ``cfg.seed``, with ``bias`` (a
    ``trc.method.bias.Bias`` of one's own) or the bias ``cfg.bias`` asks for
    (``trc.method.bias.make_bias``: on the map, the sonars of ``spec``, by default the
    robot's URDF's)."""
    trainer = cfg.trainer

    def terms(obs: Observation) -> float:
        return f1_obstacles(obs.depths, obs.bumped, trainer) + f2_goal(obs.theta, trainer)

    try:
        if bias is None and not cfg.no_bias:
            bias = make_bias(cfg.bias, spec or RobotSpec.from_urdf(), world.arena, world.goal)
        return Learner(
            cfg.learner, world.arena, None if cfg.no_bias else bias, terms, np.random.default_rng(cfg.seed)
        )
    except TooBig as exc:
        raise TooBig(f"{world.path or world.name}: {exc}") from None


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
    until: Callable[[list[TrialRow]], bool] | None = None,
    durable: bool = True,
) -> TrainResult:
    """Train for ``cfg.trials`` trials in all (with ``resume``, the ones still missing; where
    ``out`` holds no run yet, a note on stderr says so and the run starts).

    Every file of the run is written atomically (a rename), so a killed run resumes exactly;
    ``durable`` flushes each to disk before it is renamed (``trc.experiment.atomic``), so that a
    power cut too leaves a run that resumes. A sweep's job, whose durable result is its record
    and which is run again where its record is missing, writes its run without: the flushes cost
    a fifth of a run in the kinematic mode (docs/physics.md).

    ``progress``: a stream for a progress bar (plain lines when it is not a terminal);
    ``on_trial``: called with each trial's row once everything of it is written; ``until``: the
    run stops early once it says yes to the rows so far (``cfg.trials`` a cap; a resumed run it
    says yes to runs no trial).
    """
    out = prepare_run_dir(out)
    with run_lock(out):
        remove_leftovers(out, [CSV, ONE_FILE_TRAJECTORIES, checkpoint.META, checkpoint.NPZ_GLOB])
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
            meta = checkpoint.read_meta(out)  # the run's settings checked before its network is read
            run = RunInfo.from_meta(meta, meta_path)
            check_same_run(meta_path, run, world, cfg)
            meta = checkpoint.restore(out, learner)
            rows = resumed_rows(out / CSV, run.trials_recorded)
            check_trajectories(out, run.trials_recorded)
        else:
            if resume:  # a directory never written into, or a mistyped one: say so, then start
                print(f"note: {out} holds no run yet: starting one", file=sys.stderr)
            checkpoint.write(out, checkpoint.encode(learner, run_meta(world, cfg, 0)), durable=durable)
        _run_trials(world, out, cfg, robot_factory, learner, rows, progress, on_trial, until, durable)
    return TrainResult(rows, learner, out)


def _write_trial(out: Path, row: TrialRow, paths: bytes, encoded: checkpoint.Encoded, durable: bool) -> None:
    """A trial's files in their order: its row, its paths, then the checkpoint that counts it."""
    append_row(out / CSV, row, durable=durable)
    write_bytes(trajectory_path(out, row.trial), paths, durable=durable)
    checkpoint.write(out, encoded, durable=durable)


def _run_trials(
    world: World,
    out: Path,
    cfg: TrainConfig,
    robot_factory: Callable[[World], Robot],
    learner: Learner,
    rows: list[TrialRow],
    progress: TextIO | None,
    on_trial: Callable[[TrialRow], None] | None = None,
    until: Callable[[list[TrialRow]], bool] | None = None,
    durable: bool = True,
) -> None:
    if len(rows) >= cfg.trials or (until is not None and rows and until(rows)):
        return
    bar = (
        Progress(cfg.trials, "trial", desc=world.name, initial=len(rows), stream=progress)
        if progress is not None
        else None
    )
    try:
        with robot_factory(world) as robot:
            agent = Agent(robot, world, trainer=cfg.trainer)
            check_limits(robot.spec, bias=cfg.bias, learner=cfg.learner)
            grid = getattr(learner.bias, "grid", None)  # a bias on the robot's own map
            if grid is not None and grid.spec.sonars != robot.spec.sonars:
                raise ValueError(
                    f"{out}: the map's sonars are not the robot's: pass the robot's spec to make_learner"
                )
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
                _write_trial(
                    out,
                    rows[-1],
                    encode_trajectory(trial.estimated_path, trial.true_path),
                    checkpoint.encode(learner, run_meta(world, cfg, len(rows))),
                    durable,
                )
                if on_trial is not None:
                    on_trial(rows[-1])
                if bar is not None:
                    r = rows[-1]
                    bar.update(f"{r.outcome:<17} R = {r.total_reinforcement:8.2f}  neurons {r.neurons:4d}")
                if until is not None and until(rows):
                    break
                if aborted >= cfg.max_aborted:
                    raise ControllerLost(
                        f"the controller is lost: trials {n - aborted + 1}-{n} aborted in a row "
                        f"(last: {trial.aborted_by or 'no reason given'}); {out} holds trials 1-{n} and "
                        "the checkpoint: start the controller again and resume the run (--resume)"
                    )
    finally:
        if bar is not None:
            bar.close()
