"""What learning keeps when the robot's sonar is the real one: the transfer table.

Usage::

    trc benchmark --worlds suite --seeds 3 --out runs/sonar/ideal_fuzzy
    trc benchmark --worlds suite --seeds 3 --sonar specular --out runs/sonar/specular_fuzzy
    (and the same with --bias map: runs/sonar/ideal_map, runs/sonar/specular_map)
    python experiments/sonar_transfer.py --runs runs/sonar --out docs/sonar

For each bias (the paper's fuzzy one and the map bias), from two benchmarks of the same worlds and
seeds, one trained with the ideal sonar and one with the specular one (``hal.simconfig.SonarModel``):

- (a) trained and evaluated with the ideal sonar (the first benchmark's own figures);
- (b) trained with the ideal sonar, its learner then run greedily from home with the specular sonar
  (what happens when a network trained in the simulator meets the robot's sonar): each run
  directory of the first benchmark restored and evaluated;
- (c) trained and evaluated with the specular sonar (the second benchmark's own figures).

Beside each: the bias alone from home (the benchmark's run of it, with that sonar) and, for the map
bias, whether it reached the goal by trial 3 (its first three trials of the specular benchmark's
runs). Figures: the bias alone reaching the goal, the trial of the first success, the steady runs
(>= 0.9 over the last 20 trials), the greedy run's success and efficiency, the trials that ended in
a collision (bumper) over the run. Writes ``OUT/transfer.md`` and ``OUT/transfer.json``.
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
from hal.simconfig import SonarMode, SonarModel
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


def bias_by_trial(run_dir: Path, trials: int = 3) -> int:
    """Whether the run's first ``trials`` trials reached the goal at least once (1) or not (0)."""
    return int(any(r.outcome == "goal" for r in read_rows(run_dir / CSV)[:trials]))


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


def figures(records: list[dict[str, Any]], greedy: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """A group of runs' figures; ``greedy``: their greedy runs as evaluated otherwise (b)."""
    pairs = list(zip(records, greedy or records, strict=True))
    reached = [(g["outcome"] if greedy else r["greedy_outcome"]) == "goal" for r, g in pairs]
    effs = [g["path_efficiency"] if greedy else r["greedy_efficiency"] for r, g in pairs]
    return {
        "runs": len(records),
        "bias_reaches": sum(r["bias_outcome"] == "goal" for r in records),
        "first_success": median([r["first_success"] for r in records]),
        "never": sum(r["first_success"] is None for r in records),
        "steady": sum(r["success_last"] >= STEADY for r in records),
        "greedy_reached": sum(reached),
        "greedy_efficiency": median(effs),
        "collisions": statistics.median(r["collisions"] for r in records) if records else None,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs", type=Path, default=Path("runs/sonar"), help="the directory of the four benchmarks"
    )
    parser.add_argument("--out", type=Path, default=Path("docs/sonar"))
    args = parser.parse_args(argv)
    specular = SonarModel(mode=SonarMode.SPECULAR)
    table: dict[str, Any] = {}
    for bias in ("fuzzy", "map"):
        ideal, real = records_of(args.runs / f"ideal_{bias}"), records_of(args.runs / f"specular_{bias}")
        for group in (ideal, real):
            for r in group:
                r["collisions"] = collisions(r["run_path"])
        transferred = []
        for k, r in enumerate(ideal):
            transferred.append(evaluate_with(r["run_path"], specular))
            print(f"{bias}: (b) {k + 1}/{len(ideal)}", file=sys.stderr)
        table[bias] = {
            "a": figures(ideal),
            "b": figures(ideal, transferred),
            "c": figures(real),
            "bias_by_trial_3": sum(bias_by_trial(r["run_path"]) for r in real) if bias == "map" else None,
            "worlds": len({r["world"] for r in ideal}),
        }
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "transfer.json", json.dumps(table, indent=1) + "\n")
    lines = [
        "# What learning keeps with the specular sonar",
        "",
        "(a) trained and evaluated with the ideal sonar; (b) trained with the ideal sonar, its learner "
        "driven greedily from home with the specular sonar; (c) trained and evaluated with the specular "
        "sonar. The committed suite, 3 seeds, 50 trials, the kinematic mode.",
        "",
        "| bias | case | runs | bias alone reaches the goal | first success (median) (never) | steady runs "
        "| greedy run reaches the goal | greedy efficiency (median) | collisions per run (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for bias, t in table.items():
        for case in ("a", "b", "c"):
            f = t[case]
            same = case == "b"  # (b) trains as (a): its training figures are (a)'s
            lines.append(
                f"| {bias} | ({case}) | {f['runs']} | {f['bias_reaches']} "
                f"| {fmt(f['first_success'], 1)} ({f['never']}) | {f['steady']}{' (as a)' if same else ''} "
                f"| {f['greedy_reached']} | {fmt(f['greedy_efficiency'])} | {fmt(f['collisions'], 1)} |"
            )
    write_text(args.out / "transfer.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
