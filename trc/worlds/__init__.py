"""Worlds as yardsticks: the shortest path to the goal, how hard a world is, and generated
suites of worlds nobody tuned the method for.

For reports only: no controller sees the planner's path or the world's geometry.
"""
