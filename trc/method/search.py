"""The search of eq. 6: where the standard normal z behind each draw s = mu + sigma z comes from.

Each alternative is a small object with ``begin`` (a new trial) and ``z`` (one draw), chosen by
name with ``LearnerConfig.exploration`` (``SEARCHES``), in the manner of stable-baselines3's
``ActionNoise``: every z is N(0, 1), so each draw is still N(w_j, sigma) as eq. 6 says; they
differ in how successive draws hang together.

- ``"step"``: a fresh z every control period (the paper's white search).
- ``"correlated"``: z(t) = rho z(t-1) + sqrt(1 - rho^2) eps(t) from z = 0 at the start of each
  trial, so the search keeps one direction for about 1 / (1 - rho) periods.
- ``"field"``: z read from a smooth random field over the arena, z(x, y), drawn once per trial
  (``search_field``): the whole path bends where the field says, and a place visited twice in
  a trial gets the same deviation (state-dependent exploration, Rückstieß et al. 2008).
- ``"held"``: a z held for a random number of periods, from a zeta distribution p(n) ~ n^-2 on
  1..``hold_max_periods`` (temporally extended exploration, Dabney et al. 2021): mostly short
  holds, now and then a long one that carries a deviation far.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from trc.method.agent import Observation

Array = npt.NDArray[np.float64]


def field_anchors(arena: tuple[float, float], spacing_m: float = 1.0) -> Array:
    """Anchor points of the search field: a grid over the arena [m]."""
    gx, gy = np.meshgrid(
        np.arange(0.0, arena[0] + 1e-9, spacing_m), np.arange(0.0, arena[1] + 1e-9, spacing_m)
    )
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def search_field(anchors: Array, weights: Array, x: float, y: float, length_m: float) -> float:
    """z(x, y) = sum_k g_k eps_k / sqrt(sum_k g_k^2), g_k = exp(-|p - q_k|^2 / (2 l^2)).

    With eps_k standard normal, z is N(0, 1) at every point and correlated over about l.
    """
    g = np.exp(-((anchors[:, 0] - x) ** 2 + (anchors[:, 1] - y) ** 2) / (2.0 * length_m * length_m))
    return float(g @ weights / math.sqrt(float(g @ g)))


def zeta_hold_probabilities(max_periods: int, exponent: float = 2.0) -> Array:
    """p(n) = n^-exponent / sum_k k^-exponent for n = 1..max_periods."""
    n = np.arange(1, max_periods + 1, dtype=np.float64)
    p = n**-exponent
    return p / p.sum()  # type: ignore[no-any-return]


class Search(Protocol):
    """Where the standard normal z of each draw of eq. 6 comes from."""

    def begin(self, rng: np.random.Generator) -> None:
        """A new trial (not called in greedy mode, which draws nothing)."""

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        """The standard normal of this period's draw."""


class StepSearch:
    """A fresh z every period (the paper's)."""

    def begin(self, rng: np.random.Generator) -> None:
        pass

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        return float(rng.standard_normal())


class CorrelatedSearch:
    """z(t) = rho z(t-1) + sqrt(1 - rho^2) eps(t), from 0 at the start of each trial."""

    def __init__(self, rho: float) -> None:
        self.rho = rho
        self.state = 0.0

    def begin(self, rng: np.random.Generator) -> None:
        self.state = 0.0

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        eps = float(rng.standard_normal())
        self.state = self.rho * self.state + math.sqrt(1.0 - self.rho * self.rho) * eps
        return self.state


class FieldSearch:
    """z from a smooth random field over the arena, one field per trial."""

    def __init__(self, arena: tuple[float, float], length_m: float) -> None:
        self.anchors = field_anchors(arena)
        self.length_m = length_m
        self.weights = np.zeros(len(self.anchors))

    def begin(self, rng: np.random.Generator) -> None:
        self.weights = rng.standard_normal(len(self.anchors))

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        return search_field(self.anchors, self.weights, obs.pose.x, obs.pose.y, self.length_m)


class HeldSearch:
    """A z held for n periods, n ~ zeta(2) on 1..max_periods, then a fresh one."""

    def __init__(self, max_periods: int) -> None:
        self.probabilities = zeta_hold_probabilities(max_periods)
        self.value = 0.0
        self.left = 0

    def begin(self, rng: np.random.Generator) -> None:
        self.left = 0

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        if self.left <= 0:
            self.value = float(rng.standard_normal())
            self.left = 1 + int(rng.choice(len(self.probabilities), p=self.probabilities))
        self.left -= 1
        return self.value


SEARCHES = ("field", "step", "correlated", "held")  # LearnerConfig.exploration
