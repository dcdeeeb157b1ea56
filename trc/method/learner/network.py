"""The learner's network: its neurons' parameters in growable arrays, and eq. 7's winner search
over them; the cells of the arena the failure counts are kept over."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from trc.method.learner.rules import N_INPUTS
from trc.method.learner.search import search_bytes
from trc.method.observation import Array

if TYPE_CHECKING:
    from trc.method.learner.config import LearnerConfig


def _centres(capacity: int, n_inputs: int = N_INPUTS) -> Array:
    """Room for ``capacity`` centres of ``n_inputs`` numbers, column-major (``Network``)."""
    return np.zeros((capacity, n_inputs), order="F")


@dataclass
class Network:
    """Neuron parameters in growable arrays (capacity doubles).

    The squared norms |c_j|^2 are kept beside the centres, so eq. 7's distances are one
    matrix-vector product: d_j = |c_j|^2 - 2 c_j . x + |x|^2. The centres are stored column by
    column (Fortran order), which halves that product's cost for nine inputs.
    """

    centres: Array = field(default_factory=lambda: _centres(64))
    prototypes: Array = field(default_factory=lambda: np.zeros(64))
    utilities: Array = field(default_factory=lambda: np.zeros(64))
    weights: Array = field(default_factory=lambda: np.zeros(64))
    sq_norms: Array = field(default_factory=lambda: np.zeros(64))
    goal_trials: Array = field(default_factory=lambda: np.zeros(64))  # goal trials each neuron was on
    size: int = 0

    @classmethod
    def from_arrays(
        cls, centres: Array, prototypes: Array, utilities: Array, weights: Array, goal_trials: Array
    ) -> Network:
        """A network holding the given neurons (as saved in a checkpoint; the situation's size is
        the centres')."""
        n = len(prototypes)
        capacity = max(64, 1 << max(n - 1, 0).bit_length())
        net = cls(
            _centres(capacity, np.shape(centres)[1]),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            n,
        )
        net.centres[:n], net.prototypes[:n], net.utilities[:n], net.weights[:n], net.goal_trials[:n] = (
            centres,
            prototypes,
            utilities,
            weights,
            goal_trials,
        )
        for j in range(n):  # as ``move`` computes them, so a restored network is the saved one
            c = net.centres[j]
            net.sq_norms[j] = float(c @ c)
        return net

    @classmethod
    def empty(cls, n_inputs: int = N_INPUTS) -> Network:
        """A network of no neurons for situations of ``n_inputs`` numbers."""
        return cls(centres=_centres(64, n_inputs))

    @property
    def n_inputs(self) -> int:
        """The numbers of a situation (of a centre)."""
        return int(self.centres.shape[1])

    def add(self, c: Array, p: float, u: float) -> int:
        """A new neuron (c, p, u, w = 0); its index."""
        if self.size == len(self.prototypes):
            grow = len(self.prototypes)
            centres = _centres(2 * grow, self.n_inputs)
            centres[:grow] = self.centres
            self.centres = centres
            for name in ("prototypes", "utilities", "weights", "sq_norms", "goal_trials"):
                setattr(self, name, np.concatenate([getattr(self, name), np.zeros(grow)]))
        j = self.size
        self.prototypes[j] = p
        self.utilities[j] = u
        self.weights[j] = 0.0
        self.goal_trials[j] = 0.0
        self.size += 1
        self.move(j, c)
        return j

    def copy(self) -> Network:
        """An independent copy of the live neurons."""
        n = self.size
        return Network.from_arrays(
            self.centres[:n], self.prototypes[:n], self.utilities[:n], self.weights[:n], self.goal_trials[:n]
        )

    def move(self, j: int, c: Array) -> None:
        """Set neuron j's centre to ``c``."""
        self.centres[j] = c
        self.sq_norms[j] = float(c @ c)

    def shift(self, j: int, x: Array, epsilon: float) -> None:
        """Eq. 13 in place: c_j += epsilon (x - c_j) (the same arithmetic as ``centre_shift``)."""
        c = self.centres[j]
        t = x - c
        t *= epsilon
        c += t
        self.sq_norms[j] = float(c @ c)

    def winner(self, x: Array) -> tuple[int, float]:
        """Eq. 7 over the live neurons; (-1, inf) when there are none.

        d_j + |x|^2 with d_j = |c_j|^2 - 2 c_j . x, as one product C (-2 x) and one sum in place.
        """
        n = self.size
        if n == 0:
            return -1, math.inf
        d = self.centres[:n] @ (-2.0 * x)
        d += self.sq_norms[:n]
        j = int(d.argmin())
        return j, max(float(d[j]) + float(x @ x), 0.0)


def count_grid(arena: tuple[float, float], cell_m: float) -> tuple[int, int]:
    """Cells along x and y of the arena [m] in squares of ``cell_m`` [m]."""
    return max(1, math.ceil(arena[0] / cell_m)), max(1, math.ceil(arena[1] / cell_m))


def count_cells(cfg: LearnerConfig, arena: tuple[float, float]) -> float:
    """How many cells the failure counts have over ``arena`` [m] (``count_grid``'s, about), known
    for any arena before anything is made."""
    return max(1.0, arena[0] / cfg.count_cell_m + 1) * max(1.0, arena[1] / cfg.count_cell_m + 1)


def learner_bytes(cfg: LearnerConfig, arena: tuple[float, float]) -> float:
    """The memory [B] a ``Learner`` needs for ``arena`` [m] beyond its network: its failure
    counts (8 bytes a cell of ``count_cell_m``) and its search's arrays (``search_bytes``)."""
    return 8.0 * count_cells(cfg, arena) + search_bytes(cfg, arena)
