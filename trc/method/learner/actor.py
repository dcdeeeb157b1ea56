"""When the actor learns (eqs. 11-12, ``LearnerConfig.actor_update``): each alternative a small
object chosen by name, as the searches (``trc.method.learner.search``) and the anneals are.

- ``"always"``: on every TD error, as the paper's eqs. 11-12 say (the default).
- ``"positive"``: only on a positive one, where the action beat the critic's expectation (van
  Hasselt and Wiering 2007, CACLA).
"""

from __future__ import annotations

from typing import Protocol


class ActorUpdate(Protocol):
    def learns(self, delta: float) -> bool:
        """Whether the actor's weight w_j is updated for the TD error ``delta`` of eq. 8."""
        ...


class EveryUpdate:
    def learns(self, delta: float) -> bool:
        return True


class PositiveUpdate:
    def learns(self, delta: float) -> bool:
        return delta > 0


#: The actor's updates by name (``LearnerConfig.actor_update``).
ACTOR_UPDATES: dict[str, ActorUpdate] = {"always": EveryUpdate(), "positive": PositiveUpdate()}
