"""The figures of the aims of issue 28 ("a learner that listens to the map") from benchmark runs.

Usage::

    python experiments/listen.py --reach runs/dev_fuzzy_reach.json runs/dev_base_map [runs/other ...]
    python experiments/listen.py --reach-of docs/benchmark/suite_kinematic.json runs/suite_map

Each argument is a benchmark's directory or its ``benchmark.json``. The runs are split by the
worlds the **paper's** bias alone reaches from home (on at least half of a world's seeds), as the
aims are: ``--reach`` names a file of those worlds (``--write-reach`` makes one by driving the
fuzzy bias alone from home once on every world of a suite, in the kinematic mode), ``--reach-of``
a benchmark of the fuzzy bias whose records say it. Prints one row of figures per benchmark:

- steady runs (>= 0.9 over the last 20 trials): all, on the worlds the paper's bias reaches and on
  the others, by kind;
- runs where the bias alone with the run's own map reaches the goal from home and the learner is
  not steady (and of those, the runs that never reached the goal);
- the trial of first success, median over all runs (a run that never got there at its trials);
- bias calls per trial over the last 20, mean over the runs of each half;
- greedy path efficiency, median of each half; runs whose greedy path is at least 3 % shorter than
  the bias alone's (of the runs where both reach the goal).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

STEADY = 0.9
SHORTER = 0.97  # greedy path at most this share of the bias alone's: 3 % shorter


def load(path: Path) -> dict[str, Any]:
    p = path / "benchmark.json" if path.is_dir() else path
    return json.loads(p.read_text())


def reach_of(doc: dict[str, Any]) -> set[str]:
    hits: dict[str, list[int]] = defaultdict(list)
    for r in doc["records"]:
        hits[r["world"]].append(r["bias_outcome"] == "goal")
    return {w for w, h in hits.items() if 2 * sum(h) >= len(h)}


def write_reach(suite: Path, out: Path) -> None:
    from hal import SimConfig, load_world
    from hal.simconfig import PhysicsMode
    from trc.experiment.run.evaluation import bias_trial
    from trc.experiment.run.robots import sim_factory
    from trc.method.agent import Agent

    reached = []
    for f in sorted(suite.glob("*.toml")):
        world = load_world(f)
        with sim_factory(SimConfig(mode=PhysicsMode.KINEMATIC))(world) as robot:
            trial = bias_trial(Agent(robot, world), world.home)
        if trial.outcome.value == "goal":
            reached.append(world.name)
    out.write_text(json.dumps(sorted(reached), indent=1) + "\n")
    print(f"{len(reached)} worlds reached; wrote {out}")


def figures(doc: dict[str, Any], reached: set[str]) -> dict[str, Any]:
    recs = doc["records"]
    easy = [r for r in recs if r["world"] in reached]
    hard = [r for r in recs if r["world"] not in reached]

    def steady(rs: list[dict[str, Any]]) -> int:
        return sum(r["success_last"] >= STEADY for r in rs)

    kinds: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in recs:
        kinds[r["kind"]].append(r)
    alone_not = [r for r in recs if r["bias_outcome"] == "goal" and r["success_last"] < STEADY]
    never = [r for r in alone_not if r["first_success"] is None]
    first = [r["first_success"] if r["first_success"] is not None else r["trials"] for r in recs]

    def eff(rs: list[dict[str, Any]]) -> float | None:
        e = [r["greedy_efficiency"] for r in rs if r["greedy_efficiency"] is not None]
        return statistics.median(e) if e else None

    both = [r for r in recs if r["greedy_outcome"] == "goal" and r["bias_outcome"] == "goal"]
    shorter = [r for r in both if r["greedy_path_m"] <= SHORTER * r["bias_path_m"]]
    return {
        "runs": len(recs),
        "steady": steady(recs),
        "steady_easy": f"{steady(easy)}/{len(easy)}",
        "steady_hard": f"{steady(hard)}/{len(hard)}",
        "kinds": {k: f"{steady(v)}/{len(v)}" for k, v in sorted(kinds.items())},
        "alone_reaches_learner_not_steady": len(alone_not),
        "of_those_never": len(never),
        "first_success_median": statistics.median(first),
        "bias_calls_last_mean_easy": statistics.mean(r["bias_calls_last"] for r in easy) if easy else None,
        "bias_calls_last_mean_hard": statistics.mean(r["bias_calls_last"] for r in hard) if hard else None,
        "bias_calls_last_mean_all": statistics.mean(r["bias_calls_last"] for r in recs),
        "greedy_eff_easy": eff(easy),
        "greedy_eff_hard": eff(hard),
        "greedy_3pc_shorter": f"{len(shorter)}/{len(both)}",
        "not_steady": sorted(
            f"{r['world']}:{r['seed']}:{r['success_last']:.2f}" for r in recs if r["success_last"] < STEADY
        ),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("benchmarks", nargs="*", type=Path)
    p.add_argument("--reach", type=Path, help="a JSON list of the worlds the paper's bias reaches")
    p.add_argument("--reach-of", type=Path, help="a benchmark of the fuzzy bias whose records say it")
    p.add_argument("--write-reach", nargs=2, type=Path, metavar=("SUITE", "OUT"))
    p.add_argument("--brief", action="store_true", help="leave out the runs that are not steady")
    args = p.parse_args(argv)
    if args.write_reach:
        write_reach(*args.write_reach)
        return 0
    if args.reach:
        reached = set(json.loads(args.reach.read_text()))
    elif args.reach_of:
        reached = reach_of(load(args.reach_of))
    else:
        print("error: --reach or --reach-of", file=sys.stderr)
        return 2
    for b in args.benchmarks:
        f = figures(load(b), reached)
        if args.brief:
            f.pop("not_steady")
        print(b, json.dumps(f, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
