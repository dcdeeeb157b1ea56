"""``trc compare``: learning by biasing beside what one would use instead, on the same worlds.

Each method is a small object behind one protocol (``Method``): the bias component alone, the
learner without the bias (zero prototypes), learning by biasing with the defaults and with the
preset ``paper``, PPO and SAC from stable-baselines3 with the same number of trials (episodes)
and with ``factor`` times as many, and residual SAC (a correction to the bias's turn rate). A
trial of an RL baseline is one episode from home, counted exactly.

Every (method, world, seed) is one job and one record, written atomically to
``OUT/records/<method>/<world>/seed_<k>.json`` as it finishes (``<world>`` the world's name as
a directory name, ``trc.experiment.naming``); a job whose record exists is not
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

import json
import math
import statistics
import time
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np
import numpy.typing as npt

from hal import SimConfig, World, load_world
from trc.baselines.sb3 import PPO_ROLLOUT_STEPS
from trc.experiment.atomic import write_text
from trc.experiment.executor import Executor, LocalExecutor
from trc.experiment.naming import run_names, safe
from trc.experiment.progress import Progress
from trc.experiment.records import RECORDS, check_record, read_record, write_record
from trc.experiment.runplace import RunPlace, unpack
from trc.experiment.training import LEGACY_SIM

LAST = 20  # the trials at the end of a run that its late success is taken over
WINDOW = 10  # trials of the running success rate in the figure
BOOTSTRAP_REPS = 2000  # resamples of the confidence intervals
BOOTSTRAP_SEED = 0  # seed of the bootstrap's generator
RECORD_FORMAT = 1


# -- methods -----------------------------------------------------------------------------------------
class Method(Protocol):
    """One way of learning (or not) to reach the goal."""

    @property
    def name(self) -> str: ...

    @property
    def factor(self) -> int:
        """The trial budget as a multiple of the comparison's trials."""
        ...

    def missing(self) -> str | None:
        """Why the method cannot run here (an extra not installed), or ``None``."""
        ...

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        """Train for ``trials`` trials and run greedily from home: the record's figures."""
        ...


@dataclass(frozen=True)
class RunOptions:
    """Settings shared by the methods of a comparison."""

    ppo_envs: int = 1  # PPO's environments, each in a process of its own above 1
    torch_threads: int = 1  # torch's CPU threads per job
    sim: SimConfig = field(default_factory=SimConfig)  # the simulation's physics, for every method


def _counts(outcomes: Iterable[str]) -> dict[str, int]:
    """How many trials ended in each outcome."""
    out: dict[str, int] = {}
    for o in outcomes:
        out[o] = out.get(o, 0) + 1
    return dict(sorted(out.items()))


@dataclass(frozen=True)
class BiasAlone:
    """The bias component alone: ``trials`` trials from home with the training runs' per-trial
    seeds, and its run from home as the greedy one (it has nothing to learn)."""

    name: str = "bias"
    factor: int = 1

    def missing(self) -> str | None:
        return None

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.experiment.robots import sim_factory
        from trc.experiment.training import bias_trial, evaluation_seed, trial_seed
        from trc.method.agent import Agent
        from trc.method.trainer import Outcome
        from trc.worlds.planning import path_efficiency, shortest_path

        with sim_factory(options.sim, seed=seed)(world) as robot:
            agent = Agent(robot, world)
            runs = [bias_trial(agent, world.home, seed=trial_seed(seed, n)) for n in range(1, trials + 1)]
            home = bias_trial(agent, world.home, seed=evaluation_seed(seed, 0))
        shortest = shortest_path(world).length_m
        return {
            "episodes": trials,
            "successes": [int(t.outcome.value == "goal") for t in runs],
            "outcomes": _counts(t.outcome.value for t in runs),
            "steps": sum(t.steps for t in runs),
            "greedy_outcome": home.outcome.value,
            "greedy_path_m": home.path_length_m,
            "greedy_efficiency": path_efficiency(
                shortest, home.path_length_m, reached=home.outcome is Outcome.GOAL
            ),
            "greedy_r": home.total_reinforcement,
            "shortest_m": shortest if math.isfinite(shortest) else None,
        }


