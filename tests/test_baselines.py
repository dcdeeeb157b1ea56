"""The deep-RL baselines: episodes counted exactly, and a seeded run repeats on one torch thread."""

from __future__ import annotations

import pytest

from hal import WORLDS_DIR
from trc.method.trainer import TrainerConfig

pytest.importorskip("stable_baselines3")

from trc.baselines.sb3 import BaselineConfig, run_baseline  # noqa: E402

OPEN = str(WORLDS_DIR / "open.toml")


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_seeded_run_stops_at_its_budget_and_repeats(algo: str) -> None:
    cfg = BaselineConfig(algo, 3, seed=5, trainer=TrainerConfig(max_steps=40))
    first, again = run_baseline(OPEN, cfg), run_baseline(OPEN, cfg)
    assert len(first.episodes) == 3
    assert all(e["outcome"] != "running" and 1 <= e["steps"] <= 40 for e in first.episodes)
    assert first.env_steps >= sum(e["steps"] for e in first.episodes)
    assert first.episodes == again.episodes and first.greedy == again.greedy
    assert first.env_steps == again.env_steps
    other = run_baseline(OPEN, BaselineConfig(algo, 3, seed=6, trainer=TrainerConfig(max_steps=40)))
    assert other.episodes != first.episodes  # the seed matters


def test_bad_configs_are_refused() -> None:
    with pytest.raises(ValueError, match="BaselineConfig.algo: expected one of ppo, sac, got 'dqn'"):
        BaselineConfig("dqn", 3)
    with pytest.raises(ValueError, match="BaselineConfig.n_envs: expected 1 for sac"):
        BaselineConfig("sac", 3, n_envs=2)
    with pytest.raises(ValueError, match="BaselineConfig.episodes: expected an integer >= 1"):
        BaselineConfig("ppo", 0)


def test_ppo_steps_two_environments_in_processes_of_their_own() -> None:
    cfg = BaselineConfig("ppo", 4, seed=1, n_envs=2, trainer=TrainerConfig(max_steps=30))
    result = run_baseline(OPEN, cfg)
    assert len(result.episodes) == 4
    assert result.env_steps % 2 == 0  # both environments step together
    greedy = result.greedy  # the step limit of 30 ends it as such, and only it
    assert (greedy["outcome"] == "step_limit") == (greedy["steps"] == 30) and 1 <= greedy["steps"] <= 30


def test_ppo_updates_within_a_budget_of_short_episodes() -> None:
    """Episodes of at most 40 steps: SB3's rollout of 2048 would hold all 12 of them and end
    the run before the first update; PPO's rollout here is 256 steps."""
    result = run_baseline(OPEN, BaselineConfig("ppo", 12, seed=2, trainer=TrainerConfig(max_steps=40)))
    assert result.env_steps >= 256 and result.updates >= 10  # n_epochs 10 per rollout
