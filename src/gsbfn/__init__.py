"""AE-GSBFN vs A-GSBFN actor-critic learning: a replication of Iida et al.

`from gsbfn import GSBFN` is the Python API (run/model.py, docs/api.md); it is imported on first
use, so that `import gsbfn` loads neither numba nor DART."""

from .core import VERSION as __version__

from . import tasks  # noqa: E402,F401  (registers the tasks with Gymnasium: gsbfn/ContinuousMaze-v0, ...)

__all__ = ["GSBFN"]


def __getattr__(name: str):
    if name == "GSBFN":
        from .run.model import GSBFN

        return GSBFN
    raise AttributeError(f"module 'gsbfn' has no attribute {name!r}")
