"""The learning component (the paper's sections 3.2-3.3, eqs. 3 and 6-14).

A growing network of RBF neurons, winner-take-all: neuron j has a centre c_j in situation
space, a prototype action p_j (a turn rate, from the bias component), a utility u_j (the
critic) and a weight w_j (the mean of the actor's Gaussian search around p_j). Each update rule
is a small pure function named after its equation; ``Learner`` holds the state and plays the
``trc.method.agent.Controller`` protocol.

Open points, decided (see the parameters' comments for values):

- Σ is compared with the squared distance of eq. 7, over inputs normalized as depth / 6 m
  (``depth_scale_m``), heading as the point (cos theta, sin theta) / pi, position / arena size.
  The heading is eq. 3's theta' taken on the circle: two headings a small angle apart are as far
  apart as they would be as theta / pi, and +-180 deg are one direction (as theta / pi they would
  be 2 apart, two distant situations for a robot heading west). So the situation has nine
  numbers, eq. 3's eight with theta' in two.
- f(u) falls as the utility rises (Gullapalli's SRV): f(u) = 1 / (1 + exp(k (u - u_0))), so a
  neuron that expects little punishment searches little.
- The characteristic eligibility is (s - mu) / sigma (Williams' (s - mu) / sigma^2 blows up as
  annealing shrinks sigma).
- After a collision or at the goal the next state's utility is 0. A trial cut off at the step
  limit bootstraps from the utility of the state it stopped in (the winner's, or where that state
  is novel the trainer's terms a new neuron would start with), adding no neuron and asking no
  bias for a state no action follows.
- An error-driven split adds a neuron at the previous situation with the bias component's
  action there; every call of the bias component counts as an intervention. A situation that is
  the winner's own centre (a neuron made in this very step) is not split off it, which would
  only copy the neuron: its utility is updated instead.
- The eligibility of eqs. 11-12 is taken for the draw the robot drove, s = a - p_j with a
  clipped to the turn-rate limit, so REINFORCE credits the action that earned the
  reinforcement.
- The back-up along a successful trajectory is a backward sweep of the same TD rule, off by
  default: with it the bias went quiet later (trial 35 against 24, median of 4 seeds).
- Prototypes replaced by the actual actions along a trajectory whose R beats R_max get w = 0.
- The search (``exploration = "field"``): every draw of eq. 6 is s ~ N(w_j, sigma), but the
  standard normal behind it is read from one smooth random field z(x, y) over the arena, drawn
  once per trial (``search_field``), so a trial bends its whole path one way and tries one
  alternative route (state-dependent exploration, Rückstieß et al. 2008). The paper draws s
  afresh every move (``exploration = "step"``, the preset ``PRESETS["paper"]``).

The defaults, measured with ``trc reproduce`` on paper.toml (medians of 10 seeds; the setting
was chosen with seeds 0-49 and judged on seeds 50-69, used for nothing else):

- With the paper's white search (preset "paper": depth / 2 m, T(n) = 0.3 * 0.93^n, f_center -1,
  beta 0.05 / 0.01) the learner keeps the bias's route: greedy 10.95 m = the bias's 10.95 m
  (3 of 10 seeds 1 % shorter). Its s, median 0.01-0.04 rad/s after trial 10 and white over
  0.5 s periods, cannot move a path by a metre.
- The field search with t_decay 0.9 and f_center 0 shortens it (10.80 m, 6 of 10 seeds on
  seeds 10-29) but moves the path through situations the network has not seen: 1.5-2 bias
  calls per trial after trial 20, 550-600 neurons. Most of that novelty is in the depths
  (80-90 % of the squared distance of late novel situations): over 2 m a 0.14 m change of one
  sonar is novel by itself. Over 6 m the calls fall to 0 and the network to about 230 neurons.
- REINFORCE's weights then make the greedy path worse: with the field, the eligibility z is the
  same sign over a stretch of the path and the per-step TD errors are noisy, so w_j gathers a
  coherent drift; zeroing w after training raised the greedy R on 7 of 8 seeds. With beta_r
  0.01, beta_p 0.002 the prototype replacement does the optimization: on seeds 50-59 greedy
  10.72 m against the bias's 10.95 (7 of 10 seeds 1 % shorter), first success 4, success over
  trials 31-50 1.00, no bias calls after trial 20; seeds 60-69: 10.80 m, 7 of 10, 9.5, 1.00, 0.
- Around them (seeds 20-27): depth / 4 m or / 8 m, 4 and 3 of 8 seeds shorter against 6.
  t_decay 0.85 is better on paper.toml (seeds 70-79: 10.65 m, 10 of 10 shorter, bias quiet
  after trial 19, 167 neurons; 0.9 on them: 10.72 m, 7 of 10, 27, 210) but reaches the goal
  on bias_trap.toml on 1 of 10 seeds against 3.
- Measured again with today's code (the bias's decided turn, the heading on the circle;
  docs/reproduce/): seeds 0-9 greedy 10.72 m, 8 of 10 seeds shorter than the bias's 10.95 m;
  held-out seeds 200-209 11.10 m, 3 shorter and 5 longer, one seed repeating a crash.
- Σ = 0.005, η_p = 0.25 (with the paper's search): with Σ = 0.01 a neuron spans about 0.7 m of
  the arena, its stale prototype steers the robot into the box; with η_p = 0.02 the cost of a
  crash barely reached the neurons before it, and the robot crashed at the same place 46
  trials running.

Other variants of the search, off by default:

- ``exploration = "correlated"``: the standard normal behind s follows an AR(1) process
  (correlation rho per period), so a deviation lasts long enough to move the path.
- ``anneal = "success"``: n of T(n) counts, per neuron, the trials that reached the goal with
  that neuron on the path. Neurons on a route that works cool down; the ones before a crash
  that keeps repeating keep their search width, where the global T(n) had made it too small
  to escape. With the paper's search, "correlated", t_decay 0.7, rho 0.8: on shortcut.toml 9
  of 10 seeds succeed in every trial 31-50 against 5 with the paper's settings. With the field
  search (depth / 2 m) it failed: new neurons search at T(0) for ever (success 0.05, 4 seeds).
- ``anneal = "goal"``: n of T(n) counts the run's trials that reached the goal, so the search
  stays at T(0) until the first success. On bias_trap.toml (seeds 10-17) 7 of 8 seeds reached
  the goal within 50 trials against 3 of 8, but late (median first success trial 37), and
  success over trials 31-50 stayed at 0.08-0.12 (t_decay 0.7-0.9).

For worlds the bias cannot pass (docs/learner.md, "Learning where the bias fails"), off by
default: ``failure_utility`` (u_i(t+1) after a crash, charged to the neuron that drove into it
instead of splitting it off), ``anneal = "after_goal"`` (T stays at T(0) until the first goal),
``exploration = "held"``, ``count_gain`` (a count of failed trials over cells of the estimated
position widens the search there), ``consolidate`` and ``sigma_inherit``. None alone helps on
bias_trap.toml; together, the preset ``PRESETS["detour"]`` (after_goal, gamma 0.8, t_decay
0.85, Delta -5), chosen on seeds 100-109, keeps the way round the U on 7 of 10 held-out seeds
(200-209) against 3 with the defaults and leaves paper.toml's figures as they were. On the
committed suite it keeps the goal on more of the worlds the bias misses (steady runs 0.56
against 0.40) but on fewer of those it reaches (0.92 against 0.97), so the defaults stay.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from trc.method.search import (
    SEARCHES,
    CorrelatedSearch,
    FieldSearch,
    HeldSearch,
    Search,
    StepSearch,
)
from trc.method.trainer import Outcome

if TYPE_CHECKING:
    from trc.method.agent import Observation, Trial

Array = npt.NDArray[np.float64]

N_INPUTS = 9  # eq. 3: five depths, the heading as cos and sin, x, y


ANNEALS = ("trial", "goal", "success", "after_goal")  # LearnerConfig.anneal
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
}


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
    anneal: str = "trial"  # n of T(n): "trial", "goal", "success" or "after_goal" (Learner._age)
    exploration: str = "field"  # the search of eq. 6: "field", "step", "correlated", "held" (method.search)
    rho: float = 0.9  # correlation of successive search draws with exploration "correlated" [1 per period]
    field_length_m: float = 1.0  # length scale of the search field with exploration "field" [m]
    hold_max_periods: int = 20  # longest hold of a draw with exploration "held" [control periods]
    failure_utility: float = 0.0  # u_fail: u_i(t+1) of eq. 8 after a crash, charged to u_j, no split [1]
    consolidate: float = 0.0  # κ: a goal trial short of R_max pulls p_j toward its actions by κ per move [1]
    sigma_inherit: float = 0.0  # Σ_i: a novel situation this near a centre takes its prototype [normalized^2]
    count_gain: float = 0.0  # ν: sigma times 1 + ν sqrt(N), N the failed trials through the cell [1]
    count_cell_m: float = 1.0  # side of the cells of the estimated position N counts over [m]
    max_turn_rate_rps: float = math.pi / 9  # actions are clipped to +- this [rad/s]
    depth_scale_m: float = 6.0  # D' = D / this in the situation of eq. 3 [m]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "backup":
                if not isinstance(value, bool):
                    raise ValueError(f"LearnerConfig.backup: expected true or false, got {value!r}")
            elif f.name in ("anneal", "exploration"):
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
        if self.anneal not in ANNEALS:
            raise ValueError(
                f"LearnerConfig.anneal: expected one of {', '.join(map(repr, ANNEALS))}, got {self.anneal!r}"
            )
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
        if self.exploration not in SEARCHES:
            raise ValueError(
                f"LearnerConfig.exploration: expected one of {', '.join(map(repr, SEARCHES))}, "
                f"got {self.exploration!r}"
            )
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


PRESETS: dict[str, dict[str, Any]] = {
    # the paper's search: a fresh draw of s every move, and the settings measured with it
    "paper": {
        "exploration": "step",
        "t_decay": 0.93,
        "f_center": -1.0,
        "depth_scale_m": 2.0,
        "beta_r": 0.05,
        "beta_p": 0.01,
    },
    # for worlds the bias cannot pass: search wide until the first goal, then cool faster; a
    # longer horizon, and a crash's TD error charged to the neuron before it rather than split
    # off (measured in docs/learner.md)
    "detour": {
        "anneal": "after_goal",
        "gamma": 0.8,
        "t_decay": 0.85,
        "delta_split": -5.0,
    },
}


def learner_config(text: str, where: str = "--learner") -> LearnerConfig:
    """A ``LearnerConfig`` from a preset's name or a JSON object of fields changed from the
    defaults; the object's ``"preset"`` names the preset its other fields change."""
    if text in PRESETS:
        return LearnerConfig(**PRESETS[text])
    try:
        changes = json.loads(text)
    except json.JSONDecodeError:
        changes = None
    if not isinstance(changes, dict):
        raise ValueError(
            f"{where}: expected a preset ({', '.join(PRESETS)}) or a JSON object of LearnerConfig "
            f"fields, got {text!r}"
        )
    preset = changes.pop("preset", None)
    if preset is not None and (not isinstance(preset, str) or preset not in PRESETS):
        raise ValueError(f"{where}: preset: expected one of {', '.join(PRESETS)}, got {preset!r}")
    names = {f.name for f in dataclasses.fields(LearnerConfig)}
    unknown = sorted(set(changes) - names)
    if unknown:
        raise ValueError(f"{where}: {unknown[0]}: expected one of {', '.join(sorted(names))}")
    try:
        return LearnerConfig(**{**(PRESETS[preset] if preset is not None else {}), **changes})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


