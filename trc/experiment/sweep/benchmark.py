"""The benchmark: the bias alone and the learner on a suite of worlds, several seeds each.

For every world and seed: a training run of the learner (``trc.experiment.run.training.train``,
in ``OUT/runs/<world>/seed_<k>``, ``<world>`` the world's name as a directory name,
``trc.experiment.sweep.naming``), then from home the learner greedily and the bias alone, both
with the run's trainer and bias settings, each against the shortest path (``trc.worlds.planning``):
``trc.experiment.run.seed.run_seed``. Each run's record is kept in ``OUT/records`` as it ends, so
an interrupted benchmark resumes (``trc.experiment.sweep.records``). The records are aggregated
over the worlds the bias alone reaches (on at least half of the world's seeds; ``bias_reaches``)
and over those it does not.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shlex
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hal import SimConfig, World, load_world
from hal.world import recorded_path
from trc.envs.steady import STEADY_SHARE
from trc.experiment.atomic import write_text
from trc.experiment.progress import Progress
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.files import first_success, success
from trc.experiment.run.robots import sim_flags
from trc.experiment.run.seed import run_seed
from trc.experiment.stats import LATE_TRIALS, bounded_median, fmt, fmt_bounded, late, median, share
from trc.experiment.sweep.executor import Executor, LocalExecutor
from trc.experiment.sweep.naming import run_names
from trc.experiment.sweep.placement import RunPlace, relative_run_dirs
from trc.experiment.sweep.records import RECORDS, run_recorded
from trc.experiment.sweep.reproduce import learner_changes
from trc.method.map.biases import bias_name, map_settings_changed
from trc.worlds.difficulty import difficulty
from trc.worlds.generate import kind_of

# a run is steady at its end where its late trials are a steady success (trc.envs.steady's one
# rule, a window of them with this share at the goal): the tables' key "steady"; the comparison
# counts the trials to the first such window
CONSISTENT = STEADY_SHARE
LAST = LATE_TRIALS  # a run's late trials, which its late figures are taken over


RECORD_FORMAT = 1  # the records in OUT/records/<world>/seed_<k>.json


@dataclass(frozen=True)
class Job:
    """One training run of the benchmark: the world itself (a worker reads no file), its seed,
    the settings and where its run directory goes."""

    world: World
    seed: int
    place: RunPlace
    cfg: TrainConfig = field(default_factory=TrainConfig)


def run_job(job: Job) -> tuple[dict[str, Any], bytes | None]:
    """Train, then run greedily and the bias alone from home (``trc.experiment.run.seed.run_seed``):
    the record, and the run directory where it comes back to the driver (``RunPlace.pack``)."""
    world = job.world
    cfg = dataclasses.replace(job.cfg, seed=job.seed)
    start = time.perf_counter()
    with job.place.directory() as directory:
        run = run_seed(world, directory, cfg)
        wall = time.perf_counter() - start
        where = job.place.where(directory)
        archive = job.place.pack(directory)
    diff = difficulty(world)
    rows = run.rows
    window = late(rows)
    record = {
        "format": RECORD_FORMAT,
        "world": world.name,
        "path": recorded_path(world.path, Path.cwd()),
        "world_sha256": world.digest(),
        "kind": kind_of(world),
        "seed": job.seed,
        "trials": len(rows),
        "settings": cfg.settings(),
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
        "run_dir": where,
    }
    return record, archive


def _first_or_budget(record: dict[str, Any]) -> float:
    """The trial of a run's first success, or its trials where it never got there (infinite where
    the record does not say how many it had)."""
    if record["first_success"] is not None:
        return float(record["first_success"])
    return float(record.get("trials", math.inf))


def aggregate(records: Sequence[dict[str, Any]], consistent: float = CONSISTENT) -> dict[str, Any]:
    """Figures over a group of records (runs); "steady": the share of runs whose late success is
    at least ``consistent``."""
    return {
        "worlds": len({r["world"] for r in records}),
        "runs": len(records),
        "steady": share([r["success_last"] >= consistent for r in records]),
        "ever_reached": share([r["first_success"] is not None for r in records]),
        # over every run, one that never reached the goal at its run's length (a bound where such
        # runs reach the middle); beside it the median of those that got there
        "first_success_all": bounded_median(
            [_first_or_budget(r) for r in records], [r["first_success"] is None for r in records]
        ),
        "first_success": median([r["first_success"] for r in records]),
        "success_last": median([r["success_last"] for r in records]),
        "bias_calls_last": median([r["bias_calls_last"] for r in records]),
        "greedy_reached": share([success(r["greedy_outcome"]) for r in records]),
        "greedy_efficiency": median([r["greedy_efficiency"] for r in records]),
        "bias_efficiency": median([r["bias_efficiency"] for r in records]),
    }


def bias_shares(records: Sequence[dict[str, Any]]) -> dict[str, tuple[int, int]]:
    """Per world: (seeds on which the bias alone reached the goal from home, seeds)."""
    out: dict[str, tuple[int, int]] = {}
    for r in records:
        hits, n = out.get(r["world"], (0, 0))
        out[r["world"]] = (hits + success(r["bias_outcome"]), n + 1)
    return out


def bias_reaches(records: Sequence[dict[str, Any]]) -> set[str]:
    """The worlds the bias reaches: where the bias alone reaches the goal from home on at least
    half of the world's seeds (with sensor noise it may differ between seeds)."""
    return {w for w, (hits, n) in bias_shares(records).items() if 2 * hits >= n}


