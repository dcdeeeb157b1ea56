"""The search of eq. 6: where the standard normal z behind each draw s = mu + sigma z comes from.

Each alternative is a small object with ``begin`` (a new trial) and ``z`` (one draw), chosen by
name with ``LearnerConfig.exploration`` (``SEARCHES``), in the manner of stable-baselines3's
``ActionNoise``: every z is N(0, 1), so each draw is still N(w_j, sigma) as eq. 6 says; they
differ in how successive draws hang together.

- ``"step"``: a fresh z every control period (the paper's white search).
- ``"correlated"``: z(t) = rho z(t-1) + sqrt(1 - rho^2) eps(t) from z = 0 at the start of each
  trial, so the search keeps one direction for about 1 / (1 - rho) periods.
- ``"field"``: z read from a smooth random field over the arena, z(x, y), drawn once per trial
  (``search_field``, Gaussian bumps of width l on a grid l apart, l = ``field_length_m``): the
  whole path bends where the field says, and a place visited twice in a trial gets the same
  deviation (state-dependent exploration, Rückstieß et al. 2008).
- ``"held"``: a z held for a random number of periods, from a zeta distribution p(n) ~ n^-2 on
  1..``hold_max_periods`` (temporally extended exploration, Dabney et al. 2021): mostly short
  holds, now and then a long one that carries a deviation far.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from trc.method.observation import Array, Observation


def field_axes(arena: tuple[float, float], spacing_m: float) -> tuple[Array, Array]:
    """The search field's anchors, a grid over the arena ``spacing_m`` apart [m]: their x and
    their y coordinates (the anchors are every pair)."""
    return np.arange(0.0, arena[0] + 1e-9, spacing_m), np.arange(0.0, arena[1] + 1e-9, spacing_m)


def search_field(xs: Array, ys: Array, weights: Array, x: float, y: float, length_m: float) -> float:
    """z(x, y) = sum_k g_k eps_k / sqrt(sum_k g_k^2), g_k = exp(-|p - q_k|^2 / (2 l^2)), over the
    anchors q_k = (xs[i], ys[j]) with ``weights[j, i]`` = eps_k.

    With eps_k standard normal, z is N(0, 1) at every point and correlated over about l. On the
    grid the Gaussian is a product, g_k = gx_i gy_j, so the sums are gy^T W gx and |gx|^2 |gy|^2.
    """
    k = -1.0 / (2.0 * length_m * length_m)
    dx, dy = xs - x, ys - y
    gx, gy = np.exp(k * dx * dx), np.exp(k * dy * dy)
    return float(gy @ weights @ gx) / math.sqrt(float(gx @ gx) * float(gy @ gy))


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
    """z from a smooth random field over the arena, one field per trial: Gaussian bumps of width
    ``length_m`` on a grid of anchors ``length_m`` apart.

    The field is read on a lattice ``LATTICE_STEPS`` points per length (1 m beyond the arena on
    every side, where an estimate may stray), bilinearly between its points: a few Python
    operations a move instead of a dozen array operations. The lattice's rows are computed as
    the robot first needs them (the Gaussians along x and y are the arena's, computed once;
    ``begin`` only draws the weights). The interpolant differs from the field by at most about
    (h / l)^2 / 8 of its range, h the lattice step (a test checks it against ``search_field``).
    """

    LATTICE_STEPS = 20  # lattice points per field length [1]
    MARGIN_M = 1.0  # the lattice's reach beyond the arena [m]

    @classmethod
    def bytes_needed(cls, arena: tuple[float, float], length_m: float) -> float:
        """The peak [B] of the arrays ``__init__`` makes for ``arena`` [m], before it makes
        them: the lattice's Gaussians along x and y (lattice points x anchors, 8 bytes each),
        the larger one three times while it is normalized and transposed."""
        step = length_m / cls.LATTICE_STEPS
        along = [
            ((side + 2 * cls.MARGIN_M) / step + 1) * (side / length_m + 1) for side in arena
        ]  # lattice points x anchors, along x and along y
        big, small = max(along), min(along)
        return 8.0 * max(3 * big + small, 2 * (big + small))

    def __init__(self, arena: tuple[float, float], length_m: float) -> None:
        self.xs, self.ys = field_axes(arena, length_m)
        self.length_m = length_m
        self.weights = np.zeros((len(self.ys), len(self.xs)))
        self.step = length_m / self.LATTICE_STEPS
        m = self.MARGIN_M
        self.origin = (-m, -m)
        self.px = np.arange(-m, arena[0] + m + self.step, self.step)
        self.py = np.arange(-m, arena[1] + m + self.step, self.step)
        k = -1.0 / (2.0 * length_m * length_m)
        gx = np.exp(k * (self.px[:, None] - self.xs[None, :]) ** 2)  # (lattice x, anchors x)
        gy = np.exp(k * (self.py[:, None] - self.ys[None, :]) ** 2)  # (lattice y, anchors y)
        self._gx_t = np.ascontiguousarray(gx.T / np.sqrt(np.einsum("ij,ij->i", gx, gx)))  # normalized
        self._gy = gy / np.sqrt(np.einsum("ij,ij->i", gy, gy))[:, None]
        self._v = np.zeros((len(self.py), len(self.xs)))  # gy W per lattice row, per trial
        self._rows: dict[int, list[float]] = {}

    def begin(self, rng: np.random.Generator) -> None:
        self.weights = rng.standard_normal(self.weights.size).reshape(self.weights.shape)
        self._v = self._gy @ self.weights
        self._rows = {}

    def _row(self, j: int) -> list[float]:
        row = self._rows.get(j)
        if row is None:
            row = self._rows[j] = (self._v[j] @ self._gx_t).tolist()
        return row

    def z(self, rng: np.random.Generator, obs: Observation) -> float:
        pose = obs.pose
        return self.at(pose.x, pose.y)

    def at(self, x: float, y: float) -> float:
        """The field at (x, y) [m], bilinear between the lattice's points (clamped to it)."""
        h = self.step
        fx = min(max((x - self.origin[0]) / h, 0.0), len(self.px) - 1.000001)
        fy = min(max((y - self.origin[1]) / h, 0.0), len(self.py) - 1.000001)
        i, j = int(fx), int(fy)
        tx, ty = fx - i, fy - j
        row, above = self._row(j), self._row(j + 1)
        low = row[i] + tx * (row[i + 1] - row[i])
        high = above[i] + tx * (above[i + 1] - above[i])
        return low + ty * (high - low)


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


