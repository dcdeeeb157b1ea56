"""The simulator's physics chosen by measurement: its rate, its solver iterations, its mode.

Usage::

    python experiments/physics_rate.py --worlds experiments/worlds/suite experiments/worlds/*.toml \\
        --settings 240/50 120/20 80/50 kinematic --reference 240/50 --out runs/physics

For every world and every start of it (home and the world's other starts), the bias component
drives alone in each physics setting (``HZ/ITERATIONS`` of the dynamic mode, with ``/pyramid``
for PyBullet's pyramid friction; ``kinematic``, with ``kinematic:FIELD=VALUE,...`` for other
figures of its model), without sensor noise, against the ``--reference`` setting. What seeds
vary by is the reference's runs with ``--noise realistic`` on ``--noise-seeds`` seeds: their
outcome and path against the noise-free run's. Each run records its outcome, steps, path
length, bumper presses and the contacts the readings missed: a robot instrumented here checks
the contact points after every physics step (the kinematic mode: at every 2 mm of motion, none
skipped), and a period in which a bumper panel (or any part of the robot) touched an obstacle or
a wall but whose reading shows no press (no contact) is a missed one. A learner run
(``--learner-worlds``, ``--learner-seeds``, 50 trials) in each setting gives the training
figures and the wall time of a run.

Writes ``OUT/records.jsonl`` (one record per run; a rerun skips the runs it holds) and
``OUT/physics.md``, the agreement table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet as p

from hal import NoiseLevel, SimConfig, World, load_world
from hal.sim import PhysicsMode, SimRobot
from hal.sim.dynamic import DynamicMotion
from hal.sim.kinematic import KinematicMotion
from trc.experiment.progress import Progress
from trc.experiment.run.config import TrainConfig, trial_seed
from trc.experiment.run.evaluation import evaluate, starts_of
from trc.experiment.run.files import first_success, success
from trc.experiment.run.training import train
from trc.experiment.sweep.executor import LocalExecutor
from trc.method.agent import Agent
from trc.method.controller import BiasController
from trc.worlds.planning import path_efficiency, shortest_path

LAST = 20  # late success over the last 20 trials of a learner run
PROBE_STEP_M = 0.002  # the kinematic probe's contact checks: every 2 mm of any point's motion [m]


@dataclass(frozen=True, order=True)
class Setting:
    """A physics setting: the dynamic mode at a rate, its iterations and friction, or the
    kinematic mode (``SimConfig`` of the kinematic mode, with ``changes`` to its figures)."""

    kinematic: bool = False
    hz: float = 240.0
    iterations: int = 50
    cone: bool = True  # PyBullet's friction cone, else its pyramid approximation
    changes: tuple[tuple[str, float], ...] = ()  # kinematic: SimConfig fields set otherwise

    @classmethod
    def parse(cls, text: str) -> Setting:
        """``kinematic``, ``kinematic:FIELD=VALUE,...``, ``HZ/ITERATIONS``, ``HZ/ITERATIONS/pyramid``."""
        if text.startswith("kinematic"):
            _, _, rest = text.partition(":")
            pairs = [item.split("=") for item in rest.split(",") if item]
            return cls(kinematic=True, hz=0.0, iterations=0, changes=tuple((k, float(v)) for k, v in pairs))
        parts = text.split("/")
        return cls(hz=float(parts[0]), iterations=int(parts[1]), cone=parts[2:] != ["pyramid"])

    def config(self) -> SimConfig:
        if self.kinematic:
            return SimConfig(mode=PhysicsMode.KINEMATIC, **dict(self.changes))
        return SimConfig(physics_hz=self.hz, solver_iterations=self.iterations, cone_friction=self.cone)

    def name(self) -> str:
        if self.kinematic:
            extra = ", ".join(f"{k} {v:g}" for k, v in self.changes)
            return "kinematic" + (f" ({extra})" if extra else "")
        return f"{self.hz:g} Hz, {self.iterations} iterations" + ("" if self.cone else ", pyramid friction")

    def key(self) -> str:
        if self.kinematic:
            return "kinematic" + "".join(f",{k}={v:g}" for k, v in self.changes)
        return f"{self.hz:g}|{self.iterations}" + ("" if self.cone else "|pyramid")


class DynamicProbe(DynamicMotion):
    """The dynamic mode, with the contacts checked after every physics step, for this experiment
    only: ``pressed_during`` and ``touched_during`` say whether a bumper panel, or any part of the
    robot, touched an obstacle or a wall at some step of the last control period."""

    pressed_during = False
    touched_during = False
    probe_seconds = 0.0  # wall time of the checks, left out of the run's wall time [s]

    def period(self) -> npt.NDArray[np.bool_] | None:
        robot = self.robot
        command = robot.command
        if command.speed == 0.0 and command.turn_rate == 0.0:
            self._hold_if_standing()
        self.pressed_during = self.touched_during = False
        latch = bool(robot.near_obstacles())  # as the robot itself latches its bumpers
        pressed = None
        for _ in range(self.substeps):
            p.stepSimulation(physicsClientId=robot.client)
            t0 = time.perf_counter()
            bumpers, touching = robot.contacts()
            self.pressed_during |= bool(bumpers.any())
            self.touched_during |= touching
            if latch:
                pressed = bumpers if pressed is None else pressed | bumpers
            self.probe_seconds += time.perf_counter() - t0
        return pressed


class KinematicProbe(KinematicMotion):
    """The kinematic mode, with each period's motion first driven with a contact check every
    ``PROBE_STEP_M`` of motion, none skipped, and undone: ``pressed_during`` and
    ``touched_during`` as ``DynamicProbe``'s."""

    pressed_during = False
    touched_during = False
    probe_seconds = 0.0

    def period(self) -> npt.NDArray[np.bool_] | None:
        t0 = time.perf_counter()
        saved = (self._pose, self._v, self._w, self._last_speed, self._wheels, self._angles.copy())
        config, self.config = self.config, dataclasses.replace(self.config, collision_step_m=PROBE_STEP_M)
        self.conservative = False
        try:
            pressed = super().period()
            self.pressed_during = pressed is not None and bool(pressed.any())
            self.touched_during = self.touched_in_period
        finally:
            self.config, self.conservative = config, True
            self._pose, self._v, self._w, self._last_speed, self._wheels, self._angles = saved
            self._put(self._pose)
            self._near = self._touching = None
        self.probe_seconds += time.perf_counter() - t0
        return super().period()


