"""The paper's Figures 5-7 from a training run, and pictures written to files (``save_figure``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hal import World
from trc.experiment.atomic import atomic_path
from trc.experiment.run.files import TrialRow, success
from trc.method.controller import Trial
from trc.method.trainer import Outcome
from trc.worlds.drawing import Figure, draw_path, draw_robot, draw_shortest, plt, world_axes
from trc.worlds.planning import path_efficiency

if TYPE_CHECKING:  # drawn only where a run planned on the map
    from trc.method.map.bias import MapBias


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` atomically (a temporary file, then a rename)."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


OUTCOME_STYLE = {
    "collision": ("x", "tab:red"),
    "virtual_collision": ("v", "tab:orange"),
    "step_limit": ("s", "tab:gray"),
    "aborted": ("D", "black"),
}


def _length(trial: Trial) -> str:
    """The path's length, or what is drawn where the robot has no truth (over CAN)."""
    return "estimated path" if trial.path_length_m is None else f"{trial.path_length_m:.2f} m"


def _summary(trial: Trial, shortest_m: float | None = None) -> str:
    """Outcome, length and R of a run; with ``shortest_m``, its path efficiency where it
    reached the goal."""
    eff = path_efficiency(shortest_m, trial.path_length_m, reached=trial.outcome is Outcome.GOAL)
    length = _length(trial) + ("" if eff is None else f" (efficiency {eff:.2f})")
    return f"{trial.outcome.value}, {length}, R = {trial.total_reinforcement:.1f}"


def trajectory_figure(world: World, greedy: Trial, bias: Trial, out: Path) -> Path:
    """Figure 5: the final greedy trajectory, with the bias component's path beside it.

    The true paths; where the robot has no truth (over CAN), the estimated ones.
    """
    fig, ax = world_axes(world, f"{world.name}: learned greedy trajectory (Figure 5)")
    shortest = draw_shortest(ax, world, world.home)
    draw_path(
        ax,
        bias.path,
        color="tab:gray",
        ls="--",
        lw=1.5,
        label=f"bias alone: {_summary(bias, shortest)}",
    )
    draw_path(
        ax,
        greedy.path,
        color="tab:blue",
        lw=2.0,
        label=f"learner: {_summary(greedy, shortest)}",
    )
    draw_robot(ax, world.home)
    ax.legend(loc="lower right", fontsize=7)
    return save_figure(fig, out)


def learning_figure(rows: list[TrialRow], out: Path, title: str = "") -> Path:
    """Figure 6: neurons per trial above; R of successful trials below, failures marked."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    n = np.array([r.trial for r in rows])
    top.plot(n, [r.neurons for r in rows], color="tab:blue", marker=".")
    top.set_ylabel("neurons")
    top.set_title(title or "network size and total reinforcement (Figure 6)")
    ok = [r for r in rows if success(r.outcome)]
    bottom.plot(
        [r.trial for r in ok],
        [r.total_reinforcement for r in ok],
        color="tab:green",
        marker="o",
        ms=4,
        label="reached the goal: R (eq. 14)",
    )
    floor = min([r.total_reinforcement for r in ok], default=-3.0)
    for outcome, (marker, color) in OUTCOME_STYLE.items():
        xs = [r.trial for r in rows if r.outcome == outcome]
        if xs:
            bottom.plot(xs, [floor - 2.0] * len(xs), ls="", marker=marker, color=color, label=outcome)
    late = [r.total_reinforcement for r in ok if r.trial > 30]
    if late:  # the paper's band: R within +-3 of its level after trial 30 (here: the median)
        level = float(np.median(late))
        bottom.fill_between(
            [30.5, rows[-1].trial + 0.5],
            level - 3.0,
            level + 3.0,
            color="tab:green",
            alpha=0.1,
            label="the paper's +-3 after trial 30, around this run's median",
        )
    bottom.set_xlabel("trial")
    bottom.set_ylabel("total reinforcement R")
    bottom.legend(fontsize=7, loc="lower right")
    return save_figure(fig, out)


def starts_figure(world: World, runs: list[tuple[str, Trial]], out: Path) -> Path:
    """Figure 7: greedy trajectories from the world's other start points."""
    fig, ax = world_axes(world, f"{world.name}: greedy trajectories from other starts (Figure 7)")
    for name, trial in runs:
        draw_path(ax, trial.path, lw=1.5, label=f"{name}: {trial.outcome.value}, {_length(trial)}")
    ax.legend(loc="lower right", fontsize=7)
    return save_figure(fig, out)


def map_figure(world: World, bias: MapBias, trials: list[Trial], out: Path, title: str = "") -> Path:
    """The robot's own map after a run (occupancy probability, black where surely occupied),
    the path planned on it from home and the trials' estimated trajectories (what the map was
    built on); the world's obstacles drawn over it in outline for comparison."""
    fig, ax = world_axes(
        world, title or f"{world.name}: the robot's own map, its plan and the trials", filled=False
    )
    p = 1.0 - 1.0 / (1.0 + np.exp(bias.grid.logodds))
    ax.imshow(
        p, origin="lower", extent=bias.grid.geometry.extent(), cmap="Greys", vmin=0.0, vmax=1.0, zorder=0
    )
    for k, trial in enumerate(trials):
        path = trial.estimated_path
        ax.plot(path[:, 0], path[:, 1], lw=0.8, alpha=0.6, color=plt.cm.viridis(k / max(len(trials) - 1, 1)))
    plan = bias.plan().path((world.home.x, world.home.y))
    ax.plot(
        plan[:, 0], plan[:, 1], color="tab:red", lw=2.0, label=f"planned from home ({bias.replans} plans)"
    )
    draw_robot(ax, world.home)
    ax.legend(loc="lower right", fontsize=7)
    return save_figure(fig, out)
