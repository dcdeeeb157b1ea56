"""``trc compare``: learning by biasing beside what one would use instead, on the same worlds.

Each method is a small object behind one protocol (``Method``): the bias component alone, the
learner without the bias (zero prototypes), learning by biasing with the paper's bias (the
learner's defaults, and the preset ``paper``) and with the map bias, PPO, SAC and TD3 from
stable-baselines3 with the same number of trials (episodes) and with ``factor`` times as many,
and residual SAC (a correction to the bias's turn rate). A trial of an RL baseline is one episode
from home, counted exactly.

Every (method, world, seed) is one job and one record, written atomically to
``OUT/records/<method>/<world>/seed_<k>.json`` as it finishes (``<world>`` the world's name as
a directory name, ``trc.experiment.sweep.naming``); a job whose record exists is not
run again, so an interrupted comparison resumes (a learner's run directory resumes within the job
too; an RL baseline's job starts afresh). The tables cover every record in ``OUT``, so a
comparison can be extended by later runs into the same directory (e.g. the 20-times budgets on
some worlds only), all with the same trial budget.

Figures per method and world: trials to the first success (median and interquartile range over
the seeds that reached the goal), success over the last 20 trials, the greedy path efficiency
from home (shortest / driven length, ``trc.worlds.planning``), environment steps and wall time.
Aggregates over all worlds and seeds: the interquartile mean (IQM) with a 95 % stratified
bootstrap confidence interval (rliable where installed, else the same bootstrap in numpy with a
seeded Generator) of the success over the last 20 trials and of the greedy score (the greedy
efficiency, 0 where the greedy run fails).
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from hal import World, load_world
from hal.world import recorded_path
from trc.envs.steady import first_steady
from trc.experiment.atomic import write_text
from trc.experiment.compare.figure import figure
from trc.experiment.compare.methods import Method, RunOptions, SB3Method, bias_of, method_named, methods
from trc.experiment.compare.report import markdown
from trc.experiment.compare.summary import not_made, ours_of, ratios, run_costs, summarize
from trc.experiment.progress import Progress
from trc.experiment.run.info import UNRECORDED_SIM
from trc.experiment.stats import late
from trc.experiment.sweep.executor import Executor, LocalExecutor
from trc.experiment.sweep.naming import run_names, safe
from trc.experiment.sweep.placement import RunPlace, relative_run_dirs, unpack
from trc.experiment.sweep.records import RECORDS, check_record, read_record, write_record
from trc.method.bias import BiasConfig
from trc.method.map.biases import bias_name

RECORD_FORMAT = 1


# -- jobs and records ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class CompareJob:
    """One (method, world, seed) of a comparison: the world itself (a worker reads no file), and
    where its run directory goes."""

    method: Method
    world: World
    seed: int
    trials: int  # the comparison's trials; the method trains ``trials * method.factor``
    place: RunPlace
    options: RunOptions = RunOptions()


def record_path(out: Path, method: str, world: str, seed: int) -> Path:
    return out / RECORDS / method / world / f"seed_{seed}.json"


def run_job(job: CompareJob) -> tuple[dict[str, Any], bytes | None]:
    """One record: the method's figures with its name, world, seed, budget and wall time; and
    the run directory where it comes back to the driver (``RunPlace.pack``)."""
    world = job.world
    budget = job.options.cap if job.options.until_steady else job.trials * job.method.factor
    start = time.perf_counter()
    with job.place.directory() as run_dir:
        figures = job.method.run(world, job.seed, budget, run_dir, job.options)
        wall = time.perf_counter() - start
        where = job.place.where(run_dir)
        archive = job.place.pack(run_dir) if run_dir.exists() else None
    successes = figures["successes"]
    window = late(successes)
    first = next((k + 1 for k, s in enumerate(successes) if s), None)
    bias = bias_of(job.method, job.options)
    record = {
        "format": RECORD_FORMAT,
        "method": job.method.name,
        "world": world.name,
        "path": recorded_path(world.path, Path.cwd()),
        "world_sha256": world.digest(),
        "seed": job.seed,
        "trials": job.trials,
        "sim": job.options.sim.physics(),
        "bias": bias_name(bias),
        "bias_settings": dataclasses.asdict(bias),
        "budget": budget,
        "until_steady": job.options.until_steady,
        "first_success": first,
        "steady_at": first_steady(successes),
        "success_last": sum(window) / len(window) if window else 0.0,
        **figures,
        "wall_s": wall,
        "run_dir": where,
    }
    return record, archive


def read_records(out: Path) -> list[dict[str, Any]]:
    """Every record under ``OUT/records``; a damaged one, or one that is no record, is a one-line
    error naming it."""
    records = []
    for path in sorted((out / RECORDS).glob("*/*/seed_*.json")):
        record = read_record(path, RECORD_FORMAT)
        for key in ("method", "world", "seed", "trials"):
            if key not in record:
                raise ValueError(f"{path}: {key}: missing; remove the record to run its job again")
        records.append(record)
    return records


# -- the comparison ----------------------------------------------------------------------------------
def compare(
    worlds: Sequence[str | Path],
    out: str | Path,
    seeds: int = 3,
    trials: int = 50,
    chosen: Sequence[Method] | None = None,
    first_seed: int = 0,
    executor: Executor | None = None,
    options: RunOptions | None = None,
    progress: TextIO | None = None,
    keep_runs: bool = False,
) -> dict[str, Any]:
    """Run the jobs whose records are missing; write ``compare.md``, ``compare.json`` and
    ``compare.png`` over every record in ``out``. ``options``: how each run is made, default
    ``RunOptions()`` (the dynamic mode; ``trc compare`` gives the kinematic one unless told
    ``--physics dynamic``); ``progress``: a stream for a progress bar; ``keep_runs``: see
    ``trc.experiment.sweep.placement.RunPlace``.

    A record of other trials or another physics, or of a world of this comparison whose task has
    changed since (``World.digest``), is refused with one line naming it."""
    options = options or RunOptions()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: --out: expected a directory, got a file")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"compare: --trials: expected an integer >= 1, got {trials!r}")
    if seeds < 1:
        raise ValueError(f"compare: --seeds: expected >= 1, got {seeds}")
    loaded = [load_world(w) for w in worlds]
    dirs = run_names(loaded)
    existing = read_records(out)
    digests = {w.name: w.digest() for w in loaded}
    paper_bias = dataclasses.asdict(BiasConfig())  # what a record made before bias_settings had
    for r in existing:
        path = record_path(out, r["method"], safe(r["world"]), r["seed"])
        named = method_named(r["method"])
        bias = options.bias if named is None else bias_of(named, options)
        expected: dict[str, Any] = {
            "trials": trials,
            "sim": options.sim.physics(),
            "bias": bias_name(bias),
            "bias_settings": dataclasses.asdict(bias),
            "until_steady": options.until_steady,
        }
        if options.until_steady:
            expected["budget"] = options.cap
        if r["world"] in digests:
            expected["world_sha256"] = digests[r["world"]]
        if "updates" in r:  # an RL baseline's: its hyperparameters and its reward
            expected.update(settings=options.settings, reward="navigation")
            if isinstance(named, SB3Method):
                expected["hyperparameters"] = named.hyperparameters(options)
        # records made before these were recorded: the 240 Hz physics, the paper's bias, a fixed
        # budget, and for the RL baselines SB3's defaults on the paper's reward
        # (the paper's bias has not changed; a map's settings unrecorded were other defaults)
        legacy = {
            "sim": UNRECORDED_SIM.physics(),
            "bias": "fuzzy",
            "bias_settings": paper_bias if r.get("bias", "fuzzy") == "fuzzy" else "unrecorded",
            "until_steady": False,
            "settings": "sb3",
            "reward": "paper",
            "hyperparameters": "unrecorded",
        }
        check_record(path, {**legacy, **r}, expected, "this comparison")
    chosen = list(chosen if chosen is not None else methods())
    notes: list[str] = []
    runnable: list[Method] = []
    for m in chosen:
        why = m.missing()
        if why is None:
            runnable.append(m)
        else:
            notes.append(f"skipped {m.name}: {why}")
    executor = executor or LocalExecutor()
    done = {(r["method"], r["world"], r["seed"]) for r in existing}
    jobs, paths = [], []
    for w, d in zip(loaded, dirs, strict=True):
        for m in runnable:
            for seed in range(first_seed, first_seed + seeds):
                if (m.name, w.name, seed) in done:
                    continue
                run_dir = out / "runs" / m.name / d / f"seed_{seed}"
                place = RunPlace.at(run_dir, executor.shares_files, keep_runs)
                jobs.append(CompareJob(m, w, seed, trials, place, options))
                paths.append(record_path(out, m.name, d, seed))

    def keep(k: int, result: tuple[dict[str, Any], bytes | None]) -> None:
        record, archive = result
        if archive is not None:
            unpack(archive, jobs[k].place.path)
        write_record(paths[k], record)

    bar = Progress(len(jobs), "run", desc="compare", stream=progress) if progress is not None else None
    start = time.perf_counter()
    try:
        executor.map(
            run_job, jobs, bar, label=lambda j: f"{j.method.name} {j.world.name} seed {j.seed}", done=keep
        )
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    records = read_records(out)
    order = list(dict.fromkeys([m.name for m in chosen] + [m.name for m in methods()]))
    summary = summarize(records)
    ours = ours_of(r["method"] for r in records)
    found = ratios(records, ours)
    missing = not_made(records)
    paid = run_costs(records)
    title = (
        f"Comparison: {len({r['world'] for r in records})} worlds, seeds "
        f"{', '.join(str(s) for s in sorted({r['seed'] for r in records}))}, "
        + (
            f"until the first steady success, {options.cap} trials at most"
            if options.until_steady
            else f"{trials} trials"
        )
    )
    notes.append(
        f"physics: {options.sim.describe()} (hal.simconfig), every method and record: a record of "
        "other physics is refused"
    )
    notes.append(
        "RL baselines: an episode is one trial from home; the navigation reward and observation "
        f"(trc.envs.rewards, trc.envs.observations), {options.settings} hyperparameters "
        f"(trc.baselines.hyperparams); torch {options.torch_threads} CPU thread(s) per job (see "
        "trc.baselines.sb3 on determinism)"
    )
    document = {
        "title": title,
        "trials": trials,
        "notes": notes,
        "wall_s": wall,
        "jobs_run": len(jobs),
        "summary": summary,
        "ratios": found,
        "ratios_against": ours,
        "not_made": missing,
        "runs": paid,
        "records": relative_run_dirs(records, Path.cwd()),
    }
    write_text(out / "compare.json", json.dumps(document, indent=1, allow_nan=False) + "\n")
    total = sum(r["wall_s"] for r in records)
    footer = (
        f"\nWall time: {total:.0f} s over the {len(records)} records' runs; this invocation ran "
        f"{len(jobs)} of them in {wall:.0f} s.\n"
    )
    page = markdown(summary, order, title, notes, found, missing, ours, paid)
    write_text(out / "compare.md", page + footer)
    figure(records, order, out / "compare.png", title)
    return document
