"""The deep-RL baselines: episodes counted exactly, and a seeded run repeats on one torch thread."""

from __future__ import annotations

import pytest

from hal import WORLDS_DIR
from trc.method.trainer import TrainerConfig

pytest.importorskip("stable_baselines3")

from trc.baselines.sb3 import BaselineConfig, run_baseline  # noqa: E402

OPEN = str(WORLDS_DIR / "open.toml")


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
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
    with pytest.raises(ValueError, match="BaselineConfig.algo: expected one of ppo, sac, td3, got 'dqn'"):
        BaselineConfig("dqn", 3)
    with pytest.raises(ValueError, match="BaselineConfig.n_envs: expected 1 for sac"):
        BaselineConfig("sac", 3, n_envs=2)
    with pytest.raises(ValueError, match="BaselineConfig.episodes: expected an integer >= 1"):
        BaselineConfig("ppo", 0)
    from trc.method.map.biases import BIASES

    with pytest.raises(ValueError, match="BaselineConfig.bias: a map bias is for a residual run"):
        BaselineConfig("sac", 3, bias=BIASES["map"])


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


def test_each_setting_is_what_it_says() -> None:
    from trc.baselines.hyperparams import ZOO, params

    assert params("ppo", "zoo")["normalize"] is True and params("ppo", "zoo")["n_steps"] == 8
    assert params("sac", "zoo")["gamma"] == ZOO["sac"]["gamma"] == 0.9999
    assert params("td3", "zoo")["noise_type"] == "ornstein-uhlenbeck"
    assert params("ppo", "sb3") == {"n_steps": 256}
    tuned = params("sac", "tuned")
    tuned["gamma"] = 0.5  # a copy: the table is not changed
    assert params("sac", "tuned")["gamma"] != 0.5
    with pytest.raises(ValueError, match="hyperparameters: expected one of tuned, zoo, sb3, got 'best'"):
        params("sac", "best")
    with pytest.raises(ValueError, match="BaselineConfig.settings: expected one of tuned, zoo, sb3"):
        BaselineConfig("sac", 3, settings="best")
    with pytest.raises(ValueError, match="BaselineConfig.reward: expected one of paper, navigation"):
        BaselineConfig("sac", 3, reward="sparse")


def test_ppo_normalizes_its_observations_and_drives_the_greedy_run_with_them() -> None:
    from trc.baselines import sb3

    seen = []
    real = sb3.greedy_episode

    def spy(model, world, cfg, normalizer=None, base=None):
        seen.append(normalizer)
        return real(model, world, cfg, normalizer, base)

    sb3.greedy_episode = spy
    try:
        run_baseline(OPEN, BaselineConfig("ppo", 2, seed=1, trainer=TrainerConfig(max_steps=30), settings="zoo"))
        run_baseline(OPEN, BaselineConfig("sac", 2, seed=1, trainer=TrainerConfig(max_steps=30), settings="zoo"))
    finally:
        sb3.greedy_episode = real
    assert seen[0] is not None and hasattr(seen[0], "obs_rms") and seen[1] is None


def test_until_steady_stops_at_the_first_steady_success() -> None:
    """On open.toml a residual SAC whose correction starts near zero drives the bias's path: 20
    goals in a row, a steady success at episode 20, long before the cap of 60."""
    cfg = BaselineConfig(
        "sac", 60, seed=0, residual=True, residual_scale=0.05, until_steady=True, settings="zoo"
    )
    result = run_baseline(OPEN, cfg)
    assert result.steady_at == len(result.episodes) == 20
    assert all(e["outcome"] == "goal" for e in result.episodes)


