"""The learner: the normalized Gaussian basis function networks (network.py, Eqs. 7-13), the
actor-critic built on two of them (agent.py, Eqs. 1-6), the fixed grid of the baseline (grid.py),
and their compiled twins (compiled/). It knows no task and no configuration."""
