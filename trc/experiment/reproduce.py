"""The paper's experiment over several seeds, and the table that sets it beside the paper."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hal import SimConfig, World, load_world
from trc.envs.steady import STEADY_WINDOW, is_steady
from trc.experiment.atomic import write_text
from trc.experiment.evaluation import evaluate
from trc.experiment.executor import Executor, LocalExecutor
from trc.experiment.records import RECORDS, run_recorded
from trc.experiment.robots import sim_factory
from trc.experiment.runconfig import TrainConfig
from trc.experiment.runfiles import TrialRow, success
from trc.experiment.runplace import RunPlace
from trc.experiment.stats import fmt, late, late_window, median
from trc.experiment.training import train
from trc.method.learner.config import LearnerConfig
from trc.method.learner.presets import PRESETS
from trc.worlds.planning import path_efficiency, shortest_path

SHORTER = 0.99  # a greedy path counts as shorter than the bias's below this fraction of it

PAPER = {
    "first_success": "9",
    "bias_quiet_after": "12",
    "neurons": "saturates (about 130 in Fig. 6)",
    "success_late": "consistent after trial 30 (one dip, at 41)",
    "r_spread_late": "within +-3 (spread <= 6)",
    "bias_calls_late": "practically none (from trial 12)",
    "greedy_vs_bias_path": "shorter, smooth, 'planned-like'",
}


def first_success(rows: list[TrialRow]) -> int | None:
    """Trial of the first success, ``None`` if none."""
    return next((r.trial for r in rows if success(r.outcome)), None)


def bias_quiet_after(rows: list[TrialRow], at_most: int = 1) -> int:
    """The trial after which every trial calls the bias at most ``at_most`` times (0: from the start)."""
    last = 0
    for r in rows:
        if r.bias_calls > at_most:
            last = r.trial
    return last


def final_error(rows: list[TrialRow]) -> float | None:
    """Median over the trials of the final estimation error [m]; ``None`` without the truth."""
    return median([r.final_error_m for r in rows if r.final_error_m is not None and r.outcome != "aborted"])


def success_rate(rows: Sequence[TrialRow]) -> float | None:
    """The share of ``rows`` that reached the goal, ``None`` for none."""
    return sum(success(r.outcome) for r in rows) / len(rows) if rows else None


def r_spread(rows: Sequence[TrialRow]) -> float | None:
    """max - min of R over the successful ones of ``rows``, ``None`` with fewer than two."""
    rs = [r.total_reinforcement for r in rows if success(r.outcome)]
    return max(rs) - min(rs) if len(rs) >= 2 else None


@dataclass
class SeedResult:
    seed: int
    rows: list[TrialRow]
    greedy_outcome: str
    greedy_path_m: float | None  # None where the robot has no truth
    greedy_r: float
    bias_outcome: str
    bias_path_m: float | None
    shortest_m: float | None = None  # the shortest path from home [m]; None where there is none
    greedy_steps: int | None = None  # steps of the greedy run from home
    bias_steps: int | None = None  # steps of the bias's run from home

    @property
    def greedy_efficiency(self) -> float | None:
        """Shortest / driven length of the greedy run from home where it reached the goal."""
        return path_efficiency(self.shortest_m, self.greedy_path_m, reached=success(self.greedy_outcome))

    @property
    def bias_efficiency(self) -> float | None:
        """Shortest / driven length of the bias's run from home where it reached the goal."""
        return path_efficiency(self.shortest_m, self.bias_path_m, reached=success(self.bias_outcome))

    def metrics(self) -> dict[str, Any]:
        window = late(self.rows)
        return {
            "seed": self.seed,
            "first_success": first_success(self.rows),
            "bias_quiet_after": bias_quiet_after(self.rows),
            "neurons": self.rows[-1].neurons,
            "late_window": list(late_window(len(self.rows))),
            "success_late": success_rate(window),
            "r_spread_late": r_spread(window),
            "bias_calls_late": median([r.bias_calls for r in window]),
            "final_error_m": final_error(self.rows),
            "greedy_outcome": self.greedy_outcome,
            "greedy_path_m": self.greedy_path_m,
            "greedy_r": self.greedy_r,
            "greedy_efficiency": self.greedy_efficiency,
            "bias_outcome": self.bias_outcome,
            "bias_path_m": self.bias_path_m,
            "bias_efficiency": self.bias_efficiency,
            "shortest_path_m": self.shortest_m,
        }

    def as_record(self) -> dict[str, Any]:
        """The result as plain data (``from_record`` reads it back)."""
        out = dataclasses.asdict(self)
        out["rows"] = [dataclasses.asdict(r) for r in self.rows]
        return out

    @classmethod
    def from_record(cls, data: dict[str, Any]) -> SeedResult:
        return cls(**{**data, "rows": [TrialRow(**r) for r in data["rows"]]})


