"""Compare learner settings by the reproduction figures: one ``trc reproduce`` per setting.

Usage::

    python experiments/sweep_learner.py --world experiments/worlds/paper.toml --seeds 4 \\
        --out runs/sweep '{"sigma_width": 0.01}' '{"sigma_width": 0.005, "eta_p": 0.25}'

Each argument is a preset's name or a JSON object of ``LearnerConfig`` fields changed from the
defaults (as ``--learner`` takes); the table ``OUT/sweep.md`` has one row per setting (medians
over the seeds). ``--first-seed N`` runs seeds N..N+K-1, e.g. to compare settings on seeds the
defaults were not chosen on.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hal import load_world
from trc.experiment.atomic import write_text
from trc.experiment.sweep.reproduce import reproduce
from trc.experiment.run.config import TrainConfig
from trc.method.learner.presets import learner_config

COLUMNS = (
    "first_success",
    "never_succeeded",
    "bias_quiet_after",
    "neurons",
    "success_late",
    "r_spread_late",
    "bias_calls_late",
    "greedy_reached",
    "greedy_path_m",
    "bias_path_m",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="experiments/worlds/paper.toml")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds FIRST..FIRST+K-1")
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--no-bias", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("runs/sweep"))
    parser.add_argument("settings", nargs="+", help="JSON objects of LearnerConfig changes")
    args = parser.parse_args()
    world = load_world(args.world)
    lines = [
        f"# Learner settings on `{world.name}`, seeds {args.first_seed}-{args.first_seed + args.seeds - 1} "
        "(medians)",
        "",
        "| setting | " + " | ".join(COLUMNS) + " |",
        "|" + " --- |" * (len(COLUMNS) + 1),
    ]
    for k, text in enumerate(args.settings):
        try:
            learner = learner_config(text, where=f"setting {text}")
        except ValueError as exc:
            parser.error(str(exc))
        cfg = TrainConfig(trials=args.trials, no_bias=args.no_bias, learner=learner)
        s = reproduce(world, args.out / f"setting_{k}", args.seeds, cfg, first_seed=args.first_seed)
        cells = [f"{s[c]:.2f}" if isinstance(s[c], float) else str(s[c]) for c in COLUMNS]
        lines.append(f"| `{text}` | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    write_text(args.out / "sweep.md", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
