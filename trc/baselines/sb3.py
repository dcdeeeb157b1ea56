"""Deep-RL baselines from stable-baselines3 on ``trc/GoalReaching-v0``: PPO, SAC, TD3 and residual SAC.

Each is given what its own users would give it: the navigation reward and observation of
mapless navigation (``trc.envs.rewards``: an arrival bonus, a collision penalty, the progress
towards the goal; the goal's distance and angle beside the depths, all in [-1, 1]) and tuned
hyperparameters (``trc.baselines.hyperparams``: rl-zoo3's for the nearest continuous-control
task, then a small search on development worlds), PPO with ``VecNormalize`` as rl-zoo3 runs
it. ``BaselineConfig`` names each choice, so a run with the paper's reward or SB3's defaults is
one field away.

Each trains for a budget of episodes, an episode being one trial from home as in the trial loop,
counted exactly (``EpisodeBudget`` stops the training at the last one); with ``until_steady``
the budget is a cap, and the run stops at its first steady success (``trc.envs.steady.first_steady``:
90 % of the last 20 episodes at the goal). Then it drives one greedy episode from home
(``predict(deterministic=True)``, with the training's observation normalization). Residual SAC
learns a correction to the bias component's turn rate (``trc.envs.residual.ResidualBias``): the
paper's fuzzy bias, or the same on the robot's own sonar map (``bias`` with a ``map``), whose map
the training builds and the greedy episode drives on, as learning by biasing keeps its own.

Determinism: ``seed`` seeds SB3 (Python's, numpy's and torch's generators, the action spaces and
the environments' resets, which seed the robot; TD3's action noise draws from numpy's global
generator SB3 seeds), and torch runs ``torch_threads`` threads. On one CPU thread a run repeats
exactly here; PyTorch does not promise bit-identical results across thread counts, builds or
machines (its CPU kernels may sum in another order), so a run on another machine may differ in
the last bits and, through the trials, in its outcomes.

Needs the extra ``baselines`` (in trc's directory: ``pip install ".[baselines]"``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

from hal import SimConfig, World
from trc.baselines.hyperparams import SETTINGS, params
from trc.envs.observations import OBSERVATIONS
from trc.envs.rewards import REWARDS
from trc.envs.steady import is_steady
from trc.method.bias import DEFAULT_BIAS, Bias, BiasConfig
from trc.method.trainer import DEFAULT_TRAINER, TrainerConfig

ALGORITHMS = ("ppo", "sac", "td3")
OFF_POLICY = ("sac", "td3")


@dataclass(frozen=True)
class BaselineConfig:
    """One baseline run: the algorithm, its budget, its seed and what it is given."""

    algo: str  # "ppo", "sac" or "td3"
    episodes: int  # training episodes (trials from home); with ``until_steady``, the cap [1]
    seed: int = 0
    residual: bool = False  # learn a correction to the bias component's turn rate (ResidualBias)
    residual_scale: float = 1.0  # the largest correction, as a fraction of the turn-rate limit [1]
    bias: BiasConfig = DEFAULT_BIAS  # the bias a residual run corrects (with a map: on the robot's own)
    n_envs: int = 1  # PPO: environments stepped together; above 1 each in a process of its own
    torch_threads: int = 1  # torch's CPU threads (1: a run repeats exactly on this machine)
    trainer: TrainerConfig = DEFAULT_TRAINER
    settings: str = "tuned"  # the hyperparameters (``trc.baselines.hyperparams``): tuned, zoo, sb3
    hyperparameters: dict[str, Any] = field(default_factory=dict)  # changes to those settings
    sim: SimConfig = field(default_factory=SimConfig)  # the simulation's physics
    reward: str = "navigation"  # the environment's reward (``trc.envs.rewards.REWARDS``)
    observation: str = "navigation"  # its observation (``trc.envs.observations.OBSERVATIONS``)
    until_steady: bool = False  # stop at the first steady success, ``episodes`` the cap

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
        if self.bias.map is not None and not self.residual:
            raise ValueError("BaselineConfig.bias: a map bias is for a residual run: expected residual=True")
        for name, table in (("settings", SETTINGS), ("reward", REWARDS), ("observation", OBSERVATIONS)):
            if getattr(self, name) not in table:
                raise ValueError(
                    f"BaselineConfig.{name}: expected one of {', '.join(table)}, got {getattr(self, name)!r}"
                )

    def algorithm_params(self) -> dict[str, Any]:
        """The keyword arguments of the settings with this run's changes (and rl-zoo3's keys
        ``normalize``, ``noise_type``, ``noise_std`` still in them)."""
        return {**params(self.algo, self.settings), **self.hyperparameters}

    @property
    def gamma(self) -> float:
        """The agent's discount (SB3's default 0.99 where the settings leave it): the navigation
        reward's shaping is for it."""
        return float(self.algorithm_params().get("gamma", 0.99))


