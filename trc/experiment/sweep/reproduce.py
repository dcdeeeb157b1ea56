"""The paper's experiment over several seeds (each ``trc.experiment.run.seed.run_seed``), and the
table that sets it beside the paper."""

from __future__ import annotations

import dataclasses
import json
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hal import SimConfig, World
from trc.experiment.atomic import write_text
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.files import TrialRow, first_success, success
from trc.experiment.run.robots import sim_flags
from trc.experiment.run.seed import SeedResult, run_seed
from trc.experiment.stats import bounded_median, fmt, fmt_bounded, late, late_window, median
from trc.experiment.sweep.executor import Executor, LocalExecutor
from trc.experiment.sweep.placement import RunPlace
from trc.experiment.sweep.records import RECORDS, run_recorded
from trc.method.learner.config import LearnerConfig
from trc.method.learner.presets import PRESETS
from trc.method.map.biases import bias_name, map_settings_changed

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


def bias_quiet_after(rows: list[TrialRow], at_most: int = 1) -> int:
    """The trial after which every trial calls the bias at most ``at_most`` times (0: from the
    start); the run's last trial where even that one called it more (the bias never quiet within
    the run: the true figure is at least the run's length, ``summarize`` counts it as cut)."""
    last = 0
    for r in rows:
        if r.bias_calls > at_most:
            last = r.trial
    return last


def fmt_bias_quiet(value: Any) -> str:
    """``bias_quiet_after`` for the table: a bounded median, or a number as tables recorded it."""
    return fmt_bounded(value) if isinstance(value, dict) else fmt(value, 1)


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


def seed_metrics(result: SeedResult) -> dict[str, Any]:
    """One seed's figures of the reproduction table."""
    window = late(result.rows)
    return {
        "seed": result.seed,
        "first_success": first_success(result.rows),
        "bias_quiet_after": bias_quiet_after(result.rows),
        "neurons": result.rows[-1].neurons,
        "late_window": list(late_window(len(result.rows))),
        "success_late": success_rate(window),
        "r_spread_late": r_spread(window),
        "bias_calls_late": median([r.bias_calls for r in window]),
        "final_error_m": final_error(result.rows),
        "greedy_outcome": result.greedy_outcome,
        "greedy_path_m": result.greedy_path_m,
        "greedy_r": result.greedy_r,
        "greedy_efficiency": result.greedy_efficiency,
        "bias_outcome": result.bias_outcome,
        "bias_path_m": result.bias_path_m,
        "bias_efficiency": result.bias_efficiency,
        "shortest_path_m": result.shortest_m,
    }


def summarize(results: list[SeedResult]) -> dict[str, Any]:
    per_seed = [seed_metrics(r) for r in results]
    fails = sum(m["first_success"] is None for m in per_seed)
    shorter = sum(  # against the bias's path only where that reached the goal
        m["greedy_outcome"] == "goal"
        and m["bias_outcome"] == "goal"
        and m["greedy_path_m"] is not None
        and m["bias_path_m"] is not None
        and m["greedy_path_m"] < SHORTER * m["bias_path_m"]
        for m in per_seed
    )
    trials = [len(r.rows) for r in results]
    return {
        "seeds": len(per_seed),
        "first_success": median([m["first_success"] for m in per_seed]),
        # over every seed, one that never reached the goal at its run's length (a bound where
        # such seeds reach the middle)
        "first_success_all": bounded_median(
            [
                float(n if m["first_success"] is None else m["first_success"])
                for m, n in zip(per_seed, trials, strict=True)
            ],
            [m["first_success"] is None for m in per_seed],
        ),
        "never_succeeded": fails,
        "bias_quiet_after": bounded_median(
            [float(m["bias_quiet_after"]) for m in per_seed],
            [m["bias_quiet_after"] >= n for m, n in zip(per_seed, trials, strict=True)],
        ),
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
    named = f" with `--bias {s['bias']}`" if "bias" in s else ""  # a summary made before it named none
    if s.get("map_changes"):
        named += f" with `--map '{json.dumps(s['map_changes'])}'`"
    setting = " with `--no-bias`" if s.get("no_bias") else named
    if s.get("noise", "none") != "none":
        setting += f", with `--noise {s['noise']}`"
    sim = s.get("sim")
    if sim is not None and (flags := sim_flags(SimConfig(**sim), SimConfig())):
        setting += f", with `{shlex.join(flags)}`"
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
        f"| trial of first success, all seeds (a seed that never got there at its run's length) "
        f"| {fmt_bounded(s.get('first_success_all'))} | {PAPER['first_success']} |",
        f"| trial of first success, the seeds that got there ({s['never_succeeded']} never) "
        f"| {fmt(s['first_success'], 1)} | {PAPER['first_success']} |",
        f"| trial after which the bias is called at most once per trial (`>=`: a bound, some seeds' "
        f"bias never quiet) | {fmt_bias_quiet(s['bias_quiet_after'])} | {PAPER['bias_quiet_after']} |",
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
    summary["bias"] = bias_name(base.bias)
    if base.bias.map is not None:
        summary["map_changes"] = map_settings_changed(base.bias.map)
    summary["noise"] = base.noise.value
    summary["sim"] = base.sim.physics()
    summary["jobs_run"] = ran
    write_text(
        out / "reproduce.json", json.dumps({"world": world.name, **summary}, indent=2, allow_nan=False) + "\n"
    )
    write_text(out / "reproduce.md", markdown(world, summary))
    return summary
