"""The learning component (the paper's sections 3.2-3.3, eqs. 3 and 6-14).

A growing network of RBF neurons, winner-take-all: neuron j has a centre c_j in situation
space, a prototype action p_j (a turn rate, from the bias component), a utility u_j (the
critic) and a weight w_j (the mean of the actor's Gaussian search around p_j). Each update rule
is a small pure function named after its equation; ``Learner`` holds the state and plays the
``trc.method.controller.Controller`` protocol.

The open points of the paper as this learner decides them (the situation's scales and the heading
on the circle, f(u), the eligibility, the step limit, the split and its winner, the back-up, the
prototype replacement, the search) are in ``docs/learner.md``, "The paper's open points, decided";
each parameter's comment gives its value.

How the defaults were measured, and what the options off by default did, is in
``docs/learner.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from trc.method.learner.actor import ACTOR_UPDATES
from trc.method.learner.anneal import ANNEAL_SCHEDULES, Anneal
from trc.method.learner.config import LearnerConfig
from trc.method.learner.network import Network, count_cells, count_grid, learner_bytes
from trc.method.learner.replacement import REPLACEMENTS
from trc.method.learner.rules import (
    SEARCH_FLOOR_RPS,
    eligibility,
    search_width,
    td_error,
    utility_update,
    weight_update,
)
from trc.method.learner.search import make_search
from trc.method.learner.situations import SITUATIONS, Situation
from trc.method.memory import check_fits
from trc.method.observation import Array, Indices, Observation
from trc.method.trainer import Outcome

if TYPE_CHECKING:
    from trc.method.controller import Trial

FAILURES = (Outcome.COLLISION, Outcome.VIRTUAL_COLLISION, Outcome.STEP_LIMIT)  # trials short of the goal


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
    bias_map: Array | None = None  # the bias's own map (a ``trc.method.map.bias.MapBias``'s), if it has one
    best_path: Indices | None = None  # the neurons of the best trajectory


@dataclass(slots=True)
class Step:
    """What the learner remembers of one move along the trajectory."""

    neuron: int
    x: Array
    action: float  # the actual (clipped) turn rate a = p_j + s [rad/s]
    r: float = 0.0  # the reinforcement the move earned
    cell: tuple[int, int] = (0, 0)  # the count cell of the estimated position (count_gain)


class Learner:
    """The growing RBF actor-critic, as a ``trc.method.controller.Controller``.

    Args:
        arena: the world's extent, to normalize positions [m].
        bias: the bias component's action for an observation (``None``: zero prototype, for
            comparison runs without bias); where it has ``begin`` and ``observe`` methods (a
            ``trc.method.bias.Bias``, e.g. the one on the robot's own map), it is told of every
            observation, asked or not.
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
        check_fits(
            learner_bytes(cfg, arena),
            f"arena {arena[0]:g} x {arena[1]:g} m: the learner's failure counts over "
            f"{count_cells(cfg, arena):.3g} cells of {cfg.count_cell_m:g} m and its search (exploration "
            f"{cfg.exploration!r})",
        )
        self.cfg = cfg
        self.arena = arena
        self.bias = bias
        self._observe: Callable[[Observation], None] | None = getattr(bias, "observe", None)
        self._begin: Callable[[Observation], None] | None = getattr(bias, "begin", None)
        self.trainer_terms = trainer_terms
        self.rng = rng
        self.situation: Situation = self.situation_for(cfg)
        self.net = Network.empty(self.situation.size)
        self.trial = 0  # n, trials begun so far
        self.goals = 0  # trials that reached the goal
        self.first_goal: int | None = None  # n of the first trial that reached it
        self.fail_counts = np.zeros(count_grid(arena, cfg.count_cell_m))  # failed trials per cell
        self.r_max = -math.inf  # best R of a trajectory that reached the goal
        self.best_path = np.zeros(0, dtype=np.int64)  # the neurons along that trajectory
        self.greedy = False  # deterministic mode: sigma = 0, no learning, no growth
        self.bias_calls = 0
        self._steps: list[Step] = []
        self._current = -1  # winner for the current situation
        self._x = np.zeros(self.situation.size)
        self._obs: Observation | None = None
        self._s = self._mu = self._sigma = 0.0
        self._greedy_bias = 0.0  # the bias's action for a novel situation in greedy mode
        self.search = make_search(cfg, arena)

    # -- helpers -----------------------------------------------------------------------------
    def situation_for(self, cfg: LearnerConfig) -> Situation:
        """The situation ``cfg`` names (``trc.method.learner.situations``), on this learner's arena
        and bias."""
        return SITUATIONS[cfg.situation](self.arena, cfg, getattr(self.bias, "waypoint", None))

    def situation_of(self, obs: Observation) -> Array:
        return self.situation(obs)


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

    def _nearer(self, x: Array, i: int, k: int) -> int:
        """Of neurons ``i`` and ``k``, the one whose centre is nearer ``x`` (eq. 7; ``i`` where
        they are as near): the winner of ``x`` once ``k`` was added after ``i`` had won it."""
        c = self.net.centres
        return k if float(((c[k] - x) ** 2).sum()) < float(((c[i] - x) ** 2).sum()) else i

    def _draw(self, mu: float, sigma: float, obs: Observation) -> float:
        """s ~ N(mu, sigma) of eq. 6, as mu + sigma z with z standard normal from the search
        (``LearnerConfig.exploration``, ``trc.method.learner.search``); nothing is drawn with sigma = 0."""
        if sigma <= 0:
            return mu
        return mu + sigma * self.search.z(self.rng, obs)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        """The count cell of the estimated position (x, y) [m], clipped to the arena's."""
        nx, ny = self.fail_counts.shape
        size = self.cfg.count_cell_m
        return min(max(int(x // size), 0), nx - 1), min(max(int(y // size), 0), ny - 1)

    @property
    def anneal(self) -> Anneal:
        """The schedule of T(n) the config names (``trc.method.learner.anneal``)."""
        return ANNEAL_SCHEDULES[self.cfg.anneal]

    def _age(self, j: int) -> int:
        """n of T(n) for neuron j, as ``LearnerConfig.anneal``'s schedule counts it
        (``trc.method.learner.anneal``)."""
        return self.anneal.age(self, j)

    @property
    def bias_map(self) -> Array | None:
        """The log-odds map of a bias on the robot's own map (``trc.method.map.bias.MapBias``),
        or ``None`` for a bias without one (the checkpoint keeps it, a snapshot copies it)."""
        grid = getattr(self.bias, "grid", None)
        return None if grid is None else grid.logodds

    @bias_map.setter
    def bias_map(self, value: Array) -> None:
        grid = getattr(self.bias, "grid", None)
        if grid is None:
            raise ValueError("Learner.bias_map: this learner's bias keeps no map")
        grid.load(value)

    def check_bias_map(self, value: Array) -> None:
        """A one-line ``ValueError`` where ``value`` is no map this learner's bias could hold (its
        grid's shape, finite log odds within its evidence clamp)."""
        grid = getattr(self.bias, "grid", None)
        if grid is None:
            raise ValueError("this learner's bias keeps no map")
        grid.check(value)

    def goal_trials_of(self, j: int) -> int:
        """The trials that reached the goal with neuron ``j`` on their path."""
        return int(self.net.goal_trials[j])

    # -- Controller protocol ---------------------------------------------------------------------
    def begin(self, obs: Observation) -> None:
        if self._begin is not None:
            self._begin(obs)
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
        if sigma < SEARCH_FLOOR_RPS:
            sigma = 0.0
        s = self._draw(mu, sigma, obs)
        p = float(net.prototypes[j])
        a = min(max(p + s, -limit), limit)
        self._s, self._mu, self._sigma = a - p, mu, sigma  # the draw as driven, after the clip
        self._steps.append(Step(j, self._x, a, cell=cell))  # self._x is replaced, never changed
        return a

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        if self._observe is not None:
            self._observe(obs)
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
        elif (
            outcome is Outcome.STEP_LIMIT and cfg.failure_utility < 0
        ):  # a failure, as the count cells have it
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
        charged = cfg.failure_utility < 0 and outcome in FAILURES
        if delta < cfg.delta_split and not charged and not np.array_equal(net.centres[j], self._x):
            assert self._obs is not None
            # error driven: split the situation off neuron j; the move is the new neuron's from now
            # on (its prototype replaced, its goal trials counted, as the path's other neurons')
            split = self._add(self._x, self._obs)
            self._steps[-1].neuron = split
            if i >= 0:  # the next situation's winner among the neurons there are now (eq. 7)
                i = self._nearer(x_next, i, split)
        else:
            net.utilities[j] = utility_update(u_j, delta, cfg)
            if ACTOR_UPDATES[cfg.actor_update].learns(delta):
                e = eligibility(self._s, self._mu, self._sigma)
                net.weights[j] = weight_update(float(net.weights[j]), delta, e, cfg)
            net.shift(j, self._x, cfg.epsilon)
        self._x, self._obs, self._current = x_next, obs, i

    def end(self, trial: Trial) -> None:
        trial.bias_calls = self.bias_calls
        trial.neurons = self.net.size
        if not self.greedy and trial.outcome is not Outcome.ABORTED:
            if trial.outcome is not Outcome.GOAL and self.cfg.imitate and self.best_path.size:
                self.net.weights[self.best_path] = 0.0  # the best route's actions, its prototypes
            if trial.outcome is not Outcome.GOAL and self.cfg.count_gain > 0:
                cells = {st.cell for st in self._steps if st.neuron >= 0}
                for c in cells:
                    self.fail_counts[c] += 1.0
            if trial.outcome is Outcome.GOAL:
                self.goals += 1
                if self.first_goal is None:
                    self.first_goal = self.trial
                on_path = np.unique([st.neuron for st in self._steps if st.neuron >= 0])
                self.net.goal_trials[on_path] += 1.0
                if self.cfg.backup:
                    self.back_up(self._steps)
                if trial.total_reinforcement > self.r_max:
                    self.replace_prototypes(self._steps)
                    self.r_max = trial.total_reinforcement
                    self.best_path = on_path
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
            None if self.bias_map is None else self.bias_map.copy(),
            self.best_path.copy(),
        )

    def restore(self, snap: Snapshot) -> None:
        """Undo everything since ``snap`` was taken."""
        self.net = snap.net.copy()
        self.trial, self.r_max, self.goals = snap.trial, snap.r_max, snap.goals
        self.first_goal = snap.first_goal
        self.fail_counts = snap.fail_counts.copy()
        self.rng.bit_generator.state = snap.rng_state
        if snap.bias_map is not None:
            self.bias_map = snap.bias_map
        if snap.best_path is not None:
            self.best_path = snap.best_path.copy()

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
        """p_j += κ (a_j - p_j) along a trajectory that reached the goal (``cfg.consolidate``),
        a_j the action taken where j won (``visit_actions``)."""
        neurons, actions = visit_actions(steps, self.cfg.replacement)
        p = self.net.prototypes[neurons]
        self.net.prototypes[neurons] = p + self.cfg.consolidate * (actions - p)

    def replace_prototypes(self, steps: list[Step]) -> None:
        """p_j := the action taken where j won (its last move's, or the mean of its moves' with
        ``replacement = "mean"``), w_j := 0, for the neurons along the trajectory."""
        neurons, actions = visit_actions(steps, self.cfg.replacement)
        self.net.prototypes[neurons] = actions
        self.net.weights[neurons] = 0.0


def visit_actions(steps: list[Step], how: str = "last") -> tuple[Indices, Array]:
    """The neurons that won along ``steps`` (greedy mode's novel situations, -1, left out) and the
    action each takes: ``how`` names the replacement (``trc.method.learner.replacement``), the
    last of its moves' actions (``"last"``) or their mean (``"mean"``)."""
    neuron = np.array([st.neuron for st in steps], dtype=np.int64)
    action = np.array([st.action for st in steps], dtype=np.float64)
    keep = neuron >= 0
    return REPLACEMENTS[how](neuron[keep], action[keep])
