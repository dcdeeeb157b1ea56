"""The robot's own map, an extension of the paper's method: the occupancy grid of its sonars, the
plan on it, and the bias that steers the fuzzy rules along the plan (``--bias map``).
"""
