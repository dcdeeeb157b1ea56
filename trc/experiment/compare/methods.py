"""The methods a comparison sets side by side, each a small object behind one protocol
(``Method``): the paper's bias component alone, the learner with and without it, learning by
biasing with the paper's bias (the learner's defaults, and the preset ``paper``; all with the
paper's trainer as their reward), the bias alone and learning by biasing with the robot's own map as the bias
(``bias-map``, ``biasing-map``), PPO, SAC and TD3 from stable-baselines3 and residual SAC (a
correction to the bias's turn rate: the paper's bias, ``residual-sac``, or the map bias,
``residual-sac-map``) with the same number of trials (episodes) and with ``factor``
times as many, each RL method with the navigation reward and observation and tuned
hyperparameters. A trial of an RL baseline is one episode from home, counted exactly. Every
method's record keeps each trial's outcome and length (``episode_outcomes``, ``episode_steps``),
what a robot pays for its learning (``trc.experiment.compare.summary``). ``methods`` picks them
by name (``METHOD_NAMES``)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from hal import SimConfig, World
from trc.method.bias import BiasConfig


class Method(Protocol):
    """One way of learning (or not) to reach the goal."""

    @property
    def name(self) -> str: ...

    @property
    def factor(self) -> int:
        """The trial budget as a multiple of the comparison's trials."""
        ...

    @property
    def bias(self) -> str | None:
        """The bias the method learns with, by ``--bias``'s name; ``None``: the comparison's."""
        ...

    def missing(self) -> str | None:
        """Why the method cannot run here (an extra not installed), or ``None``."""
        ...

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        """Train for ``trials`` trials and run greedily from home: the record's figures."""
        ...


@dataclass(frozen=True)
class RunOptions:
    """Settings shared by the methods of a comparison."""

    ppo_envs: int = 1  # PPO's environments, each in a process of its own above 1
    torch_threads: int = 1  # torch's CPU threads per job
    sim: SimConfig = field(default_factory=SimConfig)  # the simulation's physics, for every method
    # the map's settings (``--map``) of the methods on the map (``bias_of``; each names its bias)
    bias: BiasConfig = field(default_factory=BiasConfig)
    settings: str = "tuned"  # the RL baselines' hyperparameters (``trc.baselines.hyperparams``)
    until_steady: bool = False  # train to the first steady success, ``cap`` trials at most
    cap: int = 5000  # the budget with ``until_steady`` [trials (episodes)]


def _counts(outcomes: Iterable[str]) -> dict[str, int]:
    """How many trials ended in each outcome."""
    out: dict[str, int] = {}
    for o in outcomes:
        out[o] = out.get(o, 0) + 1
    return dict(sorted(out.items()))


#: a trial's outcome in one letter, as records keep every trial's (``episode_outcomes``)
OUTCOME_LETTERS = {"goal": "g", "collision": "c", "virtual_collision": "v", "step_limit": "s", "aborted": "a"}


def trials_of(outcomes: Sequence[str], steps: Sequence[int]) -> dict[str, Any]:
    """A run's trials as its record keeps them: each one's outcome as a letter (``OUTCOME_LETTERS``)
    and its length in control periods."""
    return {
        "episode_outcomes": "".join(OUTCOME_LETTERS[o] for o in outcomes),
        "episode_steps": [int(n) for n in steps],
    }


def bias_of(method: Method, options: RunOptions) -> BiasConfig:
    """The bias ``method`` learns with: its own (the paper's for one that uses none, the RL
    baselines, as their records name it), its map's settings the comparison's (``--map``)."""
    from trc.method.map.biases import bias_config

    if method.bias is None:
        return BiasConfig()
    own = bias_config(method.bias)
    # the comparison's map settings (--map) where the method's bias has a map as well
    return own if own.map is None or options.bias.map is None else options.bias


