"""A small hyperparameter search for the RL baselines, on development worlds and seeds only.

Usage::

    trc worlds generate --count 50 --seed 1 --out runs/dev_suite
    python experiments/tune_baselines.py --algo sac --trials 3 --episodes 100 \\
        --worlds runs/dev_suite/suite_00_posts.toml runs/dev_suite/suite_01_boxes.toml \\
        --seeds 100 --out runs/tune

Starts from rl-zoo3's settings for ``MountainCarContinuous-v0`` (``trc.baselines.hyperparams.ZOO``)
and lets Optuna's TPE sampler (seeded) change a few of them within the ranges below. Each Optuna
trial trains the algorithm with the navigation reward and observation for ``--episodes``
episodes in each development world and seed; its score is the mean success over all those
episodes (the area under the success curve: it rewards learning early as well as well), and the
greedy run's efficiency breaks ties (a tenth of its weight). The first trial is the zoo's settings
unchanged, so the search can only improve on them by its own measure.

The worlds of the judged comparison (``paper.toml``, ``bias_trap.toml``, the committed suite) and
its seeds (0-2) are never searched on: the development worlds come from ``trc worlds generate
--count 50 --seed 1``, the seeds from 100 on.

Writes ``OUT/<algo>.jsonl`` (one line per Optuna trial, a rerun goes on from it) and
``OUT/<algo>.md``: every trial's settings and score, the best, and the search's wall time.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import optuna

from hal import SimConfig
from hal.simconfig import PhysicsMode
from trc.baselines.hyperparams import ZOO
from trc.baselines.sb3 import BaselineConfig, run_baseline

#: What the search may change, per algorithm: name -> (kind, choices or (low, high[, "log"])).
SPACE: dict[str, dict[str, tuple[Any, ...]]] = {
    "ppo": {
        "learning_rate": ("float", 1e-5, 1e-3, "log"),
        "gamma": ("categorical", 0.95, 0.99, 0.999, 0.9999),
        "n_steps": ("categorical", 8, 64, 256),
        "ent_coef": ("float", 0.0, 0.02),
        "log_std_init": ("float", -3.3, 0.0),
    },
    "sac": {
        "learning_rate": ("float", 1e-4, 3e-3, "log"),
        "gamma": ("categorical", 0.95, 0.99, 0.999, 0.9999),
        "ent_coef": ("categorical", "auto", 0.1, 0.01),
        "train_freq": ("categorical", 1, 8, 32),
        "log_std_init": ("float", -3.7, -0.5),
        "batch_size": ("categorical", 64, 256, 512),
        "tau": ("categorical", 0.005, 0.01, 0.02),
    },
    "td3": {
        "learning_rate": ("float", 1e-4, 3e-3, "log"),
        "gamma": ("categorical", 0.95, 0.99, 0.999),
        "noise_type": ("categorical", "normal", "ornstein-uhlenbeck"),
        "noise_std": ("float", 0.1, 0.7),
        "batch_size": ("categorical", 100, 256),
        "train_freq": ("categorical", 1, 8),
        "net_arch": ("categorical", "400-300", "256-256", "64-64"),
    },
}


def suggest(trial: optuna.Trial, algo: str) -> dict[str, Any]:
    """The changes to the zoo's settings this Optuna trial tries (in SB3's keywords)."""
    out: dict[str, Any] = {}
    for name, spec in SPACE[algo].items():
        kind = spec[0]
        if kind == "float":
            out[name] = trial.suggest_float(name, spec[1], spec[2], log=len(spec) > 3)
        else:
            out[name] = trial.suggest_categorical(name, list(spec[1:]))
    return to_sb3(algo, out)


def to_sb3(algo: str, changes: dict[str, Any]) -> dict[str, Any]:
    """The search's figures as SB3's keywords: log_std_init into the policy's keywords, SAC's
    train_freq with as many gradient steps, PPO's batch the rollout where it is smaller."""
    out = dict(changes)
    if "log_std_init" in out:
        out["policy_kwargs"] = {**ZOO[algo].get("policy_kwargs", {}), "log_std_init": out.pop("log_std_init")}
    if algo in ("sac", "td3") and "train_freq" in out:
        out["gradient_steps"] = out["train_freq"]
    if "net_arch" in out:
        arch = [int(n) for n in str(out.pop("net_arch")).split("-")]
        out["policy_kwargs"] = {
            **out.get("policy_kwargs", ZOO[algo].get("policy_kwargs", {})),
            "net_arch": arch,
        }
    if algo == "ppo" and "n_steps" in out:
        out["batch_size"] = min(int(ZOO["ppo"]["batch_size"]), int(out["n_steps"]))
    return out


def score(
    algo: str,
    changes: dict[str, Any],
    worlds: list[str],
    seeds: list[int],
    episodes: int,
    sim: SimConfig | None = None,
) -> dict[str, Any]:
    """Train on every development world and seed: mean success over the episodes, the greedy
    runs' efficiency (0 where they fail), steps and wall time."""
    successes, greedy, steps, start = [], [], 0, time.perf_counter()
    for w in worlds:
        for seed in seeds:
            cfg = BaselineConfig(
                algo, episodes, seed=seed, settings="zoo", hyperparameters=changes, sim=sim or SimConfig()
            )
            result = run_baseline(w, cfg)
            successes.append(statistics.mean(int(e["outcome"] == "goal") for e in result.episodes))
            greedy.append(result.greedy["path_efficiency"] or 0.0)
            steps += result.env_steps
    auc, eff = statistics.mean(successes), statistics.mean(greedy)
    return {
        "score": auc + 0.1 * eff,
        "success_mean": auc,
        "greedy_efficiency": eff,
        "env_steps": steps,
        "wall_s": time.perf_counter() - start,
    }