@dataclass
class BaselineResult:
    """What a baseline run did: its training episodes in order, and the greedy episode after."""

    episodes: list[dict[str, Any]]  # outcome, steps, total_reinforcement, path_length_m, return
    env_steps: int  # environment steps taken in training (all environments) [1]
    wall_s: float  # training and the greedy episode [s]
    greedy: dict[str, Any]  # outcome, steps, total_reinforcement, path_length_m, path_efficiency
    updates: int = 0  # gradient steps the algorithm took [1]
    steady_at: int | None = None  # episodes to the first steady success, None: not within the run
    train_s: float = 0.0  # the training alone [s]


def navigation_reward(reward: str, discount: float) -> Any:
    """The navigation reward named ``reward`` for an agent of discount ``discount`` (its own gamma),
    or ``None`` for another reward (the environment's by its name)."""
    from trc.envs.rewards import REWARDS, NavigationReward

    named = REWARDS.get(reward)
    return dataclasses.replace(named, discount=discount) if isinstance(named, NavigationReward) else None


def make_env(
    world: World | str,
    residual: bool,
    residual_scale: float,
    trainer: TrainerConfig,
    sim: SimConfig | None = None,
    reward: str = "navigation",
    observation: str = "navigation",
    discount: float = 0.99,
    bias: BiasConfig = DEFAULT_BIAS,
    base: Bias | None = None,
) -> Any:
    """The goal-reaching environment of ``world`` (a ``World`` or a file; wrapped in
    ``ResidualBias`` on ``bias``, or on ``base`` itself where given, if asked), in the simulation
    ``sim``, with the reward and observation named; the navigation reward's shaping for an agent
    of discount ``discount`` (its gamma)."""
    from trc.envs import GoalReachingEnv, ResidualBias

    env = GoalReachingEnv(
        world,
        trainer=trainer,
        robot_options={"config": sim or SimConfig()},
        reward=reward,
        observation=observation,
        navigation=navigation_reward(reward, discount),
    )
    return ResidualBias(env, scale=residual_scale, bias=bias, base=base) if residual else env


def env_of(world: World | str, cfg: BaselineConfig, base: Bias | None = None) -> Any:
    """``make_env`` for the run ``cfg`` (its residual, trainer, physics, reward, observation,
    discount and bias; a residual run on ``base`` itself where given)."""
    return make_env(
        world,
        cfg.residual,
        cfg.residual_scale,
        cfg.trainer,
        cfg.sim,
        cfg.reward,
        cfg.observation,
        cfg.gamma,
        cfg.bias,
        base,
    )


def _episode(info: dict[str, Any]) -> dict[str, Any]:
    return {
        "outcome": info["outcome"],
        "steps": info["steps"],
        "total_reinforcement": info.get("total_reinforcement"),
        "path_length_m": info.get("path_length_m"),
    }


def _budget_callback(episodes: int, until_steady: bool) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeBudget(BaseCallback):
        """Records every finished episode from the environments' final info; stops at the budget
        (or, ``until_steady``, at the first steady success)."""

        def __init__(self) -> None:
            super().__init__()
            self.records: list[dict[str, Any]] = []
            self.successes: list[int] = []
            self.steady: int | None = None

        def _on_step(self) -> bool:
            for finished, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                if finished and not self.done():
                    self.records.append(_episode(info))
                    self.successes.append(int(info["outcome"] == "goal"))
                    if self.steady is None and is_steady(self.successes):
                        self.steady = len(self.records)  # the first steady success; a fixed budget goes on
            return not self.done()

        def done(self) -> bool:
            return len(self.records) >= episodes or (until_steady and self.steady is not None)

    return EpisodeBudget()


