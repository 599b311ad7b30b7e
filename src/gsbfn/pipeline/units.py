"""Where the humanoid runs' actor units lie and which trials allocated them (`gsbfn units`, the
humanoid map's and the protocol's units tables), from packed runs alone. A module of its own so
that the rule run once per map cell imports neither the pages nor matplotlib.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.files import atomic_write_json, read_trials_csv


def unit_spread(run_dirs: list[Path]) -> dict:
    """Per method (packed runs, data/): the actor's final centres per state dimension (Eq. 15) as
    the median over runs of each run's 5th, 50th and 95th percentile, and the number of allocations per trial by the
    trial's Fig. 10 stage (0 none, 1 falls back, 2 rises and falls forward, 3 stands), summed over
    runs: how many trials of each stage there were and how many actor units they added."""
    out: dict = {}
    for d in run_dirs:
        d = Path(d)
        run = json.loads((d / "run.json").read_text())  # packed (pipeline/data.py): with its centres' percentiles
        trials = read_trials_csv(d / "trials.csv")
        m = out.setdefault(run["method"], {"runs": 0, "percentiles": [], "stage_trials": [0] * 4,
                                            "stage_alloc": [0] * 4, "trials": 0, "alloc": 0})
        m["runs"] += 1
        if run["actor_centre_percentiles"]:
            m["percentiles"].append(run["actor_centre_percentiles"])
        for st in range(4):
            sel = trials["stage"] == st
            m["stage_trials"][st] += int(sel.sum())
            m["stage_alloc"][st] += int(trials["alloc_actor"][sel].sum())
        m["trials"] += len(trials["trial"])
        m["alloc"] += int(trials["alloc_actor"].sum())
    for m in out.values():
        p = np.array(m.pop("percentiles"))  # runs x 3 x dim
        m["centre_percentiles"] = np.median(p, axis=0).tolist() if len(p) else []
    return out


def write_unit_spread(run_dirs: list[Path], out: Path) -> dict:
    spread = unit_spread(run_dirs)
    atomic_write_json(out, spread)
    return spread
