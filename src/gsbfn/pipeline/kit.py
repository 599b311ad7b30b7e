"""What every page shares: one bootstrap per statistic, so that a number quoted on two pages (the
report and sensitivity.md, say) is one interval, not two draws of it; the methods' names; the
number formats a table cell uses; the page writer."""

from __future__ import annotations

from pathlib import Path

from ..core.files import atomic_write_bytes
from ..core.stats import Estimate, difference_interval, mean_interval, success_interval

METHOD_LABEL = {"a": "A-GSBFN", "ae": "AE-GSBFN", "grid": "fixed grid"}
"""How every page and figure names the learners (the keys are config.yaml's method names)."""

STATISTIC_SEED = {"mean_return_last_tenth": 0, "mean_steps_last_tenth": 1, "n_actor": 2}
"""The bootstrap seed of each per-run statistic of a task summary's methods; every page draws
that statistic's intervals with it."""


def statistic_interval(values, key: str) -> Estimate:
    """The mean of one method's per-run statistic `key`, with its 95 % bootstrap interval."""
    return mean_interval(values, seed=STATISTIC_SEED[key])


def ae_minus_a(methods: dict, key: str) -> Estimate:
    """AE − A of the per-run statistic `key` (methods: a summary's `methods`), 95 % bootstrap."""
    return difference_interval(methods["ae"][key], methods["a"][key], seed=STATISTIC_SEED[key])


def wilson_bracket(k: int, n: int) -> str:
    """A success rate's 95 % Wilson interval as every page writes it: `[0.43, 0.82]`."""
    e = success_interval(k, n)
    return f"[{e.low:.2f}, {e.high:.2f}]"


def success_cell(k: int, n: int) -> str:
    """A success count with its Wilson interval, as every table writes it: `13/20 [0.43, 0.82]`."""
    return f"{k}/{n} {wilson_bracket(k, n)}"


def duration(seconds: float) -> str:
    """A duration in the unit that reads best: `95 s`, `42 min`, `3.4 h`."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.0f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


def minutes(seconds: float) -> str:
    """A run's wall time, to a tenth of a minute above two minutes: `95 s`, `8.3 min`."""
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def write_page(out: str | Path, text: str, notice: str = "") -> None:
    """Write a generated page whole (atomically), the stale-data notice first where there is one."""
    atomic_write_bytes(out, (notice + text if notice else text).encode())
