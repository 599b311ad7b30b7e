"""Fingerprints of the code that makes the results: a few short runs of each task and method, the
sha256 of their result files. The committed data (data/fingerprints/) carry the fingerprints of the
code that made them; the pipeline computes the current code's and, where one moved, every rebuilt
report says so (pipeline/data.py: notice). Only the compiled backends run here: their bytes are the
same on every x86-64 CPU with FMA (README, Determinism), so a fingerprint moves with the code, not
with the machine.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

from ..core import config as C
from .spec import GYM, make_run_spec
from .train import train

KINDS = ("maze", "humanoid", "gym")
# (task or env id, method, seed, trials or env steps): each kind's short runs, default configuration.
RUNS = {
    "maze": [("maze", m, 1, 40) for m in ("a", "ae", "grid")],
    "humanoid": [("humanoid", m, 1, 4) for m in ("a", "ae")],
    "gym": [("MountainCarContinuous-v0", m, 1, 3000) for m in ("a", "ae", "grid")],
}
HASHED = ("trials.csv", "network.npz", "motions.npz")


def fingerprint(kind: str) -> dict[str, str]:
    """name -> sha256 of the result files of each of the kind's runs (trained in a scratch folder)."""
    if kind not in KINDS:
        raise C.ConfigError(f"fingerprint kind {kind!r}; allowed: {', '.join(KINDS)}")
    cfg = C.resolve({})
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for what, method, seed, n in RUNS[kind]:
            d = Path(tmp) / f"{what}-{method}"
            if kind == "gym":
                spec = make_run_spec(cfg, GYM, method, seed, env_id=what, env_steps=n)
            else:
                spec = make_run_spec(cfg, what, method, seed, trials=n)
            train(spec, d, progress=None, record=False)
            h = hashlib.sha256()
            for name in HASHED:
                h.update(name.encode() + b"\0" + (d / name).read_bytes())
            out[f"{what}/{method}/seed{seed}/{n}"] = h.hexdigest()
    return out
