"""The comparison's figure: success rate against trials, one panel per world, a line per method."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from trc.experiment.compare.summary import by_method_world
from trc.experiment.stats import BOOTSTRAP_SEED

WINDOW = 10  # trials of the running success rate in the figure


def success_curve(successes: Sequence[int], window: int = WINDOW) -> npt.NDArray[np.float64]:
    """The running success rate over the last ``window`` trials (fewer at the start), per trial."""
    s = np.cumsum(np.asarray(successes, dtype=float))
    n = np.arange(1, len(s) + 1)
    lo = np.maximum(n - window, 0)
    before = np.concatenate([[0.0], s])[lo]
    return (s - before) / (n - lo)


PALETTE = (
    *(f"C{k}" for k in range(10)),
    "black",
    "darkgoldenrod",
    "teal",
    "indigo",
    "crimson",
    "darkolivegreen",
)  # a colour per method: matplotlib's ten, then six apart from them


def held_curves(runs: Sequence[dict[str, Any]], until_steady: bool) -> npt.NDArray[np.float64]:
    """The runs' running success rates (``success_curve``) as a (runs, trials) array. Runs of one
    budget have one length; a run that stopped at its steady success (``until_steady``) is held
    at its last rate up to the longest run, since it stopped because it was steady; else the
    runs are cut to the shortest."""
    curves = [success_curve(r["successes"]) for r in runs]
    if not until_steady:
        n = min(len(c) for c in curves)
        return np.array([c[:n] for c in curves])
    n = max(len(c) for c in curves)
    return np.array([np.concatenate([c, np.full(n - len(c), c[-1])]) for c in curves])


def figure(records: Sequence[dict[str, Any]], order: Sequence[str], out: Path, title: str) -> Path:
    """Success rate against trials, one panel per world and in it per method: the mean over its
    seeds and a 95 % bootstrap band of that mean (``held_curves``). Per world, so that methods
    run on different sets of worlds (a budget factor on some only) are never drawn as one
    average; one x scale for all panels, logarithmic beyond 100 trials."""
    from trc.experiment.run.figures import save_figure
    from trc.worlds.drawing import plt

    grouped = by_method_world(records)
    names = list(dict.fromkeys([m for m in order if m in grouped] + list(grouped)))
    worlds = list(dict.fromkeys(w for m in names for w in grouped[m]))
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    styles = ("-", "--", "-.", ":")
    cols = min(3, max(1, len(worlds)))
    rows = -(-max(1, len(worlds)) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols + 2.2, 3.3 * rows), squeeze=False, sharey=True)
    drawn: dict[str, Any] = {}
    shown: dict[str, list[int]] = {}  # per method: the runs drawn, and in how many worlds
    longest = 1
    for ax, world in zip(axes.flat, worlds, strict=False):
        for k, m in enumerate(names):
            runs = [r for r in grouped[m].get(world, []) if r["successes"]]
            if not runs:
                continue
            curves = held_curves(runs, any(r.get("until_steady") for r in runs))
            mean = curves.mean(axis=0)
            picks = rng.integers(0, len(curves), size=(500, len(curves)))
            lo, hi = np.quantile(curves[picks].mean(axis=1), [0.025, 0.975], axis=0)
            x = np.arange(1, curves.shape[1] + 1)
            color = PALETTE[k % len(PALETTE)]
            style = styles[(k + k // len(PALETTE)) % len(styles)]
            (line,) = ax.plot(x, mean, color=color, ls=style, lw=1.4)
            ax.fill_between(x, lo, hi, color=color, alpha=0.15, lw=0)
            drawn.setdefault(m, line)
            count = shown.setdefault(m, [0, 0])
            count[0] += len(runs)
            count[1] += 1
            longest = max(longest, curves.shape[1])
        ax.set_title(world, fontsize=9)
        ax.set_xlabel("trial (episode from home)", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.flat[: len(worlds)]:
        if longest > 100:
            ax.set_xscale("log")
        ax.set_xlim(1, max(longest, 2))  # one trial: a span to draw it in
        ax.set_ylim(-0.02, 1.02)
    for ax in axes.flat[len(worlds) :]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"success rate (last {WINDOW} trials)", fontsize=8)
    fig.legend(
        list(drawn.values()),
        [f"{m} ({shown[m][0]} runs, {shown[m][1]} world{'s' if shown[m][1] > 1 else ''})" for m in drawn],
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.0, 0.95),
    )
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out)
