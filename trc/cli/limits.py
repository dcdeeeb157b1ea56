"""The most work a command's options may ask for: one check of every option that sets an amount of
work, before the command runs, so that a mistyped figure is one line at once, not a run that never
ends or a machine out of memory.

The limits are generous: each is about a hundred times what the measurements here use (a suite
of 50 worlds, 1,000 trials of a run, 5,000 episodes of a run until steady).
"""

from __future__ import annotations

import argparse
import math

#: option -> (least, most, what it counts): integers from the least, unless the least is a float,
#: which a number must then exceed
LIMITS: dict[str, tuple[float, float, str]] = {
    "trials": (1, 100_000, "trials"),
    "seeds": (1, 1_000, "seeds"),
    "count": (1, 1_000, "worlds"),
    "periods": (1, 1_000_000, "control periods"),
    "rounds": (1, 1_000, "rounds"),
    "cap": (1, 100_000, "trials"),
    "budget_factor": (1, 1_000, "times the trials"),
    "workers": (1, 1_024, "processes"),
    "ppo_envs": (1, 64, "environments"),
    "torch_threads": (1, 256, "threads"),
    "max_aborted": (1, 100_000, "trials"),
    "seconds": (0.0, 604_800.0, "seconds"),  # a week
}


def check_amounts(args: argparse.Namespace) -> None:
    """Raise a ``ValueError`` naming the option where an amount lies outside ``LIMITS``."""
    for dest, (low, high, unit) in LIMITS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        for v in value if isinstance(value, list) else [value]:
            flag = "--" + dest.replace("_", "-")
            if isinstance(low, float):
                if not (isinstance(v, int | float) and math.isfinite(v) and low < v <= high):
                    raise ValueError(
                        f"{flag}: expected a finite number of {unit} > {low:g} and at most {high:,g}, "
                        f"got {v!r}"
                    )
            elif isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
                raise ValueError(f"{flag}: expected an integer from {low:,} to {high:,} ({unit}), got {v!r}")