def report(algo: str, rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    best = max(rows, key=lambda r: r["score"])
    lines = [
        f"# The search for {algo}'s settings",
        "",
        f"Development worlds {', '.join(Path(w).stem for w in args.worlds)}, seeds "
        f"{', '.join(map(str, args.seeds))}, {args.episodes} episodes each, the {args.physics} physics; "
        "Optuna's TPE sampler "
        f"(seed {args.sampler_seed}), {len(rows)} trials, the first one rl-zoo3's settings for "
        f"MountainCarContinuous-v0 unchanged. Wall time {sum(r['wall_s'] for r in rows) / 60:.0f} min, "
        f"{sum(r['env_steps'] for r in rows)} environment steps.",
        "",
        "| trial | changes to the zoo's settings | mean success | greedy efficiency | score |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        changes = json.dumps(r["changes"], sort_keys=True) if r["changes"] else "(the zoo's)"
        figures = f"{r['success_mean']:.3f} | {r['greedy_efficiency']:.2f} | {r['score']:.3f}"
        lines.append(f"| {r['number']} | `{changes}` | {figures} |")
    lines += ["", f"Best: trial {best['number']}, `{json.dumps(best['changes'], sort_keys=True)}`.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", choices=sorted(SPACE), required=True)
    parser.add_argument("--trials", type=int, default=10, help="Optuna trials (default 10)")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per world and seed (default 200)")
    parser.add_argument("--worlds", nargs="+", required=True)
    parser.add_argument("--seeds", nargs="+", type=int, default=[100])
    parser.add_argument("--sampler-seed", type=int, default=0)
    parser.add_argument(
        "--physics",
        type=PhysicsMode,
        choices=list(PhysicsMode),
        default=PhysicsMode.KINEMATIC,
        help="the simulation's mode (default kinematic, the comparison's)",
    )
    parser.add_argument("--out", type=Path, default=Path("runs/tune"))
    args = parser.parse_args(argv)
    if any(s < 100 for s in args.seeds):
        parser.error("--seeds: the judged comparison uses seeds 0-99; search on seeds from 100 on")
    judged = [
        w
        for w in args.worlds
        if Path(w).stem in ("paper", "bias_trap") or "/hal/worlds/suite" in str(Path(w).resolve())
    ]
    if judged:
        parser.error(f"--worlds: {judged[0]} is a judged world; search on development worlds")
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / f"{args.algo}.jsonl"
    rows = [json.loads(line) for line in store.read_text().splitlines()] if store.exists() else []
    study = optuna.create_study(
        direction="maximize", sampler=optuna.samplers.TPESampler(seed=args.sampler_seed)
    )
    for r in rows:  # the trials already run, told to the sampler again
        study.add_trial(
            optuna.trial.create_trial(
                params=r["params"],
                distributions=_distributions(args.algo),
                value=r["score"],
            )
        )
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    while len(rows) < args.trials:
        if not rows:  # the zoo's settings first
            study.enqueue_trial({k: v for k, v in _zoo_params(args.algo).items()})
        trial = study.ask(_distributions(args.algo))
        changes = {} if not rows else to_sb3(args.algo, dict(trial.params))
        result = score(
            args.algo, changes, args.worlds, args.seeds, args.episodes, SimConfig(mode=args.physics)
        )
        study.tell(trial, result["score"])
        row = {"number": len(rows), "params": trial.params, "changes": changes, **result}
        rows.append(row)
        with store.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(f"{args.algo} trial {row['number']}: score {row['score']:.3f} {changes}", file=sys.stderr)
    text = report(args.algo, rows, args)
    (args.out / f"{args.algo}.md").write_text(text)
    print(text)
    return 0


def _distributions(algo: str) -> dict[str, optuna.distributions.BaseDistribution]:
    out: dict[str, optuna.distributions.BaseDistribution] = {}
    for name, spec in SPACE[algo].items():
        if spec[0] == "float":
            out[name] = optuna.distributions.FloatDistribution(spec[1], spec[2], log=len(spec) > 3)
        else:
            out[name] = optuna.distributions.CategoricalDistribution(list(spec[1:]))
    return out


def _zoo_params(algo: str) -> dict[str, Any]:
    """The zoo's values of the searched figures (those it sets; the space's first choice else)."""
    zoo = ZOO[algo]
    out: dict[str, Any] = {}
    for name, spec in SPACE[algo].items():
        if name == "net_arch":  # as the space names it: "400-300"
            arch = zoo.get("policy_kwargs", {}).get("net_arch")
            value = "-".join(map(str, arch)) if arch else None
        elif name == "log_std_init":
            value = zoo.get("policy_kwargs", {}).get(name)
        else:
            value = zoo.get(name)
        if value is None:  # SB3's default where the zoo leaves it
            value = {"gamma": 0.99}.get(name, spec[1])
        out[name] = value
    return out


if __name__ == "__main__":
    sys.exit(main())
