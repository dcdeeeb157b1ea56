"""Top-down pictures of worlds, robots and trajectories (matplotlib, no display needed): the
primitives the environment's ``render``, the figures and ``trc show`` draw with
(``trc.experiment.run.figures.save_figure`` writes a picture to a file)."""

from __future__ import annotations

import math
from typing import Any

import matplotlib
import numpy as np
import numpy.typing as npt

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (re-exported for figures)
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

from hal import Pose, World  # noqa: E402

ROBOT_HALF_M = 0.30


def world_axes(
    world: World, title: str | None = None, size: float = 7.0, filled: bool = True
) -> tuple[Figure, Axes]:
    """A figure with the arena, its obstacles (in outline where not ``filled``), home and the goal
    drawn to scale."""
    ax_w, ax_h = world.arena
    fig, ax = plt.subplots(figsize=(size, size * ax_h / ax_w + 0.6))
    draw_world(ax, world, filled)
    ax.set_title(title or f"{world.name}")
    return fig, ax


def draw_world(ax: Axes, world: World, filled: bool = True) -> None:
    w, h = world.arena
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, lw=3, ec="0.35"))
    for o in world.obstacles:
        style = {"fc": "0.55", "ec": "0.25"} if filled else {"fill": False, "ec": "tab:orange", "lw": 1.0}
        ax.add_patch(Polygon(o.footprint(), closed=True, **style))
    gx, gy = world.goal
    ax.add_patch(Circle((gx, gy), world.goal_radius, fc="tab:green", alpha=0.35, ec="tab:green"))
    ax.plot([gx], [gy], marker="*", ms=12, color="tab:green")
    ax.annotate("goal", (gx, gy + world.goal_radius + 0.1), ha="center", color="tab:green")
    for start in world.starts:
        ax.plot([start.x], [start.y], marker="o", ms=4, color="tab:purple")
    ax.set_xlim(-0.2, w + 0.2)
    ax.set_ylim(-0.2, h + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_robot(ax: Axes, pose: Pose, color: str = "tab:blue", label: str | None = None) -> None:
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    corners = [
        (pose.x + c * px - s * py, pose.y + s * px + c * py)
        for px, py in (
            (ROBOT_HALF_M, ROBOT_HALF_M),
            (-ROBOT_HALF_M, ROBOT_HALF_M),
            (-ROBOT_HALF_M, -ROBOT_HALF_M),
            (ROBOT_HALF_M, -ROBOT_HALF_M),
        )
    ]
    ax.add_patch(Polygon(corners, closed=True, fc=color, alpha=0.5, ec=color, label=label))
    ax.arrow(pose.x, pose.y, 0.4 * c, 0.4 * s, width=0.03, color=color, length_includes_head=True)


def draw_path(ax: Axes, xy: npt.ArrayLike, **style: Any) -> None:
    """A path of (k, >= 2) points [m] (x, y in the first two columns)."""
    pts = np.asarray(xy, dtype=float)
    if len(pts):
        ax.plot(pts[:, 0], pts[:, 1], **style)


def draw_shortest(ax: Axes, world: World, start: Pose, label: bool = True) -> float:
    """The shortest collision-free path from ``start`` to the goal disc, and the outlines it keeps
    to: every obstacle grown by the robot's clearance (``trc.worlds.planning.grown``) and the
    arena shrunk by it; returns the path's length [m] (inf: none, said in the legend)."""
    from trc.worlds.planning import grown, planner_for

    planner = planner_for(world)
    c = planner.clearance
    style: dict[str, Any] = {"fill": False, "ec": "0.6", "ls": ":", "lw": 0.8}
    w, h = world.arena
    ax.add_patch(
        Rectangle(
            (c, c),
            w - 2 * c,
            h - 2 * c,
            label=f"obstacles and walls grown by the robot's clearance ({c:.2f} m)" if label else None,
            **style,
        )
    )
    for o in world.obstacles:
        ax.add_patch(Polygon(np.asarray(grown(o, c).exterior.coords), closed=True, **style))
    path = planner.shortest(start)
    if path.exists:
        text = f"shortest path: {path.length_m:.2f} m" if label else None
        draw_path(ax, path.waypoints, color="tab:green", ls="-.", lw=1.2, label=text)
    elif label:
        ax.plot([], [], ls="", label="no collision-free path to the goal from here")
    return path.length_m


FATE_STYLES = {  # hal.sim.sonar.RayFate: colour, label
    0: ("0.7", "met nothing within the time-out"),
    1: ("tab:green", "echoed"),
    2: ("tab:red", "sent away (specular)"),
    3: ("tab:orange", "sent away, echoed back by a second surface"),
}


def draw_sonar_rays(ax: Axes, trace: Any, ideal: bool = False) -> None:
    """The rays of one reading (``hal.sim.sonar.SonarTrace``): each from its sonar to what it met,
    coloured by its fate, a reflected ray's second leg dashed, and the corners and cylinder sides
    that echoed marked; with ``ideal``, as the ideal sonar hears them (every hit echoes)."""
    fates = np.where(np.isnan(trace.bounce_end[:, 0]) & (trace.fate >= 2), 2, trace.fate)
    if ideal:
        fates = np.where(trace.fate == 0, 0, 1)
    labelled: set[int] = set()
    for j in range(len(trace.start)):
        fate = int(fates[j])
        color, label = FATE_STYLES[fate]
        ax.plot(
            [trace.start[j, 0], trace.end[j, 0]],
            [trace.start[j, 1], trace.end[j, 1]],
            color=color,
            lw=0.8,
            label=None if fate in labelled else label,
        )
        labelled.add(fate)
        if not ideal and fate >= 2 and not np.isnan(trace.bounce_end[j, 0]):
            ax.plot(
                [trace.end[j, 0], trace.bounce_end[j, 0]],
                [trace.end[j, 1], trace.bounce_end[j, 1]],
                color=color,
                lw=0.6,
                ls="--",
            )
    if not ideal and trace.edges:
        xy = np.array([point for _, point in trace.edges])
        ax.plot(
            xy[:, 0], xy[:, 1], "o", ms=5, mfc="none", mec="tab:purple", label="a corner or cylinder echoed"
        )
