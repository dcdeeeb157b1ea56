"""The benchmark: the bias alone and the learner on a suite of worlds, several seeds each.

For every world and seed: a training run of the learner (``trc.experiment.training.train``, in
``OUT/runs/<world>/seed_<k>``, so an interrupted benchmark resumes), then from home the learner
greedily and the bias alone, both with the run's trainer and bias settings, each against the
shortest path (``trc.worlds.planning``): ``reproduce.run_seed``. The records are aggregated over
the worlds the bias alone reaches and over those it does not.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hal import World, load_world
from trc.experiment.atomic import write_text
from trc.experiment.executor import Executor, LocalExecutor
from trc.experiment.progress import Progress
from trc.experiment.reproduce import first_success, learner_changes, run_seed
from trc.experiment.training import TrainConfig, TrialRow, success
from trc.worlds.difficulty import difficulty
from trc.worlds.generate import kind_of

STEADY = 0.9  # a run succeeds steadily with at least this share of goals over its last trials
LAST = 20  # the trials at the end of a run that its late figures are taken over


@dataclass(frozen=True)
class Job:
    """One training run of the benchmark."""

    world_path: str  # absolute, as a worker of a cluster may run in another directory
    seed: int
    out: str  # the run directory, absolute
    cfg: TrainConfig = field(default_factory=TrainConfig)


def late(rows: list[TrialRow], last: int = LAST) -> list[TrialRow]:
    """The last ``last`` trials of a run."""
    return rows[-last:]


def run_job(job: Job) -> dict[str, Any]:
    """Train, then run greedily and the bias alone from home (``reproduce.run_seed``): one record."""
    world = load_world(job.world_path)
    cfg = dataclasses.replace(job.cfg, seed=job.seed)
    start = time.perf_counter()
    run = run_seed(world, job.out, cfg)
    wall = time.perf_counter() - start
    diff = difficulty(world)
    rows = run.rows
    window = late(rows)
    return {
        "world": world.name,
        "path": job.world_path,
        "kind": kind_of(world),
        "seed": job.seed,
        "trials": len(rows),
        "shortest_m": run.shortest_m,
        "straight_m": diff.straight_m,
        "detour": diff.detour if math.isfinite(diff.shortest_m) else None,
        "narrowest_m": diff.narrowest_m if math.isfinite(diff.narrowest_m) else None,
        "bias_outcome": run.bias_outcome,
        "bias_path_m": run.bias_path_m,
        "bias_efficiency": run.bias_efficiency,
        "bias_steps": run.bias_steps,
        "first_success": first_success(rows),
        "success_last": sum(success(r.outcome) for r in window) / len(window),
        "bias_calls_last": statistics.mean(r.bias_calls for r in window),
        "neurons": rows[-1].neurons,
        "greedy_outcome": run.greedy_outcome,
        "greedy_path_m": run.greedy_path_m,
        "greedy_efficiency": run.greedy_efficiency,
        "greedy_r": run.greedy_r,
        "greedy_steps": run.greedy_steps,
        "steps": sum(r.steps for r in rows),
        "wall_s": wall,
    }


def _median(values: Sequence[float | None]) -> float | None:
    vs = [v for v in values if v is not None]
    return statistics.median(vs) if vs else None


def _share(flags: Sequence[bool]) -> float | None:
    return sum(flags) / len(flags) if flags else None


def aggregate(records: Sequence[dict[str, Any]], steady: float = STEADY) -> dict[str, Any]:
    """Figures over a group of records (runs)."""
    return {
        "worlds": len({r["world"] for r in records}),
        "runs": len(records),
        "steady": _share([r["success_last"] >= steady for r in records]),
        "ever_reached": _share([r["first_success"] is not None for r in records]),
        "first_success": _median([r["first_success"] for r in records]),
        "success_last": _median([r["success_last"] for r in records]),
        "bias_calls_last": _median([r["bias_calls_last"] for r in records]),
        "greedy_reached": _share([success(r["greedy_outcome"]) for r in records]),
        "greedy_efficiency": _median([r["greedy_efficiency"] for r in records]),
        "bias_efficiency": _median([r["bias_efficiency"] for r in records]),
    }


def summarize(records: Sequence[dict[str, Any]], steady: float = STEADY) -> dict[str, Any]:
    """The suite's figures: over the runs where the bias alone reaches the goal from home, over
    those where it does not, and over all; and the share of worlds the bias reaches."""
    reached = [r for r in records if success(r["bias_outcome"])]
    missed = [r for r in records if not success(r["bias_outcome"])]
    worlds = {r["world"] for r in records}
    bias_worlds = {r["world"] for r in reached}
    return {
        "bias_reaches_worlds": len(bias_worlds) / len(worlds) if worlds else None,
        "bias_reached": aggregate(reached, steady),
        "bias_missed": aggregate(missed, steady),
        "all": aggregate(records, steady),
    }


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


AGGREGATE_ROWS = (
    ("worlds", "worlds"),
    ("runs", "runs (worlds x seeds)"),
    ("steady", f"runs with steady success (>= {STEADY:.0%} over the last {LAST} trials)"),
    ("ever_reached", "runs that ever reached the goal"),
    ("first_success", "trial of first success (median of the runs that reached it)"),
    ("success_last", f"success over the last {LAST} trials (median)"),
    ("bias_calls_last", f"bias calls per trial over the last {LAST} (median)"),
    ("greedy_reached", "greedy run from home reaches the goal"),
    ("greedy_efficiency", "greedy path efficiency (median of the runs that reached it)"),
    ("bias_efficiency", "the bias alone: path efficiency (median where it reaches)"),
)


def markdown(summary: dict[str, Any], records: Sequence[dict[str, Any]], title: str) -> str:
    """The benchmark's table: the aggregate, then one row per world (medians over its seeds)."""
    s = summary
    lines = [
        f"# {title}",
        "",
        f"The bias alone reaches the goal from home in {_fmt(s['bias_reaches_worlds'])} of the worlds.",
        "",
        "| figure | worlds the bias reaches | worlds the bias does not reach | all |",
        "| --- | --- | --- | --- |",
    ]
    for key, name in AGGREGATE_ROWS:
        cells = (_fmt(s[group][key]) for group in ("bias_reached", "bias_missed", "all"))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Per world (medians over its seeds; efficiency = shortest / driven path length):",
        "",
        "| world | kind | shortest [m] | bias alone | bias efficiency | first success | steady runs "
        f"| success last {LAST} | bias calls last {LAST} | greedy reached | greedy efficiency |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    by_world: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_world.setdefault(r["world"], []).append(r)
    for name, rs in by_world.items():
        a = aggregate(rs)
        k = len(rs)
        lines.append(
            f"| {name} | {rs[0]['kind']} | {_fmt(rs[0]['shortest_m'])} | {rs[0]['bias_outcome']} "
            f"| {_fmt(rs[0]['bias_efficiency'])} | {_fmt(a['first_success'])} "
            f"| {sum(r['success_last'] >= STEADY for r in rs)}/{k} | {_fmt(a['success_last'])} "
            f"| {_fmt(a['bias_calls_last'])} | {sum(success(r['greedy_outcome']) for r in rs)}/{k} "
            f"| {_fmt(a['greedy_efficiency'])} |"
        )
    return "\n".join(lines) + "\n"


