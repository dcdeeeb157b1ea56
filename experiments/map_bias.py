"""The bias on a map, alone from home, trial after trial: the robot's own map against the
world's true map (an upper bound, for this measurement only).

Usage::

    trc worlds generate --count 50 --seed 1 --out runs/dev_suite
    python experiments/map_bias.py --worlds runs/dev_suite hal/worlds/paper.toml \\
        --trials 10 --maps own true --out runs/map_bias

For each world the map bias (``--bias map``, ``trc.method.map.bias``) drives alone from home
``--trials`` times in a row, keeping its map from trial to trial as a run does. With ``--maps
true`` the map is instead the world's own obstacles and walls rasterized onto the grid, fixed:
no product option can do this (a controller never sees the world file); it bounds what a map
can give the fuzzy rules. ``--settings`` takes JSON objects of ``MapConfig`` fields to compare
(each one a variant; ``{}`` the defaults).

Writes ``OUT/records.jsonl`` (one record per world, map and variant; a rerun skips what it
holds) and ``OUT/map_bias.md``: per variant, the worlds reached from home by trial 1, 3 and 10,
by kind, and the median path efficiency of the last trial.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from hal import World, load_world
from hal.sim import SimConfig, SimRobot
from trc.experiment.progress import Progress
from trc.experiment.sweep.executor import LocalExecutor
from trc.method.agent import Agent
from trc.method.bias import BiasConfig
from trc.method.controller import BiasController
from trc.method.map.bias import MapBias, MapConfig
from trc.method.observation import Observation
from trc.worlds.planning import path_efficiency, shortest_path


class TrueMapBias(MapBias):
    """The map bias on the world's true map, never updated (an upper bound; experiments only)."""

    def __init__(self, cfg: BiasConfig, agent: Agent) -> None:
        super().__init__(cfg, agent.robot.spec, agent.world.arena, agent.world.goal)
        self.grid.load(true_logodds(agent.world, self.grid.geometry, cfg.map or MapConfig()))

    def observe(self, obs: Observation) -> None:
        pass


def true_logodds(world: World, geometry: Any, cfg: MapConfig) -> np.ndarray:
    """The grid's cells whose centre lies within half a cell of an obstacle or a wall, or
    outside the arena, at the log-odds bound; the rest free at minus it."""
    ny, nx = geometry.shape
    out = np.full((ny, nx), -cfg.l_bound)
    half = geometry.cell_m / 2
    for iy in range(ny):
        for ix in range(nx):
            x, y = geometry.centre(iy, ix)
            if world.clearance(x, y) <= half:
                out[iy, ix] = cfg.l_bound
    return out


def kind(world: World) -> str:
    parts = world.name.split("_")
    return "_".join(parts[2:]) if world.name.startswith("suite_") else world.name


def run_world(job: dict[str, Any]) -> dict[str, Any]:
    world = load_world(job["world"])
    cfg = BiasConfig(map=MapConfig(**job["settings"]))
    shortest = shortest_path(world, world.home).length_m
    trials = []
    with SimRobot(world, config=SimConfig(mode=job.get("physics", "dynamic"))) as robot:
        agent = Agent(robot, world)
        bias = TrueMapBias(cfg, agent) if job["map"] == "true" else agent.make_bias(cfg)
        controller = BiasController(cfg, bias)
        for k in range(job["trials"]):
            trial = agent.run_trial(controller, world.home, seed=k)
            reached = trial.outcome.value == "goal"
            trials.append(
                {
                    "outcome": trial.outcome.value,
                    "steps": trial.steps,
                    "path_length_m": trial.path_length_m,
                    "efficiency": path_efficiency(shortest, trial.path_length_m, reached=reached),
                    "contacts": trial.contacts,
                }
            )
    assert isinstance(bias, MapBias)
    return {
        **job,
        "world_name": world.name,
        "kind": kind(world),
        "trials_run": trials,
        "replans": bias.replans,
    }


