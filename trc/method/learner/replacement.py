"""Which action a neuron takes as its prototype where it won several moves of a trajectory
(prototype replacement and ``consolidate``, ``LearnerConfig.replacement``): each alternative a
small object chosen by name.

- ``"last"``: the action of its last move (the paper's "the actual action"; the default).
- ``"mean"``: the mean of its moves' actions.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from trc.method.observation import Array, Indices


class Replacement(Protocol):
    def __call__(self, neuron: Indices, action: Array) -> tuple[Indices, Array]:
        """The neurons that won the moves (``neuron[k]`` won move k, with ``action[k]``), each
        once in ascending order, and the action each takes."""
        ...


class LastMove:
    def __call__(self, neuron: Indices, action: Array) -> tuple[Indices, Array]:
        neurons, inverse = np.unique(neuron, return_inverse=True)
        last = np.zeros(neurons.size, dtype=np.int64)
        np.maximum.at(last, inverse, np.arange(neuron.size))
        return neurons, action[last]


class MeanOfMoves:
    def __call__(self, neuron: Indices, action: Array) -> tuple[Indices, Array]:
        neurons, inverse = np.unique(neuron, return_inverse=True)
        sums = np.bincount(inverse, weights=action, minlength=neurons.size)
        return neurons, sums / np.bincount(inverse, minlength=neurons.size)


#: The replacements by name (``LearnerConfig.replacement``).
REPLACEMENTS: dict[str, Replacement] = {"last": LastMove(), "mean": MeanOfMoves()}