@dataclass(frozen=True)
class BiasAlone:
    """The bias component alone: ``trials`` trials from home with the training runs' per-trial
    seeds (with ``until_steady``, to its first steady success, ``trials`` the cap), and its run
    from home as the greedy one (it has nothing to learn but a map bias's map)."""

    name: str = "bias"
    factor: int = 1
    bias: str | None = None

    def missing(self) -> str | None:
        return None

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.envs.steady import is_steady
        from trc.experiment.run.config import evaluation_seed, trial_seed
        from trc.experiment.run.robots import sim_factory
        from trc.method.agent import Agent
        from trc.method.controller import BiasController
        from trc.method.trainer import Outcome
        from trc.worlds.planning import path_efficiency, shortest_path

        with sim_factory(options.sim, seed=seed)(world) as robot:
            agent = Agent(robot, world)
            # one bias for the trials and the run from home after them: a map it keeps, it keeps
            cfg = bias_of(self, options)
            alone = BiasController(cfg, agent.make_bias(cfg))
            runs, successes = [], []
            for n in range(1, trials + 1):
                runs.append(agent.run_trial(alone, world.home, seed=trial_seed(seed, n)))
                successes.append(int(runs[-1].outcome.value == "goal"))
                if options.until_steady and is_steady(successes):
                    break  # a map bias keeps what it learnt; with ``until_steady`` it stops there
            home = agent.run_trial(alone, world.home, seed=evaluation_seed(seed, 0))
        shortest = shortest_path(world).length_m
        return {
            "episodes": len(runs),
            "successes": successes,
            "outcomes": _counts(t.outcome.value for t in runs),
            "steps": sum(t.steps for t in runs),
            **trials_of([t.outcome.value for t in runs], [t.steps for t in runs]),
            "greedy_outcome": home.outcome.value,
            "greedy_path_m": home.path_length_m,
            "greedy_efficiency": path_efficiency(
                shortest, home.path_length_m, reached=home.outcome is Outcome.GOAL
            ),
            "greedy_r": home.total_reinforcement,
            "shortest_m": shortest if math.isfinite(shortest) else None,
        }


@dataclass(frozen=True)
class LearnerMethod:
    """The paper's learner (``trc.experiment.run.training.train``), with or without the bias, trained
    with the paper's trainer (its reward, r = f1 + f2)."""

    name: str
    preset: str = "{}"  # ``--learner``'s text: a preset's name or JSON changes
    no_bias: bool = False
    factor: int = 1
    reward: str = "paper"
    bias: str | None = None

    def missing(self) -> str | None:
        return None

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.experiment.run.config import TrainConfig
        from trc.experiment.run.files import success
        from trc.experiment.run.seed import run_seed
        from trc.method.learner.presets import learner_config

        cfg = TrainConfig(
            trials=trials,
            seed=seed,
            no_bias=self.no_bias,
            learner=learner_config(self.preset),
            bias=bias_of(self, options),
            sim=options.sim,
        )
        run = run_seed(world, run_dir, cfg, until_steady=options.until_steady)
        return {
            "episodes": len(run.rows),
            "successes": [int(success(r.outcome)) for r in run.rows],
            "outcomes": _counts(r.outcome for r in run.rows),
            "steps": sum(r.steps for r in run.rows),
            **trials_of([r.outcome for r in run.rows], [r.steps for r in run.rows]),
            "greedy_outcome": run.greedy_outcome,
            "greedy_path_m": run.greedy_path_m,
            "greedy_efficiency": run.greedy_efficiency,
            "greedy_r": run.greedy_r,
            "shortest_m": run.shortest_m,
            "reward": self.reward,
        }