def worlds_of(paths: list[str]) -> list[Path]:
    out: list[Path] = []
    for p in map(Path, paths):
        out += sorted(p.glob("*.toml")) if p.is_dir() else [p]
    return out


def table(records: list[dict[str, Any]], marks: tuple[int, ...]) -> str:
    variants: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        variants[(r["map"], json.dumps(r["settings"], sort_keys=True))].append(r)
    lines = [
        "| map | settings | worlds | "
        + " | ".join(f"reached by trial {m}" for m in marks)
        + " | reached at the last trial, by kind | efficiency at the last trial (median) | contacts |",
        "| --- | --- | --- | " + " | ".join("---" for _ in marks) + " | --- | --- | --- |",
    ]
    for (map_kind, settings), recs in sorted(variants.items()):
        by = []
        for m in marks:
            by.append(sum(any(t["outcome"] == "goal" for t in r["trials_run"][:m]) for r in recs))
        kinds: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        effs = []
        for r in recs:
            last = r["trials_run"][-1]
            kinds[r["kind"]][0] += last["outcome"] == "goal"
            kinds[r["kind"]][1] += 1
            if last["efficiency"] is not None:
                effs.append(last["efficiency"])
        contacts = sum(t["contacts"] or 0 for r in recs for t in r["trials_run"])
        kind_text = ", ".join(f"{k} {a}/{b}" for k, (a, b) in sorted(kinds.items()))
        eff = f"{statistics.median(effs):.2f}" if effs else "-"
        lines.append(
            f"| {map_kind} | `{settings}` | {len(recs)} | "
            + " | ".join(map(str, by))
            + f" | {kind_text} | {eff} | {contacts} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", nargs="+", required=True)
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--maps", nargs="+", default=["own", "true"], choices=["own", "true"])
    parser.add_argument("--settings", nargs="+", default=["{}"], help="JSON objects of MapConfig fields")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--physics", choices=["dynamic", "kinematic"], default="dynamic", help="the simulation's mode"
    )
    parser.add_argument("--out", type=Path, default=Path("runs/map_bias"))
    args = parser.parse_args(argv)
    names = {f.name for f in dataclasses.fields(MapConfig)}
    settings = [json.loads(s) for s in args.settings]
    for s in settings:
        unknown = set(s) - names
        if unknown:
            parser.error(f"--settings: {sorted(unknown)[0]}: expected one of {', '.join(sorted(names))}")
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "records.jsonl"
    records = [json.loads(line) for line in store.read_text().splitlines()] if store.exists() else []
    # a record is reused only for the same whole settings (``map_config``): the changes alone
    # ("settings") meant other figures before the defaults changed
    done = {
        (r["world"], r["map"], json.dumps(r.get("map_config"), sort_keys=True), r["trials"], r.get("physics"))
        for r in records
    }
    jobs = [
        {
            "world": str(w),
            "map": m,
            "settings": s,
            "map_config": dataclasses.asdict(MapConfig(**s)),
            "trials": args.trials if m == "own" else 1,
        }
        | ({"physics": args.physics} if args.physics != "dynamic" else {})
        for s in settings
        for m in args.maps
        for w in worlds_of(args.worlds)
    ]
    jobs = [
        j
        for j in jobs
        if (j["world"], j["map"], json.dumps(j["map_config"], sort_keys=True), j["trials"], j.get("physics"))
        not in done
    ]
    bar = Progress(len(jobs), "world", stream=sys.stderr)
    ex = LocalExecutor(args.workers)
    with store.open("a") as f:

        def keep(k: int, rec: dict[str, Any]) -> None:
            records.append(rec)
            f.write(json.dumps(rec) + "\n")
            f.flush()

        ex.map(
            run_world, jobs, progress=bar, label=lambda j: f"{Path(j['world']).stem} {j['map']}", done=keep
        )
    bar.close()
    marks = tuple(m for m in (1, 3, 10) if m <= args.trials)
    text = "# The map bias alone from home\n\n" + table(records, marks)
    (args.out / "map_bias.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