@dataclass(frozen=True)
class BiasJob:
    world: str
    start: int  # 0: home, k: the world's start k - 1
    setting: Setting
    noise_seed: int | None = None  # None: no sensor noise

    def key(self) -> str:
        return f"bias|{self.world}|{self.start}|{self.setting.key()}|{self.noise_seed}"


@dataclass(frozen=True)
class LearnerJob:
    world: str
    seed: int
    setting: Setting
    trials: int = 50

    def key(self) -> str:
        return f"learner|{self.world}|{self.seed}|{self.setting.key()}|{self.trials}"


def run_bias(job: BiasJob) -> dict[str, Any]:
    """The bias alone from one start, on the instrumented robot."""
    world = load_world(job.world)
    name, start = starts_of(world)[job.start]
    noise = NoiseLevel.REALISTIC if job.noise_seed is not None else NoiseLevel.NONE
    config = job.setting.config()
    probe = KinematicProbe if config.kinematic else DynamicProbe
    missed_presses = missed_contacts = 0
    with SimRobot(world, config=config, noise=noise.noise(), seed=job.noise_seed, motion=probe) as robot:
        motion = robot.motion
        assert isinstance(motion, DynamicProbe | KinematicProbe)
        agent = Agent(robot, world)
        controller = BiasController()
        episode = agent.begin(start, seed=job.noise_seed)
        assert episode.obs is not None
        controller.begin(episode.obs)
        t0 = time.perf_counter()
        while not episode.outcome.terminal:
            agent.advance(episode, controller.act(episode.obs))
            if motion.pressed_during and not episode.obs.bumped:
                missed_presses += 1
            if motion.touched_during and not (episode.obs.bumped or robot.touching):
                missed_contacts += 1
        wall = time.perf_counter() - t0 - motion.probe_seconds
        trial = agent.finish(controller, episode)
    return {
        "key": job.key(),
        "kind": "bias",
        "world": world.name,
        "start": name,
        "setting": job.setting.key(),
        "noise_seed": job.noise_seed,
        "outcome": trial.outcome.value,
        "steps": trial.steps,
        "path_length_m": trial.path_length_m,
        "pressed": trial.outcome.value == "collision",
        "side_contacts": trial.contacts,
        "missed_presses": missed_presses,
        "missed_contacts": missed_contacts,
        "wall_s": wall,
    }