@dataclass(frozen=True)
class SB3Method:
    """PPO, SAC or TD3 from stable-baselines3 (``trc.baselines.sb3``), plain or residual on the
    bias, with the navigation reward and observation and the settings ``RunOptions.settings``."""

    algo: str  # "ppo", "sac" or "td3"
    factor: int = 1
    residual: bool = False
    reward: str = "navigation"
    bias: str | None = None  # the bias residual SAC corrects: "fuzzy" (the paper's) or "map"

    @property
    def name(self) -> str:
        base = f"residual-{self.algo}" if self.residual else self.algo
        base += "-map" if self.bias == "map" else ""
        return base if self.factor == 1 else f"{base}-x{self.factor}"

    def missing(self) -> str | None:
        from trc.baselines.sb3 import available

        return available()

    def hyperparameters(self, options: RunOptions) -> str:
        """``settings_digest`` of the hyperparameters its runs are made with under ``options``."""
        from trc.baselines.sb3 import BaselineConfig

        return settings_digest(BaselineConfig(self.algo, 1, settings=options.settings).algorithm_params())

    def run(self, world: World, seed: int, trials: int, run_dir: Path, options: RunOptions) -> dict[str, Any]:
        from trc.baselines.sb3 import BaselineConfig, run_baseline

        cfg = BaselineConfig(
            self.algo,
            trials,
            seed=seed,
            residual=self.residual,
            bias=bias_of(self, options),  # the paper's, unused, for a baseline without a bias
            n_envs=options.ppo_envs if self.algo == "ppo" else 1,
            torch_threads=options.torch_threads,
            sim=options.sim,
            settings=options.settings,
            reward=self.reward,
            until_steady=options.until_steady,
        )
        result = run_baseline(world, cfg)
        g = result.greedy
        return {
            "episodes": len(result.episodes),
            "successes": [int(e["outcome"] == "goal") for e in result.episodes],
            "outcomes": _counts(e["outcome"] for e in result.episodes),
            "steps": result.env_steps,
            **trials_of([e["outcome"] for e in result.episodes], [e["steps"] for e in result.episodes]),
            "updates": result.updates,
            "greedy_outcome": g["outcome"],
            "greedy_path_m": g["path_length_m"],
            "greedy_efficiency": g["path_efficiency"],
            "greedy_r": g["total_reinforcement"],
            "shortest_m": g["shortest_path_m"],
            "reward": self.reward,
            "settings": options.settings,
            # the figures the settings' name stood for when the run was made
            "hyperparameters": self.hyperparameters(options),
            "steps_per_s": result.env_steps / result.train_s if result.train_s > 0 else None,
        }


def settings_digest(params: dict[str, Any]) -> str:
    """A short SHA-256 of an algorithm's hyperparameters (a record's ``hyperparameters``): a
    comparison resumed after the tuned figures changed is refused, not mixed with the new."""
    import hashlib
    import json

    return hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: Each names its bias: the paper's fuzzy bias, or the same on the robot's own map ("-map").
LEARNERS: tuple[Method, ...] = (
    BiasAlone(bias="fuzzy"),
    BiasAlone("bias-map", bias="map"),
    LearnerMethod("learner-no-bias", no_bias=True, bias="fuzzy"),
    LearnerMethod("biasing", bias="fuzzy"),
    LearnerMethod("biasing-paper", preset="paper", bias="fuzzy"),
    LearnerMethod("biasing-map", bias="map"),
)
METHOD_NAMES = (
    "bias",
    "bias-map",
    "learner-no-bias",
    "biasing",
    "biasing-paper",
    "biasing-map",
    "ppo",
    "sac",
    "td3",
    "residual-sac",
    "residual-sac-map",
)
RL_ALGORITHMS = ("ppo", "sac", "td3")


def methods(names: Sequence[str] = METHOD_NAMES, factors: Sequence[int] = (1, 20)) -> list[Method]:
    """The methods named, in the table's order; PPO, SAC and TD3 once per budget factor."""
    unknown = [n for n in names if n not in METHOD_NAMES]
    if unknown:
        raise ValueError(f"--methods: {unknown[0]}: expected one of {', '.join(METHOD_NAMES)}")
    bad = [f for f in factors if isinstance(f, bool) or not isinstance(f, int) or f < 1]
    if bad or not factors:
        raise ValueError(f"--budget-factor: expected integers >= 1, got {list(factors)}")
    out: list[Method] = [m for m in LEARNERS if m.name in names]
    for algo in RL_ALGORITHMS:
        if algo in names:
            out += [SB3Method(algo, f) for f in sorted(set(factors))]
    for bias, name in (("fuzzy", "residual-sac"), ("map", "residual-sac-map")):
        if name in names:
            out += [SB3Method("sac", f, residual=True, bias=bias) for f in sorted(set(factors))]
    return out


def method_named(name: str) -> Method | None:
    """The method a record's name names (``ppo-x20``: PPO at 20 times the budget), or ``None``."""
    base, _, factor = name.partition("-x")
    if factor.isdigit() and base in METHOD_NAMES:
        return next((m for m in methods([base], [int(factor)]) if m.name == name), None)
    return next((m for m in methods(METHOD_NAMES, [1]) if m.name == name), None)
