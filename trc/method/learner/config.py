"""The learner's parameters (``LearnerConfig``), with the paper's symbols and their units; its
alternatives (the search, the anneal, the actor's update, the prototype replacement) by name."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

from trc.method.learner.actor import ACTOR_UPDATES
from trc.method.learner.anneal import ANNEALS
from trc.method.learner.replacement import REPLACEMENTS
from trc.method.learner.search import SEARCHES
from trc.method.learner.situations import SITUATIONS

MAX_HOLD_PERIODS = 10_000  # a hold longer than any trial is no hold [control periods]
# lengths whose scale a learner can use at all: a depth scale of 1e-300 m makes every distance of
# eq. 7 overflow, a field or a cell of a micrometre a lattice or a grid of more points than memory
_BOUNDS: dict[str, tuple[float, float, str]] = {
    "depth_scale_m": (0.01, 1000.0, " m"),
    "field_length_m": (0.1, 100.0, " m"),
    "count_cell_m": (0.05, 100.0, " m"),
    "sigma_width": (1e-9, 1e3, " (normalized^2)"),
    "sigma_inherit": (0.0, 1e3, " (normalized^2)"),
    "t0": (0.0, 100.0, " rad/s"),
    "f_slope": (0.0, 1e3, ""),
    "failure_utility": (-1e6, 0.0, ""),
    "delta_split": (-1e6, 0.0, ""),
    "plan_weight": (0.0, 100.0, ""),
}


#: What a run recorded before a field existed had of it: the situation was eq. 3's alone.
UNRECORDED_LEARNER: dict[str, object] = {"situation": "paper", "plan_weight": 0.5}


@dataclass(frozen=True)
class LearnerConfig:
    """Parameters of the learner, with the paper's symbols."""

    sigma_width: float = 0.005  # Σ, receptive field (squared distance, eq. 7) [normalized^2]
    delta_split: float = -1.5  # Δ, TD error below which a neuron is split off (eq. 8) [1]
    gamma: float = 0.3  # γ, discount of the TD utility (eq. 8) [1]
    eta_r: float = 0.5  # η_r, utility rate for positive TD errors (eq. 10) [1]
    eta_p: float = 0.25  # η_p, utility rate for negative TD errors, < η_r (eq. 10) [1]
    beta_r: float = 0.01  # β_r, weight rate for positive TD errors (eq. 12) [rad/s]
    beta_p: float = 0.002  # β_p, weight rate for negative TD errors, < β_r (eq. 12) [rad/s]
    epsilon: float = 0.05  # ε, centre shift rate (eq. 13) [1]
    t0: float = 0.3  # T(0), initial search temperature (eq. 6) [rad/s]
    t_decay: float = 0.9  # T(n) = t0 * t_decay^n, per trial [1]
    f_slope: float = 3.0  # k of f(u) = 1 / (1 + exp(k (u - u0))) [1]
    f_center: float = 0.0  # u0 of f(u) [1]
    backup: bool = False  # back up utilities along a trajectory that reached the goal
    anneal: str = "trial"  # n of T(n): "trial", "goal", "success" or "after_goal" (learner.anneal)
    exploration: str = "field"  # the search of eq. 6: "field", "step", "correlated", "held" (learner.search)
    rho: float = 0.9  # correlation of successive search draws with exploration "correlated" [1 per period]
    field_length_m: float = 1.0  # length scale of the search field with exploration "field" [m]
    hold_max_periods: int = 20  # longest hold of a draw with exploration "held" [control periods]
    failure_utility: float = 0.0  # u_fail: u_i(t+1) of eq. 8 after a crash, charged to u_j, no split [1]
    consolidate: float = 0.0  # κ: a goal trial short of R_max pulls p_j toward its actions by κ per move [1]
    sigma_inherit: float = 0.0  # Σ_i: a novel situation this near a centre takes its prototype [normalized^2]
    count_gain: float = 0.0  # ν: sigma times 1 + ν sqrt(N), N the failed trials through the cell [1]
    count_cell_m: float = 1.0  # side of the cells of the estimated position N counts over [m]
    # the actor's update (eqs. 11-12, ``learner.actor``): "always", or "positive": only on a
    # positive TD error, the action beat the critic's expectation (van Hasselt and Wiering 2007, CACLA)
    actor_update: str = "always"
    # self-imitation (after Oh et al. 2018): after a trial that failed, the neurons of the best
    # trajectory so far drive its actions again (w_j := 0 about their prototypes, which hold them)
    imitate: bool = False
    # prototype replacement (and ``consolidate``) for a neuron that won several moves of the
    # trajectory (``learner.replacement``): "last", the action of its last move (the paper's "the
    # actual action"), or "mean", the mean of its moves' actions
    replacement: str = "last"
    max_turn_rate_rps: float = math.pi / 9  # actions are clipped to +- this [rad/s]
    depth_scale_m: float = 6.0  # D' = D / this in the situation of eq. 3 [m]
    # what the learner sees (``learner.situations``): "paper", eq. 3; or "plan" (default), eq. 3 and,
    # where the bias plans (its waypoint on the robot's own map), the bearing psi of where it steers,
    # so that a plan the map changed makes a novel situation and the bias is asked; with the paper's
    # bias "plan" is eq. 3 itself
    situation: str = "plan"
    plan_weight: float = 0.5  # k: psi enters as (cos psi, sin psi) k / pi with situation "plan" [1]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in ("backup", "imitate"):
                if not isinstance(value, bool):
                    raise ValueError(f"LearnerConfig.{f.name}: expected true or false, got {value!r}")
            elif f.name in ("anneal", "exploration", "actor_update", "replacement", "situation"):
                if not isinstance(value, str):
                    raise ValueError(f"LearnerConfig.{f.name}: expected a string, got {value!r}")
            elif isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"LearnerConfig.{f.name}: expected a finite number, got {value!r}")
        if not self.f_slope >= 0:
            raise ValueError(
                f"LearnerConfig.f_slope: expected >= 0 (f falls as the utility rises), got {self.f_slope!r}"
            )
        if not self.max_turn_rate_rps > 0:
            raise ValueError(f"LearnerConfig.max_turn_rate_rps: expected > 0, got {self.max_turn_rate_rps!r}")
        if not self.sigma_width > 0:
            raise ValueError(f"LearnerConfig.sigma_width: expected > 0, got {self.sigma_width!r}")
        if not self.delta_split < 0:
            raise ValueError(f"LearnerConfig.delta_split: expected < 0, got {self.delta_split!r}")
        if not 0 <= self.gamma <= 1:
            raise ValueError(f"LearnerConfig.gamma: expected in [0, 1], got {self.gamma!r}")
        if not self.eta_r > self.eta_p >= 0:
            raise ValueError(f"LearnerConfig: expected eta_r > eta_p >= 0, got {self.eta_r}, {self.eta_p}")
        if not self.beta_r > self.beta_p >= 0:
            raise ValueError(
                f"LearnerConfig: expected beta_r > beta_p >= 0, got {self.beta_r}, {self.beta_p}"
            )
        if not 0 <= self.epsilon <= 1:
            raise ValueError(f"LearnerConfig.epsilon: expected in [0, 1], got {self.epsilon!r}")
        _check_choice("actor_update", self.actor_update, ACTOR_UPDATES)
        _check_choice("replacement", self.replacement, REPLACEMENTS)
        _check_choice("anneal", self.anneal, ANNEALS)
        _check_choice("situation", self.situation, SITUATIONS)
        if not self.failure_utility <= 0:
            raise ValueError(f"LearnerConfig.failure_utility: expected <= 0, got {self.failure_utility!r}")
        if not (self.sigma_inherit == 0 or self.sigma_inherit > self.sigma_width):
            raise ValueError(
                f"LearnerConfig.sigma_inherit: expected 0 (off) or > sigma_width ({self.sigma_width}), "
                f"got {self.sigma_inherit!r}"
            )
        if not self.count_gain >= 0:
            raise ValueError(f"LearnerConfig.count_gain: expected >= 0, got {self.count_gain!r}")
        if not self.count_cell_m > 0:
            raise ValueError(f"LearnerConfig.count_cell_m: expected > 0 [m], got {self.count_cell_m!r}")
        if not 0 <= self.consolidate <= 1:
            raise ValueError(f"LearnerConfig.consolidate: expected in [0, 1], got {self.consolidate!r}")
        _check_choice("exploration", self.exploration, SEARCHES)
        if not (isinstance(self.hold_max_periods, int) and 1 <= self.hold_max_periods <= MAX_HOLD_PERIODS):
            raise ValueError(
                f"LearnerConfig.hold_max_periods: expected an integer from 1 to {MAX_HOLD_PERIODS}, got "
                f"{self.hold_max_periods!r}"
            )
        for name, (low, high, unit) in _BOUNDS.items():
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f"LearnerConfig.{name}: expected {low:g} to {high:g}{unit}, got {value!r}")
        if not 0 <= self.rho < 1:
            raise ValueError(f"LearnerConfig.rho: expected in [0, 1), got {self.rho!r}")
        if not (self.t0 >= 0 and 0 < self.t_decay <= 1):
            raise ValueError(
                f"LearnerConfig: expected t0 >= 0, 0 < t_decay <= 1, got {self.t0}, {self.t_decay}"
            )


def _check_choice(name: str, value: str, choices: Iterable[str]) -> None:
    """A ``ValueError`` where ``value`` of the field ``name`` is none of ``choices``."""
    if value not in choices:
        expected = ", ".join(map(repr, choices))
        raise ValueError(f"LearnerConfig.{name}: expected one of {expected}, got {value!r}")
