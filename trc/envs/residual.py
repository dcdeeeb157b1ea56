"""Residual policy learning on the bias component (Silver et al., 2018, "Residual Policy Learning").

The wrapped environment's action is a correction c in [-1, 1]; the robot turns at

    omega = clip(b(obs) + scale * c * omega_max, -omega_max, omega_max)

where b is the bias component's turn rate (``trc.method.bias.bias_turn_rate``) at the robot's
latest observation. A policy that outputs c = 0 drives the bias component's path: the learned
part only has to learn where to deviate from it, which is the same idea as learning by biasing
with a deep-RL learner in place of the RBF network.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from trc.envs.goal_reaching import GoalReachingEnv
from trc.method.bias import DEFAULT_BIAS, BiasConfig, bias_turn_rate

Obs = npt.NDArray[np.float32]


class ResidualBias(gym.Wrapper[Obs, npt.NDArray[np.float32], Obs, npt.NDArray[np.float32]]):
    """The bias component's turn rate plus a learned correction (see the module's docstring).

    Args:
        env: a ``GoalReachingEnv``, or a wrapper of one that leaves its actions as they are.
        scale: the largest correction as a fraction of the turn-rate limit [1].
        bias: the bias component's settings.
    """

    def __init__(
        self, env: gym.Env[Obs, npt.NDArray[np.float32]], scale: float = 1.0, bias: BiasConfig = DEFAULT_BIAS
    ) -> None:
        super().__init__(env)
        if not isinstance(env.unwrapped, GoalReachingEnv):
            raise TypeError(f"ResidualBias: expected a GoalReachingEnv, got {type(env.unwrapped).__name__}")
        if not scale > 0:
            raise ValueError(f"ResidualBias.scale: expected > 0, got {scale!r}")
        self.scale = float(scale)
        self.bias = bias
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    @property
    def goal_env(self) -> GoalReachingEnv:
        env = self.env.unwrapped
        assert isinstance(env, GoalReachingEnv)
        return env

    def base_turn_rate(self) -> float:
        """The bias component's turn rate at the robot's latest observation [rad/s]."""
        obs = self.goal_env.observation
        return float(bias_turn_rate(obs.depths, obs.theta, self.bias))

    def step(self, action: npt.ArrayLike) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        c = np.asarray(action, dtype=np.float64).reshape(-1)
        if c.shape != (1,) or not np.isfinite(c[0]):
            raise ValueError(f"step: action: expected one finite number in [-1, 1], got {action!r}")
        limit = self.goal_env.turn_rate_limit
        correction = min(max(float(c[0]), -1.0), 1.0) * self.scale * limit
        omega = min(max(self.base_turn_rate() + correction, -limit), limit)
        # As a float64 fraction of the limit: the robot's command quantum (1e-4 rad/s) is far
        # coarser than the rounding of omega / limit * limit, so c = 0 commands b itself.
        return self.env.step(np.array([omega / limit]))
