"""The experiment layer: training runs, checkpoints, evaluation, the reproduction table,
benchmarks of speed, figures and the tools that study a run (routes, CAN log replay).

It drives the method of ``trc.method`` on a robot and measures it; only here is the
simulator's truth (the true path) and the world's geometry (the shortest path) used, for
reports.
"""