@pytest.mark.parametrize("until_steady", [False, True])
def test_a_fixed_budget_records_every_episode_past_its_first_steady_success(until_steady: bool) -> None:
    """The budget's callback: 30 episodes that all reach the goal are steady at the 20th; a fixed
    budget records and counts all 30 and stops at the 30th, ``until_steady`` stops at the 20th."""
    pytest.importorskip("stable_baselines3")
    from trc.baselines.sb3 import _budget_callback

    budget = _budget_callback(30, until_steady)
    goal = {"outcome": "goal", "steps": 40, "total_reinforcement": -20.0, "path_length_m": 9.0}
    going = []
    for _ in range(40):
        budget.locals = {"dones": [True], "infos": [goal]}
        going.append(budget._on_step())
    stop = 20 if until_steady else 30
    assert budget.steady == 20 and len(budget.records) == stop == sum(budget.successes)
    assert going.index(False) == stop - 1


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_the_tuned_settings_reach_the_model_that_learns(algo: str) -> None:
    """The table's tuned figures are the model's: its discount, learning rate and what each
    algorithm's search changed, not the zoo's or SB3's defaults."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from trc.baselines.hyperparams import TUNED_CHANGES, ZOO, params
    from trc.baselines.sb3 import _build, make_env

    cfg = BaselineConfig(algo, 2, trainer=TrainerConfig(max_steps=20))
    env = DummyVecEnv([lambda: make_env(WORLDS_DIR / "open.toml", False, 0.0, cfg.trainer)])
    model, env = _build(cfg, env)
    try:
        tuned = params(algo, "tuned")
        assert model.gamma == tuned["gamma"] == TUNED_CHANGES[algo]["gamma"]
        assert model.learning_rate == tuned["learning_rate"] != ZOO[algo].get("learning_rate", 3e-4)
        if algo == "ppo":
            assert model.n_steps == tuned["n_steps"] and model.batch_size == tuned["batch_size"]
            assert model.ent_coef == tuned["ent_coef"]
        elif algo == "sac":
            assert model.ent_coef == tuned["ent_coef"] and model.train_freq.frequency == tuned["train_freq"]
            assert model.use_sde == tuned["policy_kwargs"]["use_sde"]
        else:
            from stable_baselines3.common.noise import NormalActionNoise

            assert isinstance(model.action_noise, NormalActionNoise)  # the zoo's is Ornstein-Uhlenbeck
            assert model.action_noise._sigma[0] == pytest.approx(tuned["noise_std"])
            assert model.train_freq.frequency == tuned["train_freq"] != ZOO[algo]["train_freq"]
    finally:
        env.close()


def test_residual_sac_on_the_map_bias_drives_its_greedy_episode_on_the_training_s_map() -> None:
    """The map the training's episodes built is the one the greedy episode drives on (not an
    empty one), as learning by biasing keeps its map for its run from home; a seeded run repeats."""
    from hal import SimConfig
    from hal.simconfig import PhysicsMode
    from trc.baselines import sb3
    from trc.method.map.bias import MapBias
    from trc.method.map.biases import BIASES

    made, seen = [], []
    real_env, real_greedy = sb3.make_env, sb3.greedy_episode

    def spy_env(*args, **kwargs):  # type: ignore[no-untyped-def]
        made.append(real_env(*args, **kwargs))
        return made[-1]

    def spy_greedy(model, world, cfg, normalizer=None, base=None):  # type: ignore[no-untyped-def]
        seen.append((base, base.grid.version if base is not None else None))
        return real_greedy(model, world, cfg, normalizer, base)

    sb3.make_env, sb3.greedy_episode = spy_env, spy_greedy
    cfg = BaselineConfig(
        "sac",
        2,
        seed=1,
        residual=True,
        bias=BIASES["map"],
        trainer=TrainerConfig(max_steps=30),
        sim=SimConfig(mode=PhysicsMode.KINEMATIC),
    )
    try:
        result = run_baseline(OPEN, cfg)
    finally:
        sb3.make_env, sb3.greedy_episode = real_env, real_greedy
    ((base, version),) = seen
    assert isinstance(base, MapBias) and version > 0  # an empty map is at version 0
    training, greedy = made  # the training's environment, then the greedy episode's
    assert training.base is base and greedy.base is base
    again = run_baseline(OPEN, cfg)
    assert again.episodes == result.episodes and again.greedy == result.greedy
