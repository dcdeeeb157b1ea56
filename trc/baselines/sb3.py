"""Deep-RL baselines from stable-baselines3 on ``trc/GoalReaching-v0``: PPO, SAC and residual SAC.

Each trains for a budget of episodes, an episode being one trial from home as in the trial loop,
counted exactly (``EpisodeBudget`` stops the training at the last one), with SB3's default
hyperparameters for the algorithm but PPO's rollout: 256 steps per update instead of 2048 per
environment, which would be more than a budget of 50 episodes holds (they end in some 25 steps
while the policy is poor), so that PPO would never update; then drives one greedy episode from home
(``predict(deterministic=True)``). Residual SAC learns a correction to the bias component's turn
rate (``trc.envs.residual.ResidualBias``).

Determinism: ``seed`` seeds SB3 (Python's, numpy's and torch's generators, the action spaces and
the environments' resets, which seed the robot), and torch runs ``torch_threads`` threads. On
one CPU thread a run repeats exactly here; PyTorch does not promise bit-identical results across
thread counts, builds or machines (its CPU kernels may sum in another order), so a run on another
machine may differ in the last bits and, through the trials, in its outcomes.

Needs the extra ``baselines`` (``pip install -e ".[baselines]"``).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

from hal import SimConfig, World
from trc.method.trainer import DEFAULT_TRAINER, TrainerConfig

ALGORITHMS = ("ppo", "sac")
PPO_ROLLOUT_STEPS = 256  # PPO's steps per update, over all its environments (batch 64, 10 epochs)


@dataclass(frozen=True)
class BaselineConfig:
    """One baseline run: the algorithm, its budget and its seed."""

    algo: str  # "ppo" or "sac"
    episodes: int  # training episodes (trials from home) [1]
    seed: int = 0
    residual: bool = False  # learn a correction to the bias component's turn rate (ResidualBias)
    residual_scale: float = 1.0  # the largest correction, as a fraction of the turn-rate limit [1]
    n_envs: int = 1  # PPO: environments stepped together; above 1 each in a process of its own
    torch_threads: int = 1  # torch's CPU threads (1: a run repeats exactly on this machine)
    trainer: TrainerConfig = DEFAULT_TRAINER
    hyperparameters: dict[str, Any] = field(default_factory=dict)  # changes to SB3's defaults
    sim: SimConfig = field(default_factory=SimConfig)  # the simulation's physics

    def __post_init__(self) -> None:
        if self.algo not in ALGORITHMS:
            raise ValueError(
                f"BaselineConfig.algo: expected one of {', '.join(ALGORITHMS)}, got {self.algo!r}"
            )
        for name in ("episodes", "n_envs", "torch_threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"BaselineConfig.{name}: expected an integer >= 1, got {value!r}")
        if self.n_envs > 1 and self.algo != "ppo":
            raise ValueError(
                f"BaselineConfig.n_envs: expected 1 for {self.algo} (off-policy), got {self.n_envs}"
            )
        if not self.residual_scale > 0:
            raise ValueError(f"BaselineConfig.residual_scale: expected > 0, got {self.residual_scale!r}")


@dataclass
class BaselineResult:
    """What a baseline run did: its training episodes in order, and the greedy episode after."""

    episodes: list[dict[str, Any]]  # outcome, steps, total_reinforcement, path_length_m
    env_steps: int  # environment steps taken in training (all environments) [1]
    wall_s: float  # training and the greedy episode [s]
    greedy: dict[str, Any]  # outcome, steps, total_reinforcement, path_length_m, path_efficiency
    updates: int = 0  # gradient steps the algorithm took [1]


def make_env(
    world: World | str,
    residual: bool,
    residual_scale: float,
    trainer: TrainerConfig,
    sim: SimConfig | None = None,
) -> Any:
    """The goal-reaching environment of ``world`` (a ``World`` or a file; wrapped in
    ``ResidualBias`` if asked), in the simulation ``sim``."""
    from trc.envs import GoalReachingEnv, ResidualBias

    env = GoalReachingEnv(world, trainer=trainer, robot_options={"config": sim or SimConfig()})
    return ResidualBias(env, scale=residual_scale) if residual else env


def _episode(info: dict[str, Any]) -> dict[str, Any]:
    return {
        "outcome": info["outcome"],
        "steps": info["steps"],
        "total_reinforcement": info.get("total_reinforcement"),
        "path_length_m": info.get("path_length_m"),
    }


def _budget_callback(episodes: int) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeBudget(BaseCallback):
        """Records every finished episode from the environments' final info; stops at the budget."""

        def __init__(self) -> None:
            super().__init__()
            self.records: list[dict[str, Any]] = []

        def _on_step(self) -> bool:
            for finished, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                if finished and len(self.records) < episodes:
                    self.records.append(_episode(info))
            return len(self.records) < episodes

    return EpisodeBudget()


