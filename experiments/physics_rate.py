"""The simulator's physics rate and solver iterations chosen by measurement.

Usage::

    python experiments/physics_rate.py --worlds experiments/worlds/suite experiments/worlds/*.toml \\
        --rates 240 120 80 60 40 --iterations 50 20 10 --out runs/physics

For every world and every start of it (home and the world's other starts), the bias component
drives alone at each physics rate (with PyBullet's 50 solver iterations) and at each number of
solver iterations (at ``--iterations-rate``), without sensor noise; the reference is 240 Hz and
50 iterations. What seeds vary by is the same runs at 240 Hz with ``--noise realistic`` on
``--noise-seeds`` seeds: their outcome and path against the noise-free run's. Each run records
its outcome, steps, path length, bumper presses and the contacts the readings missed: a robot
instrumented here checks the contact points after every physics step, and a period in which a
bumper panel (or any part of the robot) touched an obstacle or a wall but whose reading shows
no press (no contact) is a missed one. A learner run (``--learner-worlds``, ``--learner-seeds``,
50 trials) at each rate gives the training figures and the wall time of a run.

Writes ``OUT/records.jsonl`` (one record per run; a rerun skips the runs it holds) and
``OUT/physics.md``, the agreement table.
"""

from __future__ import annotations

import argparse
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

import pybullet as p

from hal import NoiseLevel, World, load_world
from hal.sim import SimConfig, SimRobot
from trc.experiment.run.evaluation import evaluate, starts_of
from trc.experiment.sweep.executor import LocalExecutor
from trc.experiment.progress import Progress
from trc.experiment.run.files import first_success
from trc.experiment.run.config import TrainConfig, trial_seed
from trc.experiment.run.files import success
from trc.experiment.run.training import train
from trc.method.agent import Agent
from trc.method.controller import BiasController
from trc.worlds.planning import path_efficiency, shortest_path

REFERENCE = (240.0, 50)  # physics rate [Hz] and solver iterations the others are compared with
LAST = 20  # late success over the last 20 trials of a learner run


class ContactProbe(SimRobot):
    """A simulated robot that checks the contacts after every physics step, for this experiment
    only: ``pressed_during`` and ``touched_during`` say whether a bumper panel, or any part of the
    robot, touched an obstacle or a wall at some step of the last control period."""

    pressed_during = False
    touched_during = False
    probe_seconds = 0.0  # wall time of the checks, left out of the run's wall time [s]

    def _step_physics(self) -> None:
        self.pressed_during = self.touched_during = False
        latch = bool(self._near_obstacles())  # as the robot itself latches its bumpers (hal.sim)
        pressed = None
        for _ in range(self.substeps):
            p.stepSimulation(physicsClientId=self.client)
            t0 = time.perf_counter()
            bumpers, touching = self.contacts()
            self.pressed_during |= bool(bumpers.any())
            self.touched_during |= touching
            if latch:
                pressed = bumpers if pressed is None else pressed | bumpers
            self.probe_seconds += time.perf_counter() - t0
        self._pressed_in_period = pressed


@dataclass(frozen=True)
class BiasJob:
    world: str
    start: int  # 0: home, k: the world's start k - 1
    hz: float
    iterations: int
    noise_seed: int | None = None  # None: no sensor noise
    cone: bool = True  # PyBullet's friction cone, else its pyramid approximation

    def key(self) -> str:
        cone = "" if self.cone else "|pyramid"
        return f"bias|{self.world}|{self.start}|{self.hz:g}|{self.iterations}|{self.noise_seed}{cone}"


@dataclass(frozen=True)
class LearnerJob:
    world: str
    seed: int
    hz: float
    iterations: int
    trials: int = 50
    cone: bool = True

    def key(self) -> str:
        cone = "" if self.cone else "|pyramid"
        return f"learner|{self.world}|{self.seed}|{self.hz:g}|{self.iterations}|{self.trials}{cone}"