RECORD_FORMAT = 1  # the records in OUT/records/seed_<k>.json


@dataclass(frozen=True)
class SeedJob:
    """One seed's run of ``reproduce``: the world itself (a worker reads no file), the settings
    with the seed, and where the run directory goes."""

    world: World
    place: RunPlace
    cfg: TrainConfig


def run_seed_job(job: SeedJob) -> tuple[dict[str, Any], bytes | None]:
    """``run_seed`` of a ``SeedJob``: its record, and the run directory where it comes back to the
    driver (``RunPlace.pack``)."""
    with job.place.directory() as directory:
        result = run_seed(job.world, directory, job.cfg)
        where = job.place.where(directory)
        archive = job.place.pack(directory)
    record = {
        "format": RECORD_FORMAT,
        "world": job.world.name,
        "world_sha256": job.world.digest(),
        "seed": job.cfg.seed,
        "trials": job.cfg.trials,
        "settings": job.cfg.settings(),
        "result": result.as_record(),
        "run_dir": where,
    }
    return record, archive


def run_seed(
    world: World | str | Path, out: str | Path, cfg: TrainConfig, until_steady: bool = False
) -> SeedResult:
    """Train, then evaluate from home: one seed's training run in the simulator (resumed where
    ``out`` holds one), then the learner greedily and the bias alone from home, both with the
    run's trainer and bias settings (``cfg.trainer``, ``cfg.bias``), against the shortest path.
    ``until_steady``: the run stops at its first steady success (``trc.envs.steady.first_steady``),
    ``cfg.trials`` its cap.

    The one run of ``reproduce``, ``trc benchmark`` and ``trc compare``'s learners.
    """
    world = world if isinstance(world, World) else load_world(world)
    factory = sim_factory(cfg.sim, cfg.noise, cfg.sensor_seed)

    def steady(rows: list[Any]) -> bool:
        return is_steady([int(success(r.outcome)) for r in rows[-STEADY_WINDOW:]])

    resumed = Path(out, "learner.json").exists()
    result = train(world, out, cfg, factory, resume=resumed, until=steady if until_steady else None)
    if until_steady and len(result.rows) > cfg.trials:
        raise ValueError(
            f"{out}: holds a run of {len(result.rows)} trials, more than this one's cap of {cfg.trials}; "
            "choose another --out"
        )
    if not until_steady and len(result.rows) != cfg.trials:  # a longer run's directory: not these figures
        raise ValueError(
            f"{out}: holds a run of {len(result.rows)} trials, this one is of {cfg.trials}; choose "
            "another --out"
        )
    home = evaluate(world, result.learner, factory, cfg, home_only=True)[0]
    shortest = shortest_path(world, home.pose).length_m
    return SeedResult(
        cfg.seed,
        result.rows,
        home.greedy.outcome.value,
        home.greedy.path_length_m,
        home.greedy.total_reinforcement,
        home.bias.outcome.value,
        home.bias.path_length_m,
        shortest if math.isfinite(shortest) else None,
        home.greedy.steps,
        home.bias.steps,
    )