def _build(cfg: BaselineConfig, env: Any) -> tuple[Any, Any]:
    """The SB3 model ``cfg`` asks for on ``env`` (wrapped in ``VecNormalize`` where its settings
    normalize), and the environment it trains on."""
    import numpy as np
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise
    from stable_baselines3.common.vec_env import VecNormalize

    p = cfg.algorithm_params()
    normalize = bool(p.pop("normalize", False))
    noise_type, noise_std = p.pop("noise_type", None), float(p.pop("noise_std", 0.1))
    if normalize:
        env = VecNormalize(env, gamma=float(p.get("gamma", 0.99)))
    if cfg.algo == "ppo":
        p["n_steps"] = max(1, int(p.get("n_steps", 2048)) // cfg.n_envs)
        return PPO("MlpPolicy", env, seed=cfg.seed, device="cpu", **p), env
    # the buffer never holds more than the run's steps
    p["buffer_size"] = min(int(p.get("buffer_size", 1_000_000)), cfg.episodes * cfg.trainer.max_steps)
    if noise_type is not None:
        n = env.action_space.shape[0]
        noise_cls = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[
            noise_type
        ]
        p["action_noise"] = noise_cls(mean=np.zeros(n), sigma=noise_std * np.ones(n))
    cls = SAC if cfg.algo == "sac" else TD3
    return cls("MlpPolicy", env, seed=cfg.seed, device="cpu", **p), env


def run_baseline(world: World | str, cfg: BaselineConfig) -> BaselineResult:
    """Train ``cfg.algo`` for ``cfg.episodes`` episodes in the world (or to its first steady
    success, ``cfg.until_steady``), then one greedy episode."""
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(cfg.torch_threads)
    start = time.perf_counter()
    factory = functools.partial(env_of, world, cfg)
    vec_cls = SubprocVecEnv if cfg.n_envs > 1 else DummyVecEnv
    env = make_vec_env(factory, n_envs=cfg.n_envs, seed=cfg.seed, vec_env_cls=vec_cls)
    try:
        model, env = _build(cfg, env)
        budget = _budget_callback(cfg.episodes, cfg.until_steady)
        model.learn(total_timesteps=cfg.episodes * cfg.trainer.max_steps + 1, callback=budget)
        steps = int(model.num_timesteps)
        updates = int(getattr(model, "_n_updates", 0))
        normalizer = env if hasattr(env, "normalize_obs") else None
        # a map bias's map as the training left it, the first environment's (its last reset, at
        # home, scanned in too: each trial's start adds the same, and the log odds are bounded)
        base = env.get_attr("base", [0])[0] if cfg.residual and cfg.bias.map is not None else None
    finally:
        env.close()
    trained = time.perf_counter() - start
    greedy = greedy_episode(model, world, cfg, normalizer, base)
    return BaselineResult(
        budget.records, steps, time.perf_counter() - start, greedy, updates, budget.steady, trained
    )


def greedy_episode(
    model: Any, world: World | str, cfg: BaselineConfig, normalizer: Any = None, base: Bias | None = None
) -> dict[str, Any]:
    """One episode from home with the policy's deterministic action (its observations
    normalized as in training, where ``normalizer`` is the training's ``VecNormalize``; a residual
    run's bias ``base`` where given, e.g. the training's map bias, else ``cfg.bias``'s anew)."""
    env = env_of(world, cfg, base)
    try:
        obs, info = env.reset(seed=cfg.seed)
        done = False
        while not done:
            seen = normalizer.normalize_obs(obs) if normalizer is not None else obs
            action, _ = model.predict(seen, deterministic=True)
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
    settings: str = "tuned",
) -> tuple[float, float | None]:
    """Training speed of ``algo`` with the settings named [environment steps / s] over ``steps``
    steps (episodes not counted), and the share of the wall time the environment took (its steps
    and resets: the simulator, the estimator, the reward; with one environment, which runs in this
    process, else ``None``)."""
    import gymnasium
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(1)
    cfg = BaselineConfig(
        algo, max(1, steps), seed=seed, n_envs=n_envs, sim=sim or SimConfig(), settings=settings
    )
    timed: list[Any] = []

    class Timed(gymnasium.Wrapper):  # type: ignore[type-arg]
        """The environment, its steps' and resets' wall time summed in ``seconds``."""

        seconds = 0.0

        def step(self, action: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return self.env.step(action)
            finally:
                self.seconds += time.perf_counter() - t0

        def reset(self, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return self.env.reset(**kwargs)
            finally:
                self.seconds += time.perf_counter() - t0

    def factory() -> Any:
        env = env_of(world, cfg)
        if n_envs > 1:  # in processes of their own: their time is not read here
            return env
        timed.append(Timed(env))
        return timed[-1]

    env = make_vec_env(
        factory, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv
    )
    try:
        model, env = _build(cfg, env)
        t0 = time.perf_counter()
        model.learn(total_timesteps=steps)
        wall = time.perf_counter() - t0
        share = timed[0].seconds / wall if timed else None
        return float(model.num_timesteps) / wall, share
    finally:
        env.close()


def available() -> str | None:
    """Why the baselines cannot run here (the extra is not installed), or ``None``."""
    import importlib.util

    missing = [m for m in ("stable_baselines3", "torch") if importlib.util.find_spec(m) is None]
    if missing:
        how = 'in trc\'s directory: pip install ".[baselines]"'
        return f"{' and '.join(missing)} not installed ({how})"
    return None


__all__ = ["ALGORITHMS", "BaselineConfig", "BaselineResult", "available", "run_baseline", "steps_per_second"]