def run_bias(job: BiasJob) -> dict[str, Any]:
    """The bias alone from one start, on the instrumented robot."""
    world = load_world(job.world)
    name, start = starts_of(world)[job.start]
    noise = NoiseLevel.REALISTIC if job.noise_seed is not None else NoiseLevel.NONE
    config = SimConfig(physics_hz=job.hz, solver_iterations=job.iterations, cone_friction=job.cone)
    missed_presses = missed_contacts = 0
    with ContactProbe(world, config=config, noise=noise.noise(), seed=job.noise_seed) as robot:
        agent = Agent(robot, world)
        controller = BiasController()
        episode = agent.begin(start, seed=job.noise_seed)
        assert episode.obs is not None
        controller.begin(episode.obs)
        t0 = time.perf_counter()
        while not episode.outcome.terminal:
            agent.advance(episode, controller.act(episode.obs))
            if robot.pressed_during and not episode.obs.bumped:
                missed_presses += 1
            if robot.touched_during and not (episode.obs.bumped or robot.touching):
                missed_contacts += 1
        wall = time.perf_counter() - t0 - robot.probe_seconds
        trial = agent.finish(controller, episode)
    return {
        "key": job.key(),
        "kind": "bias",
        "world": world.name,
        "start": name,
        "hz": job.hz,
        "iterations": job.iterations,
        "cone": job.cone,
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
    config = SimConfig(physics_hz=job.hz, solver_iterations=job.iterations, cone_friction=job.cone)

    def factory(w: World) -> SimRobot:
        return SimRobot(w, config=config)

    cfg = TrainConfig(trials=job.trials, seed=job.seed)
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
        "hz": job.hz,
        "iterations": job.iterations,
        "cone": job.cone,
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


def report(records: list[dict[str, Any]], title: str) -> str:
    bias = [r for r in records if r["kind"] == "bias"]
    ref_hz, ref_it = REFERENCE
    reference = {
        (r["world"], r["start"]): r
        for r in bias
        if r["hz"] == ref_hz and r["iterations"] == ref_it and r.get("cone", True) and r["noise_seed"] is None
    }
    ref_wall = sum(r["wall_s"] for r in reference.values())
    lines = [
        f"# {title}",
        "",
        f"The bias alone from home and every start of {len({r['world'] for r in bias})} worlds "
        f"({len(reference)} runs per setting), without sensor noise, against {ref_hz:g} Hz with "
        f"{ref_it} solver iterations; the rows `noise seed S` are the reference setting with "
        "`--noise realistic`, what seeds already vary by. Path differences are over the runs where "
        "both reached the goal; a missed press (contact) is a control period in which a bumper panel "
        "(any part of the robot) touched something at some physics step but whose reading shows no "
        "press (no contact).",
        "",
        "| setting | outcome matches | path difference, median / max [m] | bumper presses | missed presses "
        "| missed contacts | side contacts | wall time [s] (ratio) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    groups: dict[tuple[float, int, bool, int | None], list[dict[str, Any]]] = {}
    for r in bias:
        groups.setdefault((r["hz"], r["iterations"], r.get("cone", True), r["noise_seed"]), []).append(r)
    order = sorted(groups.items(), key=lambda kv: (kv[0][3] is not None, -kv[0][0], not kv[0][2], -kv[0][1]))
    for (hz, it, cone, seed), runs in order:
        c = compare_bias([r for r in runs if (r["world"], r["start"]) in reference], reference)
        name = f"{hz:g} Hz, {it} iterations" + ("" if cone else ", pyramid friction")
        name += f", noise seed {seed}" if seed is not None else ""
        ratio = c["wall_s"] / ref_wall if ref_wall else math.nan
        lines.append(
            f"| {name} | {c['outcome_matches']}/{c['runs']} | {_fmt(c['path_diff_median_m'], 3)} / "
            f"{_fmt(c['path_diff_max_m'], 2)} | {c['presses']} | {c['missed_presses']} "
            f"| {c['missed_contacts']} | {c['side_contacts']} | {c['wall_s']:.1f} ({ratio:.2f}) |"
        )
    learner = [r for r in records if r["kind"] == "learner"]
    if learner:
        lgroups: dict[tuple[float, int, bool], list[dict[str, Any]]] = {}
        for r in learner:
            lgroups.setdefault((r["hz"], r["iterations"], r.get("cone", True)), []).append(r)
        ref_runs = lgroups.get((*REFERENCE, True), [])
        ref_lwall = sum(r["wall_s"] for r in ref_runs)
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
        for (hz, it, cone), runs in sorted(
            lgroups.items(), key=lambda kv: (-kv[0][0], not kv[0][2], -kv[0][1])
        ):
            f = learner_figures(runs)
            ratio = f["wall_s"] / ref_lwall if ref_lwall else math.nan
            name = f"{hz:g} Hz, {it} iterations" + ("" if cone else ", pyramid friction")
            lines.append(
                f"| {name} | {f['runs']} | {f['ever']} | {_fmt(f['first_success'], 1)} "
                f"| {f['steady']} | {_fmt(f['success_last'])} | {f['greedy_reached']} "
                f"| {_fmt(f['greedy_efficiency'])} | {f['collisions']} | {f['side_contacts']} "
                f"| {f['wall_s']:.0f} ({ratio:.2f}) |"
            )
    return "\n".join(lines) + "\n"


def render(out: Path, title: str) -> str:
    """The table from the records in ``OUT/records.jsonl`` alone."""
    records = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines() if line.strip()]
    return report(records, title)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", nargs="+", required=True, help="world files or directories of them")
    parser.add_argument("--rates", nargs="+", type=float, default=[240.0, 120.0, 80.0, 60.0, 40.0])
    parser.add_argument("--iterations", nargs="+", type=int, default=[50, 20, 10])
    parser.add_argument(
        "--iterations-rate", type=float, default=120.0, help="the rate the iterations are tried at"
    )
    parser.add_argument(
        "--pyramid-iterations", nargs="*", type=int, default=[], help="iterations tried with pyramid friction"
    )
    parser.add_argument("--noise-seeds", nargs="*", type=int, default=[1, 2, 3])
    parser.add_argument("--learner-worlds", nargs="*", default=[], help="worlds of the learner runs")
    parser.add_argument("--learner-seeds", type=int, default=3)
    parser.add_argument("--learner-rates", nargs="*", type=float, help="default: --rates")
    parser.add_argument("--learner-iterations", nargs="*", type=int, help="default: --iterations")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--title", default="Physics rate and solver iterations")
    parser.add_argument("--out", type=Path, default=Path("runs/physics"))
    args = parser.parse_args()
    worlds = world_files(args.worlds)
    jobs: list[BiasJob | LearnerJob] = []
    for path in worlds:
        world = load_world(path)
        for k in range(len(starts_of(world))):
            settings = (
                {(hz, REFERENCE[1], True) for hz in args.rates}
                | {(args.iterations_rate, it, True) for it in args.iterations}
                | {(args.iterations_rate, it, False) for it in args.pyramid_iterations}
            )
            jobs += [BiasJob(path, k, hz, it, cone=cone) for hz, it, cone in sorted(settings, reverse=True)]
            jobs += [BiasJob(path, k, *REFERENCE, noise_seed=s) for s in args.noise_seeds]
    learner_iterations = args.iterations if args.learner_iterations is None else args.learner_iterations
    learner_settings = (
        {(hz, REFERENCE[1], True) for hz in args.learner_rates or args.rates}
        | {(args.iterations_rate, it, True) for it in learner_iterations}
        | {(args.iterations_rate, it, False) for it in args.pyramid_iterations}
    )
    for path in world_files(args.learner_worlds):
        for seed in range(args.learner_seeds):
            jobs += [
                LearnerJob(path, seed, hz, it, cone=cone)
                for hz, it, cone in sorted(learner_settings, reverse=True)
            ]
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
    text = report(records, args.title)
    (args.out / "physics.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