def run_learner(job: LearnerJob) -> dict[str, Any]:
    """A training run of the learner (default settings), then its greedy run from home."""
    world = load_world(job.world)
    config = job.setting.config()

    def factory(w: World) -> SimRobot:
        return SimRobot(w, config=config)

    cfg = TrainConfig(trials=job.trials, seed=job.seed, sim=config)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = train(world, tmp, cfg, factory)
        wall = time.perf_counter() - t0
        home = evaluate(world, result.learner, factory, cfg, home_only=True)[0]
    rows = result.rows
    late = rows[-LAST:]
    shortest = shortest_path(world, home.pose).length_m
    reached = home.greedy.outcome.value == "goal"
    return {
        "key": job.key(),
        "kind": "learner",
        "world": world.name,
        "seed": job.seed,
        "setting": job.setting.key(),
        "first_success": first_success(rows),
        "success_last": sum(success(r.outcome) for r in late) / len(late),
        "bias_calls_last": statistics.mean(r.bias_calls for r in late),
        "collisions": sum(r.outcome == "collision" for r in rows),
        "side_contacts": sum(r.contacts or 0 for r in rows),
        "greedy_outcome": home.greedy.outcome.value,
        "greedy_path_m": home.greedy.path_length_m,
        "greedy_efficiency": path_efficiency(shortest, home.greedy.path_length_m, reached=reached),
        "steps": sum(r.steps for r in rows),
        "wall_s": wall,
        "noise_check": trial_seed(cfg.sensor_seed, 1),
    }


def run_job(job: BiasJob | LearnerJob) -> dict[str, Any]:
    return run_bias(job) if isinstance(job, BiasJob) else run_learner(job)


def world_files(paths: Sequence[str]) -> list[str]:
    out: list[str] = []
    for path in map(Path, paths):
        out += (
            [str(f.resolve()) for f in sorted(path.glob("*.toml"))]
            if path.is_dir()
            else [str(path.resolve())]
        )
    return out


# -- the table ---------------------------------------------------------------------------------------
def _median(values: Sequence[float]) -> float | None:
    return statistics.median(values) if values else None


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def compare_bias(
    runs: list[dict[str, Any]], reference: dict[tuple[str, str], dict[str, Any]]
) -> dict[str, Any]:
    """Figures of a group of bias runs against the reference run from the same world and start."""
    matches = diffs = 0
    path_diffs: list[float] = []
    for r in runs:
        ref = reference[(r["world"], r["start"])]
        same = r["outcome"] == ref["outcome"]
        matches += same
        if same and r["outcome"] == "goal":
            path_diffs.append(abs(r["path_length_m"] - ref["path_length_m"]))
        diffs += not same
    return {
        "runs": len(runs),
        "outcome_matches": matches,
        "path_diff_median_m": _median(path_diffs),
        "path_diff_max_m": max(path_diffs) if path_diffs else None,
        "presses": sum(r["pressed"] for r in runs),
        "missed_presses": sum(r["missed_presses"] for r in runs),
        "missed_contacts": sum(r["missed_contacts"] for r in runs),
        "side_contacts": sum(r["side_contacts"] or 0 for r in runs),
        "wall_s": sum(r["wall_s"] for r in runs),
    }


