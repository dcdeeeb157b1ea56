"""n of the search temperature T(n) = T(0) decay^n (eq. 6): what counts as a trial that cools a
neuron's search. Each schedule is a small object chosen by name (``LearnerConfig.anneal``).

- ``"trial"``: the run's trials (the paper's: T cools every time a trial starts).
- ``"goal"``: the run's trials that reached the goal, so the search stays at T(0) until the first.
- ``"success"``: per neuron, the goal trials it was on: a route that works cools, the neurons
  before a crash that keeps repeating keep their search width.
- ``"after_goal"``: the trials since the first goal, 0 until then.
"""

from __future__ import annotations

from typing import Protocol


class Counts(Protocol):
    """What a schedule reads of the learner."""

    trial: int  # trials begun so far
    goals: int  # trials that reached the goal
    first_goal: int | None  # the trial (from 0) that first reached it

    def goal_trials_of(self, j: int) -> int:
        """The goal trials neuron ``j`` was on."""
        ...


class Anneal(Protocol):
    def age(self, counts: Counts, j: int) -> int:
        """n of T(n) for neuron ``j``."""
        ...


class TrialAnneal:
    def age(self, counts: Counts, j: int) -> int:
        return counts.trial


class GoalAnneal:
    def age(self, counts: Counts, j: int) -> int:
        return counts.goals


class SuccessAnneal:
    def age(self, counts: Counts, j: int) -> int:
        return counts.goal_trials_of(j)


class AfterGoalAnneal:
    def age(self, counts: Counts, j: int) -> int:
        return 0 if counts.first_goal is None else counts.trial - counts.first_goal


#: The schedules by name (``LearnerConfig.anneal``).
ANNEAL_SCHEDULES: dict[str, Anneal] = {
    "trial": TrialAnneal(),
    "goal": GoalAnneal(),
    "success": SuccessAnneal(),
    "after_goal": AfterGoalAnneal(),
}
ANNEALS = tuple(ANNEAL_SCHEDULES)