def summarize(results: list[SeedResult]) -> dict[str, Any]:
    per_seed = [r.metrics() for r in results]
    fails = sum(m["first_success"] is None for m in per_seed)
    shorter = sum(  # against the bias's path only where that reached the goal
        m["greedy_outcome"] == "goal"
        and m["bias_outcome"] == "goal"
        and m["greedy_path_m"] is not None
        and m["bias_path_m"] is not None
        and m["greedy_path_m"] < SHORTER * m["bias_path_m"]
        for m in per_seed
    )
    return {
        "seeds": len(per_seed),
        "first_success": median([m["first_success"] for m in per_seed]),
        "never_succeeded": fails,
        "bias_quiet_after": median([m["bias_quiet_after"] for m in per_seed]),
        "neurons": median([m["neurons"] for m in per_seed]),
        "late_window": per_seed[0]["late_window"] if per_seed else None,
        "success_late": median([m["success_late"] for m in per_seed]),
        "r_spread_late": median([m["r_spread_late"] for m in per_seed]),
        "bias_calls_late": median([m["bias_calls_late"] for m in per_seed]),
        "final_error_m": median([m["final_error_m"] for m in per_seed]),
        "greedy_path_m": median([m["greedy_path_m"] for m in per_seed if m["greedy_outcome"] == "goal"]),
        "greedy_efficiency": median([m["greedy_efficiency"] for m in per_seed]),
        "greedy_reached": sum(m["greedy_outcome"] == "goal" for m in per_seed),
        "bias_path_m": median([m["bias_path_m"] for m in per_seed if m["bias_outcome"] == "goal"]),
        "bias_efficiency": median([m["bias_efficiency"] for m in per_seed]),
        "bias_reached": sum(m["bias_outcome"] == "goal" for m in per_seed),
        "shortest_path_m": median([m["shortest_path_m"] for m in per_seed]),
        "greedy_shorter_than_bias": shorter,
        "per_seed": per_seed,
    }


def learner_changes(cfg: LearnerConfig) -> dict[str, Any]:
    """The fields of ``cfg`` that differ from the defaults."""
    default = dataclasses.asdict(LearnerConfig())
    return {k: v for k, v in dataclasses.asdict(cfg).items() if default[k] != v}