# -- the rules, as pure functions -----------------------------------------------------------------
def situation(
    depths: Array, heading: float, x: float, y: float, arena: tuple[float, float], depth_scale_m: float
) -> Array:
    """Eq. 3: x = (D'_1..D'_5, theta', x'_r, y'_r): depths / depth_scale_m, the heading theta' as
    (cos theta, sin theta) / pi (two numbers), position / arena size."""
    d0, d1, d2, d3, d4 = depths.tolist()
    s = depth_scale_m
    return np.array(
        (d0 / s, d1 / s, d2 / s, d3 / s, d4 / s, math.cos(heading) / math.pi, math.sin(heading) / math.pi)
        + (x / arena[0], y / arena[1])
    )


def winner(centres: Array, x: Array) -> tuple[int, float]:
    """Eq. 7: the neuron with the nearest centre and its squared distance d = (c - x)^T (c - x)."""
    d = ((centres - x) ** 2).sum(axis=1)
    j = int(np.argmin(d))
    return j, float(d[j])


def temperature(trial: int, cfg: LearnerConfig) -> float:
    """T(n) = T(0) decay^n [rad/s], n the trial number from 0."""
    return cfg.t0 * cfg.t_decay**trial


def search_width(u: float, trial: int, cfg: LearnerConfig) -> float:
    """Eq. 6: sigma = T(n) f(u_j), f falling from 1 to 0 as the utility rises."""
    z = cfg.f_slope * (u - cfg.f_center)
    f = 1.0 / (1.0 + math.exp(min(z, 700.0)))
    return temperature(trial, cfg) * f


