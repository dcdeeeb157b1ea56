"""The baselines' hyperparameters, by name: what a user of each algorithm would give it.

- ``"zoo"``: rl-zoo3's tuned sets (``hyperparams/{ppo,sac,td3}.yml`` of DLR-RM/rl-baselines3-zoo)
  for the nearest continuous-control task, ``MountainCarContinuous-v0``: one continuous action,
  a low-dimensional observation, a goal to reach with a bonus on arrival after a long stretch of
  small costs, where exploration decides. Its long horizon (gamma 0.9999, 999 steps an episode)
  is not ours (some 60-300 steps); the search below chooses gamma again.
- ``"tuned"``: the zoo's sets with the figures a small Optuna search changed, on development
  worlds and seeds only (``experiments/tune_baselines.py``; the search, its budget and its
  results in ``docs/compare/tuning.md``).
- ``"sb3"``: stable-baselines3's defaults (what ``trc compare`` gave them before), PPO with a
  rollout of 256 steps (SB3's 2048 would hold a whole budget of 50 short episodes).

``params(algo, name)`` gives the keyword arguments of the SB3 algorithm and whether to normalize
the observations and rewards (``VecNormalize``, rl-zoo3's ``normalize: true``); ``action_noise``
(TD3's, rl-zoo3's ``noise_type`` / ``noise_std``) is built by ``trc.baselines.sb3``.
"""

from __future__ import annotations

import copy
from typing import Any

# rl-zoo3, hyperparams/ppo.yml, MountainCarContinuous-v0 (n_envs 1, normalize: true)
_ZOO_PPO: dict[str, Any] = {
    "normalize": True,
    "batch_size": 256,
    "n_steps": 8,
    "gamma": 0.9999,
    "learning_rate": 7.77e-05,
    "ent_coef": 0.00429,
    "clip_range": 0.1,
    "n_epochs": 10,
    "gae_lambda": 0.9,
    "max_grad_norm": 5,
    "vf_coef": 0.19,
    "use_sde": True,
    "policy_kwargs": {"log_std_init": -3.29, "ortho_init": False},
}
# rl-zoo3, hyperparams/sac.yml, MountainCarContinuous-v0
_ZOO_SAC: dict[str, Any] = {
    "learning_rate": 3e-4,
    "buffer_size": 50_000,
    "batch_size": 512,
    "ent_coef": 0.1,
    "train_freq": 32,
    "gradient_steps": 32,
    "gamma": 0.9999,
    "tau": 0.01,
    "learning_starts": 0,
    "use_sde": True,
    "policy_kwargs": {"log_std_init": -3.67, "net_arch": [64, 64]},
}
# rl-zoo3, hyperparams/td3.yml, MountainCarContinuous-v0
_ZOO_TD3: dict[str, Any] = {
    "noise_type": "ornstein-uhlenbeck",
    "noise_std": 0.5,
    "gradient_steps": 1,
    "train_freq": 1,
    "learning_rate": 1e-3,
    "batch_size": 256,
    "policy_kwargs": {"net_arch": [400, 300]},
}

ZOO: dict[str, dict[str, Any]] = {"ppo": _ZOO_PPO, "sac": _ZOO_SAC, "td3": _ZOO_TD3}

#: The figures the development search changed in the zoo's sets (docs/compare/tuning.md).
TUNED_CHANGES: dict[str, dict[str, Any]] = {
    # trial 4 of 8: mean success 0.21 on the development worlds (the zoo's: 0.007)
    "ppo": {
        "batch_size": 8,
        "ent_coef": 0.018874961570292483,
        "gamma": 0.95,
        "learning_rate": 3.381514267820288e-05,
        "n_steps": 8,
        "policy_kwargs": {"log_std_init": -1.0499930129585047, "ortho_init": False},
    },
    # trial 13 of 20 of the wider search: mean success 0.70, greedy efficiency 0.83 (the zoo's:
    # 0.22, 0.47); docs/compare/tuning.md
    "sac": {
        "learning_rate": 0.002629884320020926,
        "gamma": 0.99,
        "ent_coef": "auto",
        "train_freq": 8,
        "gradient_steps": 8,
        "batch_size": 256,
        "tau": 0.02,
        "policy_kwargs": {"log_std_init": -0.6192256436031175, "net_arch": [64, 64], "use_sde": True},
    },
    # trial 9 of 20: mean success 0.29, greedy efficiency 0.49 (the zoo's: 0.19, 0.85; score 0.34
    # against 0.28); docs/compare/tuning.md
    "td3": {
        "learning_rate": 0.0010794827451616903,
        "gamma": 0.99,
        "noise_type": "normal",
        "noise_std": 0.6290412171129116,
        "batch_size": 256,
        "train_freq": 8,
        "gradient_steps": 8,
        "policy_kwargs": {"net_arch": [400, 300]},
    },
}

SB3_DEFAULTS: dict[str, dict[str, Any]] = {"ppo": {"n_steps": 256}, "sac": {}, "td3": {}}

SETTINGS = ("tuned", "zoo", "sb3")


def params(algo: str, name: str = "tuned") -> dict[str, Any]:
    """The settings ``name`` of ``algo`` (a fresh copy: the caller may change it); a
    ``ValueError`` for an unknown algorithm or name."""
    if algo not in ZOO:
        raise ValueError(f"hyperparameters: expected an algorithm of {', '.join(ZOO)}, got {algo!r}")
    if name == "zoo":
        return copy.deepcopy(ZOO[algo])
    if name == "tuned":
        return {**copy.deepcopy(ZOO[algo]), **copy.deepcopy(TUNED_CHANGES[algo])}
    if name == "sb3":
        return copy.deepcopy(SB3_DEFAULTS[algo])
    raise ValueError(f"hyperparameters: expected one of {', '.join(SETTINGS)}, got {name!r}")