def summarize(records: Sequence[dict[str, Any]], consistent: float = CONSISTENT) -> dict[str, Any]:
    """The suite's figures: over the runs in the worlds the bias reaches (``bias_reaches``: all
    seeds of such a world), over those in the other worlds, and over all; and the share of worlds
    the bias reaches."""
    bias_worlds = bias_reaches(records)
    reached = [r for r in records if r["world"] in bias_worlds]
    missed = [r for r in records if r["world"] not in bias_worlds]
    worlds = {r["world"] for r in records}
    return {
        "bias_reaches_worlds": len(bias_worlds) / len(worlds) if worlds else None,
        "bias_reached": aggregate(reached, consistent),
        "bias_missed": aggregate(missed, consistent),
        "all": aggregate(records, consistent),
    }


def window_of(records: Sequence[dict[str, Any]]) -> int:
    """The trials the late figures were taken over: ``LAST``, or all of a shorter run's."""
    return min([LAST, *(r["trials"] for r in records if "trials" in r)])


def aggregate_rows(last: int = LAST) -> tuple[tuple[str, str, int], ...]:
    """The aggregate table's rows: key, name, decimals (0 for counts, 1 for medians of trial
    numbers, which may end in .5, 2 for shares, rates and efficiencies)."""
    return (
        ("worlds", "worlds", 0),
        ("runs", "runs (worlds x seeds)", 0),
        ("steady", f"runs steady at the end (>= {CONSISTENT:.0%} of the last {last} trials at the goal)", 2),
        ("ever_reached", "runs that ever reached the goal", 2),
        (
            "first_success_all",
            "trial of first success (median of all runs, a never at its trials; >=: a bound)",
            1,
        ),
        ("first_success", "trial of first success (median of the runs that reached it)", 1),
        ("success_last", f"success over the last {last} trials (median)", 2),
        ("bias_calls_last", f"bias calls per trial over the last {last} (median)", 2),
        ("greedy_reached", "greedy run from home reaches the goal", 2),
        ("greedy_efficiency", "greedy path efficiency (median of the runs that reached it)", 2),
        ("bias_efficiency", "the bias alone: path efficiency (median where it reaches)", 2),
    )