def td_error(r: float, u_next: float, u_prev: float, gamma: float) -> float:
    """Eq. 8: delta = r(t+1) + gamma u_i(t+1) - u_j(t)."""
    return r + gamma * u_next - u_prev


def utility_update(u: float, delta: float, cfg: LearnerConfig) -> float:
    """Eqs. 9-10: u + eta_r delta if delta > 0, else u + eta_p delta."""
    return u + (cfg.eta_r if delta > 0 else cfg.eta_p) * delta


def eligibility(s: float, mu: float, sigma: float) -> float:
    """Characteristic eligibility of w_j: (s - mu) / sigma, 0 where sigma is 0."""
    return (s - mu) / sigma if sigma > 0 else 0.0


def weight_update(w: float, delta: float, e: float, cfg: LearnerConfig) -> float:
    """Eqs. 11-12: w + beta_r delta e if delta > 0, else w + beta_p delta e."""
    return w + (cfg.beta_r if delta > 0 else cfg.beta_p) * delta * e


def centre_shift(c: Array, x: Array, epsilon: float) -> Array:
    """Eq. 13: c + epsilon (x - c)."""
    return c + epsilon * (x - c)


# -- the network ----------------------------------------------------------------------------------
def _centres(capacity: int) -> Array:
    """Room for ``capacity`` centres, column-major (``Network``)."""
    return np.zeros((capacity, N_INPUTS), order="F")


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
    cooled: Array = field(default_factory=lambda: np.zeros(64))  # goal trials each neuron was on
    size: int = 0

    @classmethod
    def from_arrays(
        cls, centres: Array, prototypes: Array, utilities: Array, weights: Array, cooled: Array
    ) -> Network:
        """A network holding the given neurons (as saved in a checkpoint)."""
        n = len(prototypes)
        capacity = max(64, 1 << max(n - 1, 0).bit_length())
        net = cls(
            _centres(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            np.zeros(capacity),
            n,
        )
        net.centres[:n], net.prototypes[:n], net.utilities[:n], net.weights[:n], net.cooled[:n] = (
            centres,
            prototypes,
            utilities,
            weights,
            cooled,
        )
        for j in range(n):  # as ``move`` computes them, so a restored network is the saved one
            c = net.centres[j]
            net.sq_norms[j] = float(c @ c)
        return net

    def add(self, c: Array, p: float, u: float) -> int:
        """A new neuron (c, p, u, w = 0); its index."""
        if self.size == len(self.prototypes):
            grow = len(self.prototypes)
            centres = _centres(2 * grow)
            centres[:grow] = self.centres
            self.centres = centres
            for name in ("prototypes", "utilities", "weights", "sq_norms", "cooled"):
                setattr(self, name, np.concatenate([getattr(self, name), np.zeros(grow)]))
        j = self.size
        self.prototypes[j] = p
        self.utilities[j] = u
        self.weights[j] = 0.0
        self.cooled[j] = 0.0
        self.size += 1
        self.move(j, c)
        return j

    def copy(self) -> Network:
        """An independent copy of the live neurons."""
        n = self.size
        return Network.from_arrays(
            self.centres[:n], self.prototypes[:n], self.utilities[:n], self.weights[:n], self.cooled[:n]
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


@dataclass(frozen=True)
class Snapshot:
    """The learner's state between trials."""

    net: Network
    trial: int
    r_max: float
    rng_state: dict[str, Any]
    goals: int
    first_goal: int | None  # the trial (from 0) that first reached the goal
    fail_counts: Array  # failed trials through each cell of the estimated position


def count_grid(arena: tuple[float, float], cell_m: float) -> tuple[int, int]:
    """Cells along x and y of the arena [m] in squares of ``cell_m`` [m]."""
    return max(1, math.ceil(arena[0] / cell_m)), max(1, math.ceil(arena[1] / cell_m))


#: The searches of eq. 6 by ``LearnerConfig.exploration``: each made from the config and the arena.
SEARCH_MAKERS: dict[str, Callable[[LearnerConfig, tuple[float, float]], Search]] = {
    "field": lambda cfg, arena: FieldSearch(arena, cfg.field_length_m),
    "step": lambda cfg, arena: StepSearch(),
    "correlated": lambda cfg, arena: CorrelatedSearch(cfg.rho),
    "held": lambda cfg, arena: HeldSearch(cfg.hold_max_periods),
}


def make_search(cfg: LearnerConfig, arena: tuple[float, float]) -> Search:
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


# -- the learner ------------------------------------------------------------------------------------
@dataclass(slots=True)
class Step:
    """What the learner remembers of one move along the trajectory."""

    neuron: int
    x: Array
    action: float  # the actual (clipped) turn rate a = p_j + s [rad/s]
    r: float = 0.0  # the reinforcement the move earned
    cell: tuple[int, int] = (0, 0)  # the count cell of the estimated position (count_gain)


class Learner:
    """The growing RBF actor-critic, as a ``trc.method.agent.Controller``.

    Args:
        arena: the world's extent, to normalize positions [m].
        bias: the bias component's action for an observation (``None``: zero prototype, for
            comparison runs without bias).
        trainer_terms: the trainer's terms at an observation, to initialize utilities.
        rng: the only source of exploration noise.
    """

    def __init__(
        self,
        cfg: LearnerConfig,
        arena: tuple[float, float],
        bias: Callable[[Observation], float] | None,
        trainer_terms: Callable[[Observation], float],
        rng: np.random.Generator,
    ) -> None:
        self.cfg = cfg
        self.arena = arena
        self.bias = bias
        self.trainer_terms = trainer_terms
        self.rng = rng
        self.net = Network()
        self.trial = 0  # n, trials begun so far
        self.goals = 0  # trials that reached the goal
        self.first_goal: int | None = None  # n of the first trial that reached it
        self.fail_counts = np.zeros(count_grid(arena, cfg.count_cell_m))  # failed trials per cell
        self.r_max = -math.inf  # best R of a trajectory that reached the goal
        self.greedy = False  # deterministic mode: sigma = 0, no learning, no growth
        self.bias_calls = 0
        self._steps: list[Step] = []
        self._current = -1  # winner for the current situation
        self._x = np.zeros(N_INPUTS)
        self._obs: Observation | None = None
        self._s = self._mu = self._sigma = 0.0
        self._greedy_bias = 0.0  # the bias's action for a novel situation in greedy mode
        self.search = make_search(cfg, arena)

    # -- helpers -----------------------------------------------------------------------------
    def situation_of(self, obs: Observation) -> Array:
        p = obs.pose
        return situation(obs.depths, p.theta, p.x, p.y, self.arena, self.cfg.depth_scale_m)

    def _ask_bias(self, obs: Observation) -> float:
        self.bias_calls += 1
        return 0.0 if self.bias is None else float(self.bias(obs))

    def _add(self, x: Array, obs: Observation) -> int:
        return self.net.add(x, self._ask_bias(obs), float(self.trainer_terms(obs)))

    def _winner_or_new(self, x: Array, obs: Observation) -> int:
        """Eq. 7; a distance-driven new neuron when the situation is novel.

        In greedy mode the network does not grow: a novel situation is left to the bias
        component (-1 marks it), as the learner would consult it there.
        """
        j, d = self.net.winner(x)
        novel = j < 0 or d > self.cfg.sigma_width
        inherits = novel and j >= 0 and d <= self.cfg.sigma_inherit
        if self.greedy:
            if novel and not inherits:
                self._greedy_bias = self._ask_bias(obs)
                return -1
            return j
        if inherits:  # near a known situation: its prototype, not the bias's
            return self.net.add(x, float(self.net.prototypes[j]), float(self.trainer_terms(obs)))
        if novel:
            j = self._add(x, obs)
        return j

    def _draw(self, mu: float, sigma: float, obs: Observation) -> float:
        """s ~ N(mu, sigma) of eq. 6, as mu + sigma z with z standard normal from the search
        (``LearnerConfig.exploration``, ``trc.method.search``); nothing is drawn with sigma = 0."""
        if sigma <= 0:
            return mu
        return mu + sigma * self.search.z(self.rng, obs)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        """The count cell of the estimated position (x, y) [m], clipped to the arena's."""
        nx, ny = self.fail_counts.shape
        size = self.cfg.count_cell_m
        return min(max(int(x // size), 0), nx - 1), min(max(int(y // size), 0), ny - 1)

    def _age(self, j: int) -> int:
        """n of T(n) for neuron j (``LearnerConfig.anneal``): the run's trials ("trial"), its goal
        trials ("goal"), the goal trials through neuron j ("success"), or the trials since the
        first goal, 0 until then ("after_goal")."""
        anneal = self.cfg.anneal
        if anneal == "success":
            return int(self.net.cooled[j])
        if anneal == "goal":
            return self.goals
        if anneal == "after_goal":
            return 0 if self.first_goal is None else self.trial - self.first_goal
        return self.trial

    # -- Controller protocol ---------------------------------------------------------------------
    def begin(self, obs: Observation) -> None:
        self.bias_calls = 0
        self._steps = []
        if not self.greedy:
            self.search.begin(self.rng)
        self._x = self.situation_of(obs)
        self._obs = obs
        self._current = self._winner_or_new(self._x, obs)

    def act(self, obs: Observation) -> float:
        j, net, cfg = self._current, self.net, self.cfg
        limit = cfg.max_turn_rate_rps
        if j < 0:  # greedy mode, novel situation: the bias component's action
            a = min(max(float(self._greedy_bias), -limit), limit)
            self._steps.append(Step(j, self._x, a))
            return a
        mu = float(net.weights[j])
        sigma = 0.0 if self.greedy else search_width(float(net.utilities[j]), self._age(j), cfg)
        cell = self._cell(obs.pose.x, obs.pose.y) if cfg.count_gain > 0 else (0, 0)
        if cfg.count_gain > 0 and sigma > 0:
            sigma *= 1.0 + cfg.count_gain * math.sqrt(self.fail_counts[cell])
        s = self._draw(mu, sigma, obs)
        p = float(net.prototypes[j])
        a = min(max(p + s, -limit), limit)
        self._s, self._mu, self._sigma = a - p, mu, sigma  # the draw as driven, after the clip
        self._steps.append(Step(j, self._x, a, cell=cell))  # self._x is replaced, never changed
        return a

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        self._steps[-1].r = r
        if self.greedy:
            if not outcome.terminal:
                self._x = self.situation_of(obs)
                self._current = self._winner_or_new(self._x, obs)
            return
        if outcome is Outcome.ABORTED:
            return
        net, cfg = self.net, self.cfg
        j = self._current
        x_next = self.situation_of(obs)
        if outcome is Outcome.RUNNING:
            i = self._winner_or_new(x_next, obs)
            u_next = float(net.utilities[i])
        elif outcome is Outcome.GOAL:
            i, u_next = -1, 0.0
        elif outcome in (Outcome.COLLISION, Outcome.VIRTUAL_COLLISION):
            i, u_next = -1, cfg.failure_utility
        elif outcome is Outcome.STEP_LIMIT:  # cut off: bootstrap, but nothing acts from here
            i, d = net.winner(x_next)
            novel = i < 0 or d > cfg.sigma_width
            u_next = float(self.trainer_terms(obs)) if novel else float(net.utilities[i])
            i = -1
        else:
            raise ValueError(f"Learner.feedback: expected an outcome of a trial, got {outcome!r}")
        u_j = float(net.utilities[j])
        delta = td_error(r, u_next, u_j, cfg.gamma)
        charged = cfg.failure_utility < 0 and outcome in (Outcome.COLLISION, Outcome.VIRTUAL_COLLISION)
        if delta < cfg.delta_split and not charged and not np.array_equal(net.centres[j], self._x):
            assert self._obs is not None
            self._add(self._x, self._obs)  # error driven: split the situation off neuron j
        else:
            net.utilities[j] = utility_update(u_j, delta, cfg)
            e = eligibility(self._s, self._mu, self._sigma)
            net.weights[j] = weight_update(float(net.weights[j]), delta, e, cfg)
            net.shift(j, self._x, cfg.epsilon)
        self._x, self._obs, self._current = x_next, obs, i

    def end(self, trial: Trial) -> None:
        trial.bias_calls = self.bias_calls
        trial.neurons = self.net.size
        if not self.greedy and trial.outcome is not Outcome.ABORTED:
            if trial.outcome is not Outcome.GOAL and self.cfg.count_gain > 0:
                cells = {st.cell for st in self._steps if st.neuron >= 0}
                for c in cells:
                    self.fail_counts[c] += 1.0
            if trial.outcome is Outcome.GOAL:
                self.goals += 1
                if self.first_goal is None:
                    self.first_goal = self.trial
                on_path = np.unique([st.neuron for st in self._steps if st.neuron >= 0])
                self.net.cooled[on_path] += 1.0
                if self.cfg.backup:
                    self.back_up(self._steps)
                if trial.total_reinforcement > self.r_max:
                    self.replace_prototypes(self._steps)
                    self.r_max = trial.total_reinforcement
                elif self.cfg.consolidate > 0:
                    self.consolidate(self._steps)
            self.trial += 1

    # -- snapshots: a trial the hardware aborted must not teach anything ---------------------------
    def snapshot(self) -> Snapshot:
        """A copy of everything a trial can change."""
        return Snapshot(
            self.net.copy(),
            self.trial,
            self.r_max,
            dict(self.rng.bit_generator.state),
            self.goals,
            self.first_goal,
            self.fail_counts.copy(),
        )

    def restore(self, snap: Snapshot) -> None:
        """Undo everything since ``snap`` was taken."""
        self.net = snap.net.copy()
        self.trial, self.r_max, self.goals = snap.trial, snap.r_max, snap.goals
        self.first_goal = snap.first_goal
        self.fail_counts = snap.fail_counts.copy()
        self.rng.bit_generator.state = snap.rng_state

    # -- along a successful trajectory ------------------------------------------------------------
    def back_up(self, steps: list[Step]) -> None:
        """Back up utilities from the goal: a backward sweep of eqs. 8-10 (u = 0 at the goal)."""
        u_next = 0.0
        for st in reversed(steps):
            u = float(self.net.utilities[st.neuron])
            self.net.utilities[st.neuron] = utility_update(
                u, td_error(st.r, u_next, u, self.cfg.gamma), self.cfg
            )
            u_next = float(self.net.utilities[st.neuron])

    def consolidate(self, steps: list[Step]) -> None:
        """p_j += κ (a - p_j) along a trajectory that reached the goal (``cfg.consolidate``)."""
        k = self.cfg.consolidate
        for st in steps:
            if st.neuron >= 0:
                p = float(self.net.prototypes[st.neuron])
                self.net.prototypes[st.neuron] = p + k * (st.action - p)

    def replace_prototypes(self, steps: list[Step]) -> None:
        """p_j := the actual action taken, w_j := 0, for the neurons along the trajectory."""
        for st in steps:
            self.net.prototypes[st.neuron] = st.action
            self.net.weights[st.neuron] = 0.0