def markdown(world: World, summary: dict[str, Any]) -> str:
    s, k = summary, summary["seeds"]
    window = s.get("late_window") or late_window(50)
    trials = f"{window[0]}-{window[1]}"
    numbers = [m["seed"] for m in s["per_seed"]]
    seeds = f"{k} seeds" if numbers == list(range(k)) else f"{k} seeds, {min(numbers)}-{max(numbers)}"
    setting = " with `--no-bias`" if s.get("no_bias") else ""
    if s.get("noise", "none") != "none":
        setting += f", with `--noise {s['noise']}`"
    sim = s.get("sim")
    if sim is not None and sim["physics_hz"] != SimConfig().physics_hz:
        setting += f", with `--physics-hz {sim['physics_hz']:g}`"
    changes = s.get("learner_changes")
    preset = next((name for name, fields in PRESETS.items() if changes == fields), None)
    if preset:
        setting += f", with `--learner {preset}`"
    elif changes:
        setting += f", with `--learner '{json.dumps(changes)}'`"
    lines = [
        f"# Reproduction on `{world.name}` ({seeds}, medians){setting}",
        "",
        "| figure | trc | paper |",
        "| --- | --- | --- |",
        f"| trial of first success | {fmt(s['first_success'], 1)} ({s['never_succeeded']} seeds never) "
        f"| {PAPER['first_success']} |",
        f"| trial after which the bias is called at most once per trial | {fmt(s['bias_quiet_after'], 1)} "
        f"| {PAPER['bias_quiet_after']} |",
        f"| network size after the run | {fmt(s['neurons'], 0)} | {PAPER['neurons']} |",
        f"| success rate, trials {trials} | {fmt(s['success_late'])} | {PAPER['success_late']} |",
        f"| spread (max - min) of R, successful trials {trials} | {fmt(s['r_spread_late'])} "
        f"| {PAPER['r_spread_late']} |",
        f"| bias calls per trial, trials {trials} | {fmt(s['bias_calls_late'])} "
        f"| {PAPER['bias_calls_late']} |",
        f"| greedy path from home [m] (reached on {s['greedy_reached']}/{k} seeds), efficiency "
        f"| {fmt(s['greedy_path_m'])}, {fmt(s['greedy_efficiency'])} | {PAPER['greedy_vs_bias_path']} |",
        f"| bias component's path from home [m] (reached on {s.get('bias_reached', k)}/{k} seeds), "
        f"efficiency | {fmt(s['bias_path_m'])}, {fmt(s['bias_efficiency'])} "
        "| longer, non-optimal (Fig. 3) |",
        f"| shortest collision-free path from home [m] | {fmt(s['shortest_path_m'])} | - |",
        f"| final estimation error [m] (median of each seed's trials) | {fmt(s.get('final_error_m'), 3)} "
        "| - |",
        f"| seeds whose greedy path is at least 1 % shorter than the bias's "
        f"| {s['greedy_shorter_than_bias']}/{k} | - |",
        "",
        "Per seed:",
        "",
        f"| seed | first success | bias quiet after | neurons | success {trials} | R spread {trials} "
        "| greedy | path [m] | efficiency | final error [m] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in s["per_seed"]:
        lines.append(
            f"| {m['seed']} | {fmt(m['first_success'], 0)} | {m['bias_quiet_after']} | {m['neurons']} "
            f"| {fmt(m['success_late'])} | {fmt(m['r_spread_late'])} | {m['greedy_outcome']} "
            f"| {fmt(m['greedy_path_m'])} | {fmt(m['greedy_efficiency'])} "
            f"| {fmt(m.get('final_error_m'), 3)} |"
        )
    return "\n".join(lines) + "\n"


def reproduce(
    world: World,
    out: str | Path,
    seeds: int = 10,
    cfg: TrainConfig | None = None,
    workers: int = 2,
    first_seed: int = 0,
    executor: Executor | None = None,
    keep_runs: bool = False,
) -> dict[str, Any]:
    """Train ``seeds`` runs (seeds first_seed..first_seed + K - 1) on ``executor`` (default:
    ``workers`` local processes); write ``reproduce.md`` and ``.json``.

    Each seed's record is written to ``OUT/records/seed_<k>.json`` as it ends, and a seed whose
    record exists is not run again (a record of other trials, another world or other settings is
    refused); run directories are ``OUT/seed_<k>`` (``keep_runs``: see ``RunPlace``)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: expected a directory for the runs and the table, got a file")
    base = cfg or TrainConfig()
    executor = executor or LocalExecutor(workers)
    jobs = [
        SeedJob(
            world,
            RunPlace.at(out / f"seed_{seed}", executor.shares_files, keep_runs),
            dataclasses.replace(base, seed=seed),
        )
        for seed in range(first_seed, first_seed + seeds)
    ]
    paths = [out / RECORDS / f"seed_{job.cfg.seed}.json" for job in jobs]
    records, ran = run_recorded(
        executor,
        run_seed_job,
        jobs,
        paths,
        lambda job: {
            "trials": job.cfg.trials,
            "world_sha256": world.digest(),
            "settings": job.cfg.settings(),
        },
        RECORD_FORMAT,
        "this reproduction",
    )
    results = [SeedResult.from_record(record["result"]) for record in records]
    summary = summarize(results)
    summary["learner_changes"] = learner_changes(base.learner)
    summary["no_bias"] = base.no_bias
    summary["noise"] = base.noise.value
    summary["sim"] = base.sim.physics()
    summary["jobs_run"] = ran
    write_text(
        out / "reproduce.json", json.dumps({"world": world.name, **summary}, indent=2, allow_nan=False) + "\n"
    )
    write_text(out / "reproduce.md", markdown(world, summary))
    return summary