def markdown(summary: dict[str, Any], records: Sequence[dict[str, Any]], title: str) -> str:
    """The benchmark's table: the aggregate, then one row per world (medians over its seeds)."""
    s = summary
    last = window_of(records)
    shares = bias_shares(records)
    reached = bias_reaches(records)
    lines = [
        f"# {title}",
        "",
        f"The bias alone reaches the goal from home in {fmt(s['bias_reaches_worlds'])} of the worlds "
        f"({len(reached)} of {len(shares)}). A world counts as one the bias reaches when the bias "
        "alone reaches the goal from home on at least half of its seeds; all its runs are in that "
        "group.",
        "",
        "| figure | worlds the bias reaches | worlds the bias does not reach | all |",
        "| --- | --- | --- | --- |",
    ]
    for key, name, digits in aggregate_rows(last):
        cells = (
            fmt_bounded(s[group].get(key), digits) if key.endswith("_all") else fmt(s[group][key], digits)
            for group in ("bias_reached", "bias_missed", "all")
        )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Per world (over its seeds: medians, and how many seeds of all; bias alone: the seeds on "
        "which it reached the goal from home; efficiency = shortest / driven path length):",
        "",
        "| world | kind | shortest [m] | bias alone | bias efficiency | first success | steady at the end "
        f"| success last {last} | bias calls last {last} | greedy reached | greedy efficiency |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    by_world: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_world.setdefault(r["world"], []).append(r)
    for name, rs in by_world.items():
        a = aggregate(rs)
        k = len(rs)
        hits, _ = shares[name]
        lines.append(
            f"| {name} | {rs[0]['kind']} | {fmt(rs[0]['shortest_m'])} | goal {hits}/{k} "
            f"| {fmt(a['bias_efficiency'])} | {fmt(a['first_success'], 1)} "
            f"| {sum(r['success_last'] >= CONSISTENT for r in rs)}/{k} | {fmt(a['success_last'])} "
            f"| {fmt(a['bias_calls_last'])} | {sum(success(r['greedy_outcome']) for r in rs)}/{k} "
            f"| {fmt(a['greedy_efficiency'])} |"
        )
    return "\n".join(lines) + "\n"


def figure(records: Sequence[dict[str, Any]], out: Path, title: str) -> Path:
    """Per world: the bias's path efficiencies beside the learner's greedy ones (one mark per
    seed each), failures at 0; the worlds the bias reaches (``bias_reaches``) shaded."""
    from trc.experiment.run.figures import save_figure
    from trc.worlds.drawing import plt

    names = list(dict.fromkeys(r["world"] for r in records))
    reached = bias_reaches(records)
    fig, ax = plt.subplots(figsize=(max(7.0, 0.22 * len(names) + 2), 4.2))
    for i, name in enumerate(names):
        if name in reached:
            ax.axvspan(i - 0.5, i + 0.5, color="tab:green", alpha=0.08, lw=0)
        for r in (r for r in records if r["world"] == name):
            b = r["bias_efficiency"]
            ax.plot(
                [i - 0.15],
                [b if b is not None else 0.0],
                ls="",
                marker="s" if b is not None else "x",
                color="0.45",
                ms=5,
                alpha=0.8,
            )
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
    ax.plot([], [], ls="", marker="s", color="0.45", label="bias alone (one per seed)")
    ax.plot([], [], ls="", marker="x", color="0.45", label="bias alone did not reach the goal (at 0)")
    ax.plot([], [], ls="", marker="o", color="tab:blue", label="learner, greedy (one per seed)")
    ax.plot([], [], ls="", marker="x", color="tab:red", label="learner did not reach the goal (at 0)")
    ax.fill_between(
        [],
        [],
        color="tab:green",
        alpha=0.15,
        lw=0,
        label="a world the bias reaches (on at least half of its seeds)",
    )
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=90, fontsize=6)
    ax.set_xlim(-0.5, len(names) - 0.5)
    ax.set_ylim(-0.05, 1.1)
    ax.set_ylabel("path efficiency (shortest / driven)")
    ax.set_title(title, fontsize=9)
    # beside the axes, where it hides no mark (inside, a corner held the crosses of failures at 0)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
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
    keep_runs: bool = False,
) -> dict[str, Any]:
    """Every world x seed; writes ``benchmark.md``, ``benchmark.json`` and ``benchmark.png``.

    Each run's record is written to ``OUT/records/<world>/seed_<k>.json`` as it ends, and a run
    whose record exists is not run again (a record of other trials, another world file's task or
    other settings is refused: ``trc.experiment.sweep.records``). Run directories are
    ``OUT/runs/<world>/seed_<k>``; on an executor whose jobs do not share this machine's files,
    they come back with the records (``keep_runs``) or stay on the nodes (``RunPlace``).
    """
    out = Path(out)
    cfg = cfg or TrainConfig()
    executor = executor or LocalExecutor()
    loaded: list[World] = [load_world(w) for w in worlds]
    dirs = run_names(loaded)
    jobs, paths = [], []
    for w, d in zip(loaded, dirs, strict=True):
        for seed in range(first_seed, first_seed + seeds):
            place = RunPlace.at(out / "runs" / d / f"seed_{seed}", executor.shares_files, keep_runs)
            jobs.append(Job(w, seed, place, cfg))
            paths.append(out / RECORDS / d / f"seed_{seed}.json")
    start = time.perf_counter()
    records, ran = run_recorded(
        executor,
        run_job,
        jobs,
        paths,
        lambda job: {
            "trials": cfg.trials,
            "world_sha256": job.world.digest(),
            "settings": dataclasses.replace(cfg, seed=job.seed).settings(),
        },
        RECORD_FORMAT,
        "this benchmark",
        progress,
        label=lambda j: f"{j.world.name} seed {j.seed}",
    )
    wall = time.perf_counter() - start
    summary = summarize(records)
    changes = learner_changes(cfg.learner)
    bias = bias_name(cfg.bias)
    map_changes = {} if cfg.bias.map is None else map_settings_changed(cfg.bias.map)
    setting = (
        (" with `--no-bias`" if cfg.no_bias else "")
        + (f" with `--bias {bias}`" if not cfg.no_bias else "")
        + (f" with `--map '{json.dumps(map_changes)}'`" if map_changes and not cfg.no_bias else "")
        + (f" with `--learner '{json.dumps(changes)}'`" if changes else "")
        + (f" with `--noise {cfg.noise.value}`" if cfg.noise.value != "none" else "")
        + (f" with `{shlex.join(flags)}`" if (flags := sim_flags(cfg.sim, SimConfig())) else "")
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
        "bias": bias,
        "map_changes": map_changes,
        "no_bias": cfg.no_bias,
        "noise": cfg.noise.value,
        "sim": cfg.sim.physics(),
        "wall_s": wall,
        "jobs_run": ran,
        "summary": summary,
        "records": relative_run_dirs(records, Path.cwd()),
    }
    write_text(out / "benchmark.json", json.dumps(document, indent=2, allow_nan=False) + "\n")
    write_text(out / "benchmark.md", markdown(summary, records, title) + f"\nWall time: {wall:.0f} s.\n")
    figure(records, out / "benchmark.png", title)
    return document
