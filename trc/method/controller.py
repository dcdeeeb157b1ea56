"""What the trial loop drives: a ``Controller`` (the learner, the bias alone, a route of one's own),
the ``Trial`` it is told of at the end, and the bias component alone as one (``BiasController``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from trc.method.bias import DEFAULT_BIAS, Bias, BiasConfig, FuzzyBias
from trc.method.observation import Array, Observation
from trc.method.trainer import Outcome


@dataclass
class Trial:
    """What one trial did."""

    outcome: Outcome
    steps: int
    total_reinforcement: float  # R (eq. 14) [1]
    path_length_m: float | None  # along the true path [m]; None without the truth
    final_error_m: float | None  # estimated against true final position [m]; None without the truth
    true_path: Array | None  # (steps + 1, 3) true x, y, theta; None without the truth
    estimated_path: Array  # (steps + 1, 3) estimated x, y, theta
    actions: Array  # (steps,) turn rates commanded [rad/s]
    rewards: Array  # (steps,) immediate reinforcements r
    bias_calls: int = 0
    neurons: int = 0
    aborted_by: str = ""  # the hardware error that ended an aborted trial
    # control periods that ended with the robot touching an obstacle or a wall while no bumper
    # was pressed (a side or back contact the trainer cannot see); None without the truth
    contacts: int | None = None
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def path(self) -> Array:
        """The true path where the backend knows it, else the estimated one (for figures)."""
        return self.true_path if self.true_path is not None else self.estimated_path


class Controller(Protocol):
    """Chooses turn rates; a learning one also learns from the reinforcement."""

    def begin(self, obs: Observation) -> None: ...

    def act(self, obs: Observation) -> float: ...

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None: ...

    def end(self, trial: Trial) -> None: ...


class BiasController:
    """The bias component alone (the paper's Figure 3): the fuzzy bias of ``cfg``, or ``bias``
    (a ``trc.method.bias.Bias``, e.g. ``Agent.make_bias``'s, which keeps its map across the
    trials it drives)."""

    def __init__(self, cfg: BiasConfig = DEFAULT_BIAS, bias: Bias | None = None) -> None:
        if bias is None and cfg.map is not None:
            raise ValueError(
                "BiasController: a bias on the map needs its robot and task: pass Agent.make_bias(cfg)"
            )
        self.cfg = cfg
        self.bias: Bias = FuzzyBias(cfg) if bias is None else bias
        self.calls = 0

    def begin(self, obs: Observation) -> None:
        self.calls = 0
        self.bias.begin(obs)

    def act(self, obs: Observation) -> float:
        self.calls += 1
        return float(self.bias(obs))

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        self.bias.observe(obs)

    def end(self, trial: Trial) -> None:
        trial.bias_calls = self.calls
