"""AE-GSBFN vs A-GSBFN actor-critic learning: a replication of Iida et al."""

__version__ = "0.1.0"

from . import tasks  # noqa: E402,F401  (registers the tasks with Gymnasium: gsbfn/ContinuousMaze-v0, ...)
