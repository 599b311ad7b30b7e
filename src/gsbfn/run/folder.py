"""A run's folder as every trainer of the project keeps it (GSBFN's run/train.py, the positive
control's and the ladder's PPO, SAC and ARS, the open-loop search): the run's old outputs cleared
before it starts, so that none passes for this run's; one checkpoint, resumed only by the run it
was keyed for; the run's time summed over its sittings; and what it ran with (provenance)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from ..core.files import atomic_write_pickle, read_pickle
from ..core.provenance import git_revision, machine, package_versions

CHECKPOINT = "checkpoint.pkl"


class RunFolder:
    """`out`, made if missing, with the run's `outputs` deleted (the checkpoint is kept)."""

    def __init__(self, out: str | Path, outputs: tuple[str, ...]):
        self.path = Path(out)
        self.path.mkdir(parents=True, exist_ok=True)
        for name in outputs:  # old outputs must not pass for this run's
            (self.path / name).unlink(missing_ok=True)

    def checkpoint(self, resumes: Callable[[dict], bool]) -> dict | None:
        """The checkpoint's state if there is one and `resumes(state)` says it belongs to this run
        (its key, its budget); else None: the run starts over."""
        state = read_pickle(self.path / CHECKPOINT)
        if not isinstance(state, dict):
            return None
        try:
            return state if resumes(state) else None
        except (KeyError, TypeError, ValueError):  # a checkpoint of another format
            return None

    def save_checkpoint(self, state: dict) -> None:
        atomic_write_pickle(self.path / CHECKPOINT, state)


class Sittings:
    """A run's clock across sittings: the seconds a checkpoint carried from the earlier ones
    (None: unknown, a checkpoint from before they were kept) plus this sitting's."""

    def __init__(self, earlier_s: float | None = 0.0):
        self.t0, self.earlier_s = time.perf_counter(), earlier_s

    def this_sitting(self) -> float:
        return time.perf_counter() - self.t0

    def elapsed(self) -> float | None:
        return None if self.earlier_s is None else self.earlier_s + self.this_sitting()

    def timing(self, steps: int, learn_s: float | None = None) -> dict:
        """run.json's times: every sitting's together (`learn_s`, if given, the learning's part of
        them), per step of the run, and this sitting's alone."""
        sitting = self.this_sitting()  # (read once: the total is this plus the earlier sittings exactly)
        total = None if self.earlier_s is None else self.earlier_s + sitting
        out = {} if learn_s is None else {"learn_time_s": round(learn_s, 3)}
        per_step = total if learn_s is None else learn_s
        out.update({"wall_time_s": None if total is None else round(total, 3),
                    "us_per_step": None if per_step is None else round(1e6 * per_step / max(1, steps), 3),
                    "wall_time_this_sitting_s": round(sitting, 3)})
        return out


def provenance(versions: dict | None = None, machine_line: Callable[[], object] = machine) -> dict:
    """run.json's record of what made the run: the package versions (with `versions` added), the
    code's git revision and the machine."""
    return {"versions": {**package_versions(), **(versions or {})}, "code_revision": git_revision(),
            "machine": machine_line()}