@dataclass(frozen=True)
class LearnerMethod:
    """The paper's learner (``trc.experiment.training.train``), with or without the bias."""

    name: str
    preset: str = "{}"  # ``--learner``'s text: a preset's name or JSON changes
    no_bias: bool = False
    factor: int = 1

    def missing(self) -> str | None:
        return None

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.experiment.reproduce import run_seed
        from trc.experiment.training import TrainConfig, success
        from trc.method.learner import learner_config

        cfg = TrainConfig(
            trials=trials,
            seed=seed,
            no_bias=self.no_bias,
            learner=learner_config(self.preset),
            sim=options.sim,
        )
        run = run_seed(world, run_dir, cfg)
        return {
            "episodes": len(run.rows),
            "successes": [int(success(r.outcome)) for r in run.rows],
            "outcomes": _counts(r.outcome for r in run.rows),
            "steps": sum(r.steps for r in run.rows),
            "greedy_outcome": run.greedy_outcome,
            "greedy_path_m": run.greedy_path_m,
            "greedy_efficiency": run.greedy_efficiency,
            "greedy_r": run.greedy_r,
            "shortest_m": run.shortest_m,
        }


@dataclass(frozen=True)
class SB3Method:
    """PPO or SAC from stable-baselines3 (``trc.baselines.sb3``), plain or residual on the bias."""

    algo: str  # "ppo" or "sac"
    factor: int = 1
    residual: bool = False

    @property
    def name(self) -> str:
        base = f"residual-{self.algo}" if self.residual else self.algo
        return base if self.factor == 1 else f"{base}-x{self.factor}"

    def missing(self) -> str | None:
        from trc.baselines.sb3 import available

        return available()

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.baselines.sb3 import BaselineConfig, run_baseline

        cfg = BaselineConfig(
            self.algo,
            trials,
            seed=seed,
            residual=self.residual,
            n_envs=options.ppo_envs if self.algo == "ppo" else 1,
            torch_threads=options.torch_threads,
            sim=options.sim,
        )
        result = run_baseline(world, cfg)
        g = result.greedy
        return {
            "episodes": len(result.episodes),
            "successes": [int(e["outcome"] == "goal") for e in result.episodes],
            "outcomes": _counts(e["outcome"] for e in result.episodes),
            "steps": result.env_steps,
            "updates": result.updates,
            "greedy_outcome": g["outcome"],
            "greedy_path_m": g["path_length_m"],
            "greedy_efficiency": g["path_efficiency"],
            "greedy_r": g["total_reinforcement"],
            "shortest_m": g["shortest_path_m"],
        }


LEARNERS: tuple[Method, ...] = (
    BiasAlone(),
    LearnerMethod("learner-no-bias", no_bias=True),
    LearnerMethod("biasing"),
    LearnerMethod("biasing-paper", preset="paper"),
)
METHOD_NAMES = ("bias", "learner-no-bias", "biasing", "biasing-paper", "ppo", "sac", "residual-sac")