class SearchSettings(Protocol):
    """What the searches read of the learner's settings (``LearnerConfig``)."""

    @property
    def exploration(self) -> str: ...

    @property
    def field_length_m(self) -> float: ...

    @property
    def rho(self) -> float: ...

    @property
    def hold_max_periods(self) -> int: ...


#: The searches of eq. 6 by ``LearnerConfig.exploration``: each made from the settings and the arena.
SEARCH_MAKERS: dict[str, Callable[[SearchSettings, tuple[float, float]], Search]] = {
    "field": lambda cfg, arena: FieldSearch(arena, cfg.field_length_m),
    "step": lambda cfg, arena: StepSearch(),
    "correlated": lambda cfg, arena: CorrelatedSearch(cfg.rho),
    "held": lambda cfg, arena: HeldSearch(cfg.hold_max_periods),
}
SEARCHES = tuple(SEARCH_MAKERS)  # LearnerConfig.exploration
#: The memory [B] a search needs for the arena, where it grows with it (the others: nothing).
SEARCH_BYTES: dict[str, Callable[[SearchSettings, tuple[float, float]], float]] = {
    "field": lambda cfg, arena: FieldSearch.bytes_needed(arena, cfg.field_length_m),
}


def search_bytes(cfg: SearchSettings, arena: tuple[float, float]) -> float:
    """The memory [B] the search ``cfg.exploration`` names needs for ``arena`` [m]."""
    estimate = SEARCH_BYTES.get(cfg.exploration)
    return 0.0 if estimate is None else estimate(cfg, arena)


def make_search(cfg: SearchSettings, arena: tuple[float, float]) -> Search:
    """The search ``cfg.exploration`` names, for a world of extent ``arena`` [m]; a
    ``ValueError`` for a name no search has."""
    try:
        maker = SEARCH_MAKERS[cfg.exploration]
    except KeyError:
        raise ValueError(
            f"make_search: exploration: expected one of {', '.join(map(repr, SEARCH_MAKERS))}, got "
            f"{cfg.exploration!r}"
        ) from None
    return maker(cfg, arena)
