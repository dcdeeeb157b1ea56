"""Gymnasium environments of the TRC robot; importing this package registers them.

::

    import gymnasium, trc.envs
    env = gymnasium.make("trc/GoalReaching-v0", world="experiments/worlds/paper.toml")

or without the import, ``gymnasium.make("trc.envs:trc/GoalReaching-v0", ...)`` (Gymnasium
imports the module named before the colon).
"""

from __future__ import annotations

import gymnasium

from trc.envs.goal_reaching import GoalReachingEnv
from trc.envs.residual import ResidualBias

ENV_ID = "trc/GoalReaching-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="trc.envs.goal_reaching:GoalReachingEnv")

__all__ = ["ENV_ID", "GoalReachingEnv", "ResidualBias"]