def methods(names: Sequence[str] = METHOD_NAMES, factors: Sequence[int] = (1, 20)) -> list[Method]:
    """The methods named, in the table's order; PPO and SAC once per budget factor."""
    unknown = [n for n in names if n not in METHOD_NAMES]
    if unknown:
        raise ValueError(f"--methods: {unknown[0]}: expected one of {', '.join(METHOD_NAMES)}")
    bad = [f for f in factors if isinstance(f, bool) or not isinstance(f, int) or f < 1]
    if bad or not factors:
        raise ValueError(f"--budget-factor: expected integers >= 1, got {list(factors)}")
    out: list[Method] = [m for m in LEARNERS if m.name in names]
    for algo in ("ppo", "sac"):
        if algo in names:
            out += [SB3Method(algo, f) for f in sorted(set(factors))]
    if "residual-sac" in names:
        out.append(SB3Method("sac", residual=True))
    return out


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
    budget = job.trials * job.method.factor
    start = time.perf_counter()
    with job.place.directory() as run_dir:
        figures = job.method.run(world, job.seed, budget, run_dir, job.options)
        wall = time.perf_counter() - start
        where = job.place.where(run_dir)
        archive = job.place.pack(run_dir) if run_dir.exists() else None
    successes = figures["successes"]
    window = successes[-LAST:]
    first = next((k + 1 for k, s in enumerate(successes) if s), None)
    record = {
        "format": RECORD_FORMAT,
        "method": job.method.name,
        "world": world.name,
        "path": world.path,
        "world_sha256": world.digest(),
        "seed": job.seed,
        "trials": job.trials,
        "sim": job.options.sim.physics(),
        "budget": budget,
        "first_success": first,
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


# -- aggregation -----------------------------------------------------------------------------------------
def iqm(values: npt.ArrayLike) -> float:
    """The interquartile mean: the mean of the middle half (25 % cut off each end, as
    ``scipy.stats.trim_mean(x, 0.25)`` and rliable's ``aggregate_iqm``)."""
    x = np.sort(np.asarray(values, dtype=float).ravel())
    cut = int(0.25 * len(x))
    return float(x[cut : len(x) - cut].mean())


def bootstrap_iqm(
    groups: Sequence[Sequence[float]],
    reps: int = BOOTSTRAP_REPS,
    seed: int = BOOTSTRAP_SEED,
    size: float = 0.95,
) -> tuple[float, float, float]:
    """The IQM of all values and its percentile confidence interval under a stratified bootstrap:
    each resample draws, within every group (world), as many runs as it has, with replacement."""
    rng = np.random.default_rng(seed)
    arrays = [np.asarray(g, dtype=float) for g in groups if len(g)]
    if not arrays:
        return math.nan, math.nan, math.nan
    resampled = np.concatenate([a[rng.integers(0, len(a), size=(reps, len(a)))] for a in arrays], axis=1)
    resampled.sort(axis=1)
    n = resampled.shape[1]
    cut = int(0.25 * n)
    stats = resampled[:, cut : n - cut].mean(axis=1)
    alpha = (1 - size) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha])
    return iqm(np.concatenate(arrays)), float(lo), float(hi)


def rliable_iqm(
    groups: Sequence[Sequence[float]],
    reps: int = BOOTSTRAP_REPS,
    seed: int = BOOTSTRAP_SEED,
    size: float = 0.95,
) -> tuple[float, float, float] | None:
    """rliable's IQM and stratified-bootstrap interval over a runs x worlds matrix, or ``None``
    where rliable is not installed or the worlds have unequal numbers of runs. rliable takes a
    seeded ``numpy.random.RandomState`` (its API has no Generator)."""
    sizes = {len(g) for g in groups}
    if len(sizes) != 1 or 0 in sizes:
        return None
    try:
        from rliable import library as rly
        from rliable import metrics
    except Exception:  # not installed, or its dependencies do not import
        return None
    scores = np.array([list(g) for g in groups], dtype=float).T  # (runs, worlds)
    with warnings.catch_warnings():  # arch's note that rliable's random_state keyword is deprecated
        warnings.simplefilter("ignore", FutureWarning)
        point, interval = rly.get_interval_estimates(
            {"m": scores},
            lambda x: np.array([metrics.aggregate_iqm(x)]),
            reps=reps,
            confidence_interval_size=size,
            random_state=np.random.RandomState(seed),
        )
    return float(point["m"][0]), float(interval["m"][0, 0]), float(interval["m"][1, 0])


def interval(groups: Sequence[Sequence[float]]) -> dict[str, Any]:
    """IQM with its 95 % interval: rliable's where it can, else the numpy bootstrap."""
    est = rliable_iqm(groups)
    how = "rliable"
    if est is None:
        est, how = bootstrap_iqm(groups), "numpy"
    point, lo, hi = est
    return {"iqm": point, "low": lo, "high": hi, "method": how}


def _median(values: Sequence[float | None]) -> float | None:
    vs = [v for v in values if v is not None]
    return statistics.median(vs) if vs else None


def _quartiles(values: Sequence[float | None]) -> tuple[float, float] | None:
    vs = [v for v in values if v is not None]
    if not vs:
        return None
    q1, q3 = np.quantile(vs, [0.25, 0.75])
    return float(q1), float(q3)


