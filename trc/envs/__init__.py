"""Gymnasium environments of the TRC robot; importing this package registers them.

::

    import gymnasium, trc.envs
    env = gymnasium.make("trc/GoalReaching-v0", world="paper", reward="navigation", observation="navigation")

or without the import, ``gymnasium.make("trc.envs:trc/GoalReaching-v0", ...)`` (Gymnasium
imports the module named before the colon). The task's rewards (``rewards``), observations
(``observations``) and its rule of a steady success (``steady``) each have a module of their own.
"""

from __future__ import annotations

import gymnasium

from trc.envs.goal_reaching import GoalReachingEnv
from trc.envs.residual import ResidualBias
from trc.method.trainer import DEFAULT_TRAINER

ENV_ID = "trc/GoalReaching-v0"

if ENV_ID not in gymnasium.registry:
    # the trainer's step limit; an environment made with another trainer truncates at its own,
    # and gymnasium.make(..., max_episode_steps=N) sets the wrapper's to match
    gymnasium.register(
        id=ENV_ID,
        entry_point="trc.envs.goal_reaching:GoalReachingEnv",
        max_episode_steps=DEFAULT_TRAINER.max_steps,
    )

__all__ = ["ENV_ID", "GoalReachingEnv", "ResidualBias"]
