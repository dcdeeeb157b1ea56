"""Baselines beside learning by biasing: deep RL from stable-baselines3 on the Gymnasium
environment (``trc.baselines.sb3``; the extra ``baselines``)."""