def learner_figures(runs: list[dict[str, Any]]) -> dict[str, Any]:
    firsts = [r["first_success"] for r in runs if r["first_success"] is not None]
    effs = [r["greedy_efficiency"] for r in runs if r["greedy_efficiency"] is not None]
    return {
        "runs": len(runs),
        "ever": sum(r["first_success"] is not None for r in runs),
        "first_success": _median(firsts),
        "steady": sum(r["success_last"] >= 0.9 for r in runs),
        "success_last": _median([r["success_last"] for r in runs]),
        "greedy_reached": sum(r["greedy_outcome"] == "goal" for r in runs),
        "greedy_efficiency": _median(effs),
        "collisions": sum(r["collisions"] for r in runs),
        "side_contacts": sum(r["side_contacts"] for r in runs),
        "wall_s": sum(r["wall_s"] for r in runs),
        "steps": sum(r["steps"] for r in runs),
    }


def report(
    records: list[dict[str, Any]], settings: dict[str, Setting], reference: Setting, title: str
) -> str:
    """The agreement table of the bias runs, and the learner's figures, of the ``settings``
    (key -> setting), against ``reference``."""
    bias = [r for r in records if r["kind"] == "bias"]
    ref = {
        (r["world"], r["start"]): r
        for r in bias
        if r["setting"] == reference.key() and r["noise_seed"] is None
    }
    ref_wall = sum(r["wall_s"] for r in ref.values())
    lines = [
        f"# {title}",
        "",
        f"The bias alone from home and every start of {len({r['world'] for r in bias})} worlds "
        f"({len(ref)} runs per setting), without sensor noise, against {reference.name()}; the rows "
        "`noise seed S` are the reference setting with `--noise realistic`, what seeds already vary by. "
        "Path differences are over the runs where both reached the goal; a missed press (contact) is a "
        "control period in which a bumper panel (any part of the robot) touched something at some "
        "physics step (the kinematic mode: at a check every 2 mm of motion) but whose reading shows no "
        "press (no contact).",
        "",
        "| setting | outcome matches | path difference, median / max [m] | bumper presses | missed presses "
        "| missed contacts | side contacts | wall time [s] (ratio) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    groups: dict[tuple[str, int | None], list[dict[str, Any]]] = {}
    for r in bias:
        groups.setdefault((r["setting"], r["noise_seed"]), []).append(r)

    def order(item: tuple[tuple[str, int | None], Any]) -> tuple[bool, bool, Setting]:
        (key, seed), _ = item
        return (seed is not None, key != reference.key(), settings[key])

    for (key, seed), runs in sorted(groups.items(), key=order):
        c = compare_bias([r for r in runs if (r["world"], r["start"]) in ref], ref)
        name = settings[key].name() + (f", noise seed {seed}" if seed is not None else "")
        ratio = c["wall_s"] / ref_wall if ref_wall else math.nan
        lines.append(
            f"| {name} | {c['outcome_matches']}/{c['runs']} | {_fmt(c['path_diff_median_m'], 3)} / "
            f"{_fmt(c['path_diff_max_m'], 2)} | {c['presses']} | {c['missed_presses']} "
            f"| {c['missed_contacts']} | {c['side_contacts']} | {c['wall_s']:.1f} ({ratio:.2f}) |"
        )
    learner = [r for r in records if r["kind"] == "learner"]
    if learner:
        lgroups: dict[str, list[dict[str, Any]]] = {}
        for r in learner:
            lgroups.setdefault(r["setting"], []).append(r)
        ref_lwall = sum(r["wall_s"] for r in lgroups.get(reference.key(), []))
        worlds = sorted({r["world"] for r in learner})
        seeds = sorted({r["seed"] for r in learner})
        lines += [
            "",
            f"The learner (default settings, 50 trials) on {len(worlds)} worlds x {len(seeds)} seeds "
            f"({', '.join(worlds)}; seeds {', '.join(map(str, seeds))}); medians over the runs:",
            "",
            "| setting | runs | ever reach the goal | first success | steady runs (>= 0.9 over the last 20) "
            "| success, last 20 | greedy reaches | greedy efficiency | collisions | side contacts "
            "| wall time [s] (ratio) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for key, runs in sorted(lgroups.items(), key=lambda kv: (kv[0] != reference.key(), settings[kv[0]])):
            f = learner_figures(runs)
            ratio = f["wall_s"] / ref_lwall if ref_lwall else math.nan
            lines.append(
                f"| {settings[key].name()} | {f['runs']} | {f['ever']} | {_fmt(f['first_success'], 1)} "
                f"| {f['steady']} | {_fmt(f['success_last'])} | {f['greedy_reached']} "
                f"| {_fmt(f['greedy_efficiency'])} | {f['collisions']} | {f['side_contacts']} "
                f"| {f['wall_s']:.0f} ({ratio:.2f}) |"
            )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", nargs="+", required=True, help="world files or directories of them")
    parser.add_argument(
        "--settings",
        nargs="+",
        default=["240/50", "120/50", "120/20", "120/10", "80/50", "60/50", "40/50"],
        help="physics settings: HZ/ITERATIONS, HZ/ITERATIONS/pyramid, kinematic, kinematic:FIELD=VALUE,...",
    )
    parser.add_argument("--reference", default="240/50", help="the setting the others are judged against")
    parser.add_argument("--noise-seeds", nargs="*", type=int, default=[1, 2, 3])
    parser.add_argument("--learner-worlds", nargs="*", default=[], help="worlds of the learner runs")
    parser.add_argument("--learner-seeds", type=int, default=3)
    parser.add_argument("--learner-settings", nargs="*", help="default: --settings")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--title", default="Physics rate and solver iterations")
    parser.add_argument("--out", type=Path, default=Path("runs/physics"))
    args = parser.parse_args()
    reference = Setting.parse(args.reference)
    settings = [Setting.parse(t) for t in args.settings]
    if reference not in settings:
        settings.insert(0, reference)
    learner_settings = (
        settings if args.learner_settings is None else [Setting.parse(t) for t in args.learner_settings]
    )
    known = {s.key(): s for s in [*settings, *learner_settings]}
    jobs: list[BiasJob | LearnerJob] = []
    for path in world_files(args.worlds):
        world = load_world(path)
        for k in range(len(starts_of(world))):
            jobs += [BiasJob(path, k, setting) for setting in settings]
            jobs += [BiasJob(path, k, reference, noise_seed=s) for s in args.noise_seeds]
    for path in world_files(args.learner_worlds):
        for seed in range(args.learner_seeds):
            jobs += [LearnerJob(path, seed, setting) for setting in learner_settings]
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "records.jsonl"
    done = {}
    if store.exists():
        for line in store.read_text().splitlines():
            if line.strip():
                rec = json.loads(line)
                done[rec["key"]] = rec
    todo = [j for j in jobs if j.key() not in done]
    print(f"{len(jobs)} runs, {len(todo)} to run", file=sys.stderr)
    with store.open("a") as fh:

        def keep(k: int, rec: dict[str, Any]) -> None:
            fh.write(json.dumps(rec) + "\n")
            fh.flush()

        bar = Progress(len(todo), "run", desc="physics", stream=sys.stderr)
        try:
            results = LocalExecutor(args.workers).map(run_job, todo, bar, done=keep)
        finally:
            bar.close()
    by_key = {**done, **{r["key"]: r for r in results}}
    records = [by_key[j.key()] for j in jobs]
    text = report(records, known, reference, args.title)
    (args.out / "physics.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
