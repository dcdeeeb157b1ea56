"""Residual policy learning on the bias component (Silver et al., 2018, "Residual Policy Learning").

The wrapped environment's action is a correction c in [-1, 1]; the robot turns at

    omega = clip(b(obs) + scale * c * omega_max, -omega_max, omega_max)

where b is the bias component's turn rate at the robot's latest observation: the paper's fuzzy
bias (``trc.method.bias.bias_turn_rate``), or the same on the robot's own sonar map
(``BiasConfig.map``), whose map is kept across the episodes, as learning by biasing keeps it
across its trials. A policy that outputs c = 0 drives the bias component's path: the learned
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
from trc.method.bias import DEFAULT_BIAS, Bias, BiasConfig
from trc.method.trainer import Outcome

Obs = npt.NDArray[np.float32]


class ResidualBias(gym.Wrapper[Obs, npt.NDArray[np.float32], Obs, npt.NDArray[np.float32]]):
    """The bias component's turn rate plus a learned correction (see the module's docstring).

    Args:
        env: a ``GoalReachingEnv``, or a wrapper of one that leaves its actions as they are.
        scale: the largest correction as a fraction of the turn-rate limit [1].
        bias: the bias component's settings (with a ``map``: the bias on the robot's own map).
        base: the bias itself, ``bias``'s for this robot and task if not given; a map bias's
            map is the one it holds (a greedy episode after training drives on the training's).
    """

    def __init__(
        self,
        env: gym.Env[Obs, npt.NDArray[np.float32]],
        scale: float = 1.0,
        bias: BiasConfig = DEFAULT_BIAS,
        base: Bias | None = None,
    ) -> None:
        super().__init__(env)
        if not isinstance(env.unwrapped, GoalReachingEnv):
            raise TypeError(f"ResidualBias: expected a GoalReachingEnv, got {type(env.unwrapped).__name__}")
        if not scale > 0:
            raise ValueError(f"ResidualBias.scale: expected > 0, got {scale!r}")
        self.scale = float(scale)
        self.bias = bias
        self.base: Bias = self.goal_env.agent.make_bias(bias) if base is None else base
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    @property
    def goal_env(self) -> GoalReachingEnv:
        env = self.env.unwrapped
        assert isinstance(env, GoalReachingEnv)
        return env

    def base_turn_rate(self) -> float:
        """The bias component's turn rate at the robot's latest observation [rad/s]."""
        return float(self.base(self.goal_env.observation))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        out = self.env.reset(seed=seed, options=options)
        self.base.begin(self.goal_env.observation)  # as a controller begins a trial
        return out

    def step(self, action: npt.ArrayLike) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        c = np.asarray(action, dtype=np.float64).reshape(-1)
        if c.shape != (1,) or not np.isfinite(c[0]):
            raise ValueError(f"step: action: expected one finite number in [-1, 1], got {action!r}")
        limit = self.goal_env.turn_rate_limit
        correction = min(max(float(c[0]), -1.0), 1.0) * self.scale * limit
        omega = min(max(self.base_turn_rate() + correction, -limit), limit)
        # As a float64 fraction of the limit: the robot's command quantum (1e-4 rad/s) is far
        # coarser than the rounding of omega / limit * limit, so c = 0 commands b itself.
        out = self.env.step(np.array([omega / limit]))
        episode = self.goal_env.episode
        if episode is not None and episode.outcome is not Outcome.ABORTED:  # sensed: as in a trial
            self.base.observe(self.goal_env.observation)
        return out
