"""One training run and its directory: its settings, files, checkpoint and lock, the training loop,
its evaluation, its robots and its figures. It knows nothing of sweeps or comparisons.
"""