def greedy_score(record: dict[str, Any]) -> float:
    """The greedy path efficiency, 0 where the greedy run did not reach the goal."""
    e = record["greedy_efficiency"]
    return float(e) if e is not None else 0.0


def per_world(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One method's figures in one world, over its seeds."""
    firsts = [None if r["first_success"] is None else float(r["first_success"]) for r in records]
    return {
        "seeds": len(records),
        "budget": records[0]["budget"],
        "first_success": _median(firsts),
        "first_success_iqr": _quartiles(firsts),
        "never": sum(f is None for f in firsts),
        "success_last": statistics.mean(r["success_last"] for r in records),
        "greedy_reached": sum(r["greedy_outcome"] == "goal" for r in records),
        "greedy_efficiency": _median([r["greedy_efficiency"] for r in records]),
        "steps": _median([r["steps"] for r in records]),
        "wall_s": _median([r["wall_s"] for r in records]),
    }


def _grouped(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """method -> world -> records (by seed)."""
    out: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for r in records:
        out.setdefault(r["method"], {}).setdefault(r["world"], []).append(r)
    for worlds in out.values():
        for rs in worlds.values():
            rs.sort(key=lambda r: r["seed"])
    return out


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per method: per world figures, and the aggregate over its worlds and seeds."""
    summary: dict[str, Any] = {}
    for method, worlds in _grouped(records).items():
        runs = [r for rs in worlds.values() for r in rs]
        summary[method] = {
            "worlds": {w: per_world(rs) for w, rs in worlds.items()},
            "runs": len(runs),
            "ever_reached": sum(r["first_success"] is not None for r in runs),
            "first_success": _median([r["first_success"] for r in runs]),
            "success_last": interval([[r["success_last"] for r in rs] for rs in worlds.values()]),
            "greedy_score": interval([[greedy_score(r) for r in rs] for rs in worlds.values()]),
        }
    return summary


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _ci(est: dict[str, Any]) -> str:
    return f"{_fmt(est['iqm'])} [{_fmt(est['low'])}, {_fmt(est['high'])}]"


def markdown(summary: dict[str, Any], order: Sequence[str], title: str, notes: Sequence[str] = ()) -> str:
    """The comparison's tables: the aggregate per method, then per world and method."""
    names = [m for m in order if m in summary] + [m for m in summary if m not in order]
    lines = [f"# {title}", ""]
    lines += [f"- {n}" for n in notes]
    if notes:
        lines.append("")
    lines += [
        f"Aggregates over all worlds and seeds: interquartile mean with a 95 % stratified bootstrap "
        f"interval ({BOOTSTRAP_REPS} resamples). Greedy score: the greedy path efficiency from home, "
        "0 where the greedy run fails.",
        "",
        f"| method | runs | ever reached the goal | first success (median) | success, last {LAST} trials "
        "(IQM [95 % CI]) | greedy score (IQM [95 % CI]) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in names:
        s = summary[m]
        lines.append(
            f"| {m} | {s['runs']} | {s['ever_reached']}/{s['runs']} | {_fmt(s['first_success'])} "
            f"| {_ci(s['success_last'])} | {_ci(s['greedy_score'])} |"
        )
    lines += [
        "",
        "Per world (over its seeds; first success: the median and interquartile range of the seeds "
        "that reached the goal, and how many never did; efficiency: shortest / driven path length):",
        "",
        "| world | method | trials | first success [IQR] (never) | success last 20 (mean) | greedy reached "
        "| greedy efficiency (median) | env steps (median) | wall [s] (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    worlds = list(dict.fromkeys(w for m in names for w in summary[m]["worlds"]))
    for w in worlds:
        for m in names:
            f = summary[m]["worlds"].get(w)
            if f is None:
                continue
            iqr = f["first_success_iqr"]
            first = "-" if iqr is None else f"{_fmt(f['first_success'], 1)} [{iqr[0]:.1f}, {iqr[1]:.1f}]"
            lines.append(
                f"| {w} | {m} | {f['budget']} | {first} ({f['never']}/{f['seeds']}) "
                f"| {_fmt(f['success_last'])} "
                f"| {f['greedy_reached']}/{f['seeds']} | {_fmt(f['greedy_efficiency'])} "
                f"| {_fmt(f['steps'], 0)} | {_fmt(f['wall_s'], 0)} |"
            )
    return "\n".join(lines) + "\n"


def success_curve(successes: Sequence[int], window: int = WINDOW) -> npt.NDArray[np.float64]:
    """The running success rate over the last ``window`` trials (fewer at the start), per trial."""
    s = np.cumsum(np.asarray(successes, dtype=float))
    n = np.arange(1, len(s) + 1)
    lo = np.maximum(n - window, 0)
    before = np.concatenate([[0.0], s])[lo]
    return (s - before) / (n - lo)


def figure(records: Sequence[dict[str, Any]], order: Sequence[str], out: Path, title: str) -> Path:
    """Success rate against trials, per method: the mean over its runs (worlds x seeds) and a 95 %
    bootstrap band of that mean."""
    from trc.experiment.plotting import plt, save_figure

    grouped = _grouped(records)
    names = list(dict.fromkeys([m for m in order if m in grouped] + list(grouped)))
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    styles = ("-", "--", "-.", ":")
    fig, ax = plt.subplots(figsize=(9.0, 4.5))
    longest = 1
    for k, m in enumerate(names):
        runs = [r for rs in grouped[m].values() for r in rs]
        n = min(len(r["successes"]) for r in runs)
        if n == 0:
            continue
        curves = np.array([success_curve(r["successes"])[:n] for r in runs])  # (runs, trials)
        mean = curves.mean(axis=0)
        picks = rng.integers(0, len(curves), size=(500, len(curves)))
        lo, hi = np.quantile(curves[picks].mean(axis=1), [0.025, 0.975], axis=0)
        x = np.arange(1, n + 1)
        color = f"C{k % 10}"
        ax.plot(x, mean, color=color, ls=styles[k % len(styles)], lw=1.6, label=f"{m} ({len(runs)} runs)")
        ax.fill_between(x, lo, hi, color=color, alpha=0.2, lw=0)
        longest = max(longest, n)
    if longest > 100:
        ax.set_xscale("log")
    ax.set_xlim(1, max(longest, 2))  # one trial: a span to draw it in
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("trial (episode from home)")
    ax.set_ylabel(f"success rate (last {WINDOW} trials)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return save_figure(fig, out)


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
    ``compare.png`` over every record in ``out``. ``progress``: a stream for a progress bar;
    ``keep_runs``: see ``trc.experiment.runplace.RunPlace``.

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
    for r in existing:
        path = record_path(out, r["method"], safe(r["world"]), r["seed"])
        expected: dict[str, Any] = {"trials": trials, "sim": options.sim.physics()}
        if r["world"] in digests:
            expected["world_sha256"] = digests[r["world"]]
        check_record(path, {"sim": LEGACY_SIM.physics(), **r}, expected, "this comparison")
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
    title = (
        f"Comparison: {len({r['world'] for r in records})} worlds, seeds "
        f"{', '.join(str(s) for s in sorted({r['seed'] for r in records}))}, {trials} trials"
    )
    notes.append(
        "RL baselines: an episode is one trial from home; SB3's default hyperparameters, PPO "
        f"updating every {PPO_ROLLOUT_STEPS} steps; torch "
        f"{options.torch_threads} CPU thread(s) per job (see trc.baselines.sb3 on determinism)"
    )
    document = {
        "title": title,
        "trials": trials,
        "notes": notes,
        "wall_s": wall,
        "jobs_run": len(jobs),
        "summary": summary,
        "records": records,
    }
    write_text(out / "compare.json", json.dumps(document, indent=1, allow_nan=False) + "\n")
    total = sum(r["wall_s"] for r in records)
    footer = (
        f"\nWall time: {total:.0f} s over the {len(records)} records' runs; this invocation ran "
        f"{len(jobs)} of them in {wall:.0f} s.\n"
    )
    write_text(out / "compare.md", markdown(summary, order, title, notes) + footer)
    figure(records, order, out / "compare.png", title)
    return document


__all__ = [
    "BiasAlone",
    "CompareJob",
    "LearnerMethod",
    "Method",
    "RunOptions",
    "SB3Method",
    "compare",
    "methods",
]