def run_baseline(world: World | str, cfg: BaselineConfig) -> BaselineResult:
    """Train ``cfg.algo`` for ``cfg.episodes`` episodes in the world, then one greedy episode."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(cfg.torch_threads)
    start = time.perf_counter()
    factory = functools.partial(make_env, world, cfg.residual, cfg.residual_scale, cfg.trainer, cfg.sim)
    vec_cls = SubprocVecEnv if cfg.n_envs > 1 else DummyVecEnv
    env = make_vec_env(factory, n_envs=cfg.n_envs, seed=cfg.seed, vec_env_cls=vec_cls)
    try:
        if cfg.algo == "ppo":
            # a rollout of PPO_ROLLOUT_STEPS over the environments, not SB3's 2048 per environment:
            # a budget of 50 episodes of about 25 steps would end before PPO's first update
            ppo = {"n_steps": max(1, PPO_ROLLOUT_STEPS // cfg.n_envs), **cfg.hyperparameters}
            model: Any = PPO("MlpPolicy", env, seed=cfg.seed, device="cpu", **ppo)
        else:
            # the buffer never holds more than the run's steps: SB3's default 1e6, where that is fewer
            bound = min(1_000_000, cfg.episodes * cfg.trainer.max_steps)
            params = {"buffer_size": bound, **cfg.hyperparameters}
            model = SAC("MlpPolicy", env, seed=cfg.seed, device="cpu", **params)
        budget = _budget_callback(cfg.episodes)
        model.learn(total_timesteps=cfg.episodes * cfg.trainer.max_steps + 1, callback=budget)
        steps = int(model.num_timesteps)
        updates = int(getattr(model, "_n_updates", 0))
    finally:
        env.close()
    greedy = greedy_episode(model, world, cfg)
    return BaselineResult(budget.records, steps, time.perf_counter() - start, greedy, updates)


def greedy_episode(model: Any, world: World | str, cfg: BaselineConfig) -> dict[str, Any]:
    """One episode from home with the policy's deterministic action."""
    env = make_env(world, cfg.residual, cfg.residual_scale, cfg.trainer, cfg.sim)
    try:
        obs, info = env.reset(seed=cfg.seed)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        out = _episode(info)
        out["path_efficiency"] = info["path_efficiency"]
        shortest = info["shortest_path_m"]
        out["shortest_path_m"] = shortest if shortest is None or math.isfinite(shortest) else None
        return out
    finally:
        env.close()


def steps_per_second(
    world: World | str,
    algo: str,
    steps: int = 2000,
    n_envs: int = 1,
    seed: int = 0,
    sim: SimConfig | None = None,
) -> float:
    """Training speed of ``algo`` [environment steps / s] over ``steps`` steps (episodes not counted)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(1)
    factory = functools.partial(make_env, world, False, 1.0, DEFAULT_TRAINER, sim)
    env = make_vec_env(
        factory, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv
    )
    try:
        if algo == "ppo":
            model: Any = PPO(
                "MlpPolicy", env, seed=seed, device="cpu", n_steps=max(64, steps // (2 * n_envs))
            )
        else:
            model = SAC("MlpPolicy", env, seed=seed, device="cpu", buffer_size=steps + 1)
        t0 = time.perf_counter()
        model.learn(total_timesteps=steps)
        return float(model.num_timesteps) / (time.perf_counter() - t0)
    finally:
        env.close()


def available() -> str | None:
    """Why the baselines cannot run here (the extra is not installed), or ``None``."""
    import importlib.util

    missing = [m for m in ("stable_baselines3", "torch") if importlib.util.find_spec(m) is None]
    if missing:
        return f'{" and ".join(missing)} not installed (pip install -e ".[baselines]")'
    return None


__all__ = ["ALGORITHMS", "BaselineConfig", "BaselineResult", "available", "run_baseline"]
