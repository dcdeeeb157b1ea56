"""The learning component (the paper's sections 3.2-3.3): the growing RBF actor-critic that refines
the bias's actions, its parameters and presets, its update rules, network, search and anneal.
"""
