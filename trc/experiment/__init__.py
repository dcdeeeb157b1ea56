"""The experiment layer: one training run and its directory (``run/``), many runs and their tables
(``sweep/``), learning by biasing beside deep RL (``compare/``); speed figures and tools.

It drives the method of ``trc.method`` on a robot and measures it; only here is the simulator's
truth (the true path) and the world's geometry (the shortest path) used, for reports. Shared by
the rooms: files written atomically (``atomic``), progress bars (``progress``) and the tables'
arithmetic (``stats``); beside them ``bench`` (``trc bench``), ``replay`` (a CAN log through the
estimator), ``mock_process`` (the mock controller in a process of its own) and ``routes``
(hand-made routes against the trainer's reward).
"""
