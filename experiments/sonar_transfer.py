"""What learning keeps when the robot's sonar is the real one: the transfer table.

Usage::

    trc benchmark --worlds suite --seeds 3 --bias fuzzy --keep-runs --out runs/sonar/ideal_fuzzy
    trc benchmark --worlds suite --seeds 3 --bias fuzzy --sonar specular --out runs/sonar/specular_fuzzy
    (and the same with --bias map: runs/sonar/ideal_map, runs/sonar/specular_map)
    (and the four again on the shipped worlds: --worlds hal/worlds/*.toml --out runs/sonar_shipped/...)
    python experiments/sonar_transfer.py --runs runs/sonar runs/sonar_shipped \\
        --labels suite "shipped worlds" --out docs/sonar

For each bias (the paper's fuzzy one and the map bias), from two benchmarks of the same worlds and
seeds, one trained with the ideal sonar and one with the specular one (``hal.simconfig.SonarModel``):

- (a) trained and evaluated with the ideal sonar (the first benchmark's own figures);
- (b) trained with the ideal sonar, its learner then run greedily from home with the specular sonar
  (what happens when a network trained in the simulator meets the robot's sonar): each run
  directory of the first benchmark restored and evaluated (a map bias with the map it made in
  training: the network and that map meet the sonar);
- (c) trained and evaluated with the specular sonar (the second benchmark's own figures).

Beside each: the bias alone from home (the benchmark's run of it, with that sonar: (b)'s with the
specular sonar, as (c)'s) and the worlds where the bias alone reaches the goal by its third trial
from home (the map kept from trial to trial, ``trc bias --trials 3``), with each sonar.
Figures: the bias alone reaching the goal, the trial of the first success, the steady runs
(>= 0.9 over the last 20 trials), the greedy run's success, collision and efficiency, the trials
that ended in a collision (bumper) over the run. Writes ``OUT/transfer.md`` and ``OUT/transfer.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from hal import load_world
from hal.simconfig import SimConfig, SonarMode, SonarModel
from trc.experiment.atomic import write_text
from trc.experiment.run import checkpoint
from trc.experiment.run.evaluation import evaluate, record
from trc.experiment.run.files import CSV, read_rows
from trc.experiment.run.info import RunInfo
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.training import make_learner
from trc.experiment.stats import fmt, median

STEADY = 0.9  # a late success at least this: a steady run, as the benchmark counts it


def records_of(bench: Path) -> list[dict[str, Any]]:
    """The benchmark's records (its ``benchmark.json``), each with its run directory's path."""
    doc = json.loads((bench / "benchmark.json").read_text())
    out = list(doc["records"])
    for r in out:
        r["run_path"] = Path(r["run_dir"]["path"] if isinstance(r["run_dir"], dict) else r["run_dir"])
    return out


def collisions(run_dir: Path) -> int:
    """The trials of a run that ended with a bumper pressed."""
    return sum(r.outcome == "collision" for r in read_rows(run_dir / CSV))


def bias_by_trial(world_file: str, bias: str, sim: SimConfig, trials: int = 3) -> int:
    """Whether the bias alone reaches the goal from home within ``trials`` trials in ``world_file``
    (a bias on the map keeps its map from trial to trial): 1 or 0."""
    from trc.cli.bias import bias_runs
    from trc.method.map.biases import bias_config

    records, _, _ = bias_runs(load_world(world_file), trials, False, sim, bias_config(bias))
    return int(any(r["outcome"] == "goal" for r in records))


def evaluate_with(run_dir: Path, sonar: SonarModel) -> dict[str, Any]:
    """The run in ``run_dir`` restored, its learner driven greedily from home with ``sonar``."""
    meta = checkpoint.read_meta(run_dir)
    info = RunInfo.from_meta(meta, run_dir / checkpoint.META)
    world = load_world(info.world)
    cfg = info.train_config()
    learner = make_learner(world, cfg)
    checkpoint.restore(run_dir, learner)
    sim = dataclasses.replace(info.sim, sonar=sonar)
    factory = sim_factory(sim, info.noise, info.noise_seed)
    runs = evaluate(world, learner, factory, dataclasses.replace(cfg, sim=sim), home_only=True)
    return record(runs[0].start, runs[0].pose, runs[0].greedy, world)


def figures(
    records: list[dict[str, Any]],
    greedy: list[dict[str, Any]] | None = None,
    bias_alone: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """A group of runs' figures; ``greedy``: their greedy runs as evaluated otherwise (b), and
    ``bias_alone``: the records whose bias-alone runs were driven as those were."""
    pairs = list(zip(records, greedy or records, strict=True))
    outcomes = [g["outcome"] if greedy else r["greedy_outcome"] for r, g in pairs]
    reached = [o == "goal" for o in outcomes]
    effs = [g["path_efficiency"] if greedy else r["greedy_efficiency"] for r, g in pairs]
    return {
        "runs": len(records),
        "bias_reaches": sum(r["bias_outcome"] == "goal" for r in (bias_alone or records)),
        "first_success": median([r["first_success"] for r in records]),
        "never": sum(r["first_success"] is None for r in records),
        "steady": sum(r["success_last"] >= STEADY for r in records),
        "greedy_reached": sum(reached),
        "greedy_collided": sum(o == "collision" for o in outcomes),
        "greedy_efficiency": median(effs),
        "collisions": statistics.median(r["collisions"] for r in records) if records else None,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs",
        type=Path,
        nargs="+",
        default=[Path("runs/sonar")],
        help="directories of the four benchmarks each (ideal_fuzzy, ideal_map, specular_fuzzy, specular_map)",
    )
    parser.add_argument("--labels", nargs="+", help="a name for each of --runs (default: its directory)")
    parser.add_argument("--out", type=Path, default=Path("docs/sonar"))
    args = parser.parse_args(argv)
    labels = args.labels or [r.name for r in args.runs]
    if len(labels) != len(args.runs):
        parser.error(f"--labels: expected one for each of the {len(args.runs)} --runs, got {len(labels)}")
    specular = SonarModel(mode=SonarMode.SPECULAR)
    table: dict[str, Any] = {}
    for runs, label in zip(args.runs, labels, strict=True):
        for bias in ("fuzzy", "map"):
            ideal, real = records_of(runs / f"ideal_{bias}"), records_of(runs / f"specular_{bias}")
            for group in (ideal, real):
                for r in group:
                    r["collisions"] = collisions(r["run_path"])
            transferred = []
            for k, r in enumerate(ideal):
                transferred.append(evaluate_with(r["run_path"], specular))
                print(f"{runs.name} {bias}: (b) {k + 1}/{len(ideal)}", file=sys.stderr)
            sim = RunInfo.from_meta(
                checkpoint.read_meta(ideal[0]["run_path"]), ideal[0]["run_path"] / checkpoint.META
            ).sim
            files = {r["world"]: r["path"] for r in ideal}
            by_trial = {
                name: sum(bias_by_trial(f, bias, dataclasses.replace(sim, sonar=m)) for f in files.values())
                for name, m in (("ideal", SonarModel()), ("specular", specular))
            }
            table[f"{label}, {bias}"] = {
                "a": figures(ideal),
                "b": figures(ideal, transferred, real),
                "c": figures(real),
                "bias_by_trial_3": by_trial,
                "worlds": len(files),
            }
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "transfer.json", json.dumps(table, indent=1) + "\n")
    lines = [
        "# What learning keeps with the specular sonar",
        "",
        "(a) trained and evaluated with the ideal sonar; (b) trained with the ideal sonar, its learner "
        "driven greedily from home with the specular sonar (a map bias with the map it made in "
        "training); (c) trained and evaluated with the specular sonar. 3 seeds, 50 trials, the "
        "kinematic mode; the bias alone from home with the sonar the greedy run has (with a map "
        "bias, the map of the run of (c)).",
        "",
        "| worlds, bias | case | runs | bias alone reaches the goal | first success (median) (never) "
        "| steady at the end | greedy run reaches the goal | greedy run ends in a collision "
        "| greedy efficiency (median) | collisions per run (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, t in table.items():
        for case in ("a", "b", "c"):
            f = t[case]
            same = " (as a)" if case == "b" else ""  # (b) trains as (a): its training figures are (a)'s
            lines.append(
                f"| {name} | ({case}) | {f['runs']} | {f['bias_reaches']} "
                f"| {fmt(f['first_success'], 1)} ({f['never']}){same} | {f['steady']}{same} "
                f"| {f['greedy_reached']} | {f.get('greedy_collided', '-')} | {fmt(f['greedy_efficiency'])} "
                f"| {fmt(f['collisions'], 1)}{same} |"
            )
    lines += [
        "",
        "The bias alone by its third trial from home (a bias on the map keeps its map), worlds of all:",
        "",
        "| worlds, bias | ideal sonar | specular sonar |",
        "| --- | --- | --- |",
    ]
    for name, t in table.items():
        b = t["bias_by_trial_3"]
        lines.append(f"| {name} | {b['ideal']}/{t['worlds']} | {b['specular']}/{t['worlds']} |")
    write_text(args.out / "transfer.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