def figure(records: Sequence[dict[str, Any]], out: Path, title: str) -> Path:
    """Per world: the bias's path efficiency beside the learner's greedy ones, failures at 0."""
    from trc.experiment.plotting import plt, save_figure

    names = list(dict.fromkeys(r["world"] for r in records))
    fig, ax = plt.subplots(figsize=(max(7.0, 0.22 * len(names) + 2), 4.2))
    for i, name in enumerate(names):
        rs = [r for r in records if r["world"] == name]
        b = rs[0]["bias_efficiency"]
        ax.plot(
            [i - 0.15],
            [b if b is not None else 0.0],
            ls="",
            marker="s" if b is not None else "x",
            color="0.45",
            ms=5,
        )
        for r in rs:
            g = r["greedy_efficiency"]
            ax.plot(
                [i + 0.15],
                [g if g is not None else 0.0],
                ls="",
                marker="o" if g is not None else "x",
                color="tab:blue" if g is not None else "tab:red",
                ms=4,
                alpha=0.8,
            )
    ax.plot([], [], ls="", marker="s", color="0.45", label="bias alone")
    ax.plot([], [], ls="", marker="o", color="tab:blue", label="learner, greedy (one per seed)")
    ax.plot([], [], ls="", marker="x", color="tab:red", label="did not reach the goal (at 0)")
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=90, fontsize=6)
    ax.set_ylim(-0.05, 1.1)
    ax.set_ylabel("path efficiency (shortest / driven)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, out)


def benchmark(
    worlds: Sequence[str | Path],
    out: str | Path,
    seeds: int = 3,
    cfg: TrainConfig | None = None,
    first_seed: int = 0,
    executor: Executor | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Every world x seed; writes ``benchmark.md``, ``benchmark.json`` and ``benchmark.png``."""
    out = Path(out)
    cfg = cfg or TrainConfig()
    loaded: list[World] = [load_world(w) for w in worlds]
    seen: dict[str, str] = {}
    for w in loaded:
        if w.name in seen:
            raise ValueError(
                f"{w.path}: name: {w.name!r} is also the name of {seen[w.name]}; expected unique names"
            )
        seen[w.name] = w.path
    jobs = [
        Job(str(Path(w.path).resolve()), seed, str((out / "runs" / w.name / f"seed_{seed}").resolve()), cfg)
        for w in loaded
        for seed in range(first_seed, first_seed + seeds)
    ]
    start = time.perf_counter()
    records = (executor or LocalExecutor()).map(
        run_job, jobs, progress, label=lambda j: f"{Path(j.world_path).stem} seed {j.seed}"
    )
    wall = time.perf_counter() - start
    summary = summarize(records)
    changes = learner_changes(cfg.learner)
    setting = (
        (" with `--no-bias`" if cfg.no_bias else "")
        + (f" with `--learner '{json.dumps(changes)}'`" if changes else "")
        + (f" with `--noise {cfg.noise.value}`" if cfg.noise.value != "none" else "")
    )
    title = (
        f"Benchmark: {len(loaded)} worlds x {seeds} seeds ({first_seed}-{first_seed + seeds - 1}) x "
        f"{cfg.trials} trials{setting}"
    )
    document = {
        "title": title,
        "trials": cfg.trials,
        "seeds": list(range(first_seed, first_seed + seeds)),
        "learner_changes": changes,
        "no_bias": cfg.no_bias,
        "noise": cfg.noise.value,
        "wall_s": wall,
        "summary": summary,
        "records": records,
    }
    write_text(out / "benchmark.json", json.dumps(document, indent=2, allow_nan=False) + "\n")
    write_text(out / "benchmark.md", markdown(summary, records, title) + f"\nWall time: {wall:.0f} s.\n")
    figure(records, out / "benchmark.png", title)
    return document
