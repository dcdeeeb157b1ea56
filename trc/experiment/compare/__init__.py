"""Learning by biasing beside what one would use instead (``trc compare``): the methods, the sweep
of their runs, the figures over its records, the tables and the figure.
"""
