"""The GSBFN actor-critic compiled with numba: the same math as network.py and agent.py (Eqs. 1-13)
in `@njit` kernels that work on the reference objects' own arrays, so that `state_dict()`, the
recording and a later reference trial see the state a compiled trial left.

Modules, bottom-up: arrays (constants, status codes, the NamedTuples of arrays), elementary (exp
and hypot whose last bits matter), features (Eqs. 8-9 and the grid that finds the units near a
state), units (allocation and elimination, Eqs. 10-13), updates (one control step, Eqs. 1-13),
session (the Python side: buffers, events, CompiledActorCritic). The maze's whole compiled
trial is beside the maze, in tasks/maze/compiled.py.

Backends (a task's `backend` key):

* "numpy":      the reference (network.py, agent.py, run/trial.py's run_trial).
* "numba-full": a straight port: every unit enters every sum.
* "numba":      (default) a unit enters the features only where its activation is at least
  e^-CUTOFF_LOG (about 2.3e-16) times the largest one at that state (Eqs. 8-9); such units are
  found with a uniform grid over the arena (2-D states), searching farther where no unit is
  within NEAR_RADIUS of the state. A dropped unit would have had b_i < 2.3e-16.

Neither backend is bit-identical to the reference, because the reference's own last bits come
from CPU-specific library code that a scalar port cannot reproduce: numpy's AVX-512 `exp` and
`tanh` and OpenBLAS's FMA-blocked matrix-vector products. Here exp is `exp_nonpos` (at most one
ulp from the C library's), tanh the C library's. tests/test_kernels.py states the tolerances
against the reference and checks that the compiled path agrees with itself bit for bit however
often a trial is interrupted and resumed.

Cost per step: the features touch only the grid cells near the state; the per-unit trace updates
(Eqs. 5-6, 12, and Eq. 4 with the actor trace) visit only the "active" rows, those with a
nonzero trace (every other row would be left as it is: 0 * decay + 0 = 0, w + 0 = w), and ages
are kept as birth steps, so that no step is O(N). What is O(N) (grid and active rows rebuilt, ages written back) happens once per
call, i.e. per trial.

Growth happens outside the compiled code: before each step a kernel checks that either network
has room for one more unit (one allocation per network and step at most, Eqs. 10-11); if not it
returns NEED_ROOM, the caller grows the network by its own blocks (`BasisNetwork.reserve`) and calls
again at the same step. Features are a deterministic function of the state and of the live units
(the grid cells keep their units in row order), so recomputing them on resumption changes
nothing.

numba caches each compiled function keyed by its own source file only, not by the files of the
kernels it calls (an edit of features.py would leave updates.py's cached step as it was):
`stale_caches` below drops every cached kernel of these modules when any of them changed.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_HERE = Path(__file__).resolve().parent
COMPILED_SOURCES = (*(_HERE / f"{m}.py" for m in ("arrays", "elementary", "features", "units", "updates")),
                    _HERE.parent.parent / "tasks" / "maze" / "compiled.py")
"""Every module with @njit(cache=True) kernels (their caches live in each folder's __pycache__)."""
_STAMP = _HERE / "__pycache__" / "compiled-sources.sha256"


def stale_caches(sources=COMPILED_SOURCES, stamp: Path = _STAMP) -> int:
    """Remove numba's cached kernels of `sources` (in each one's __pycache__) when the hash of the
    sources differs from the one in `stamp`, written when the caches were last dropped; returns
    how many files were removed. (A cache elsewhere, under NUMBA_CACHE_DIR, is left alone.)"""
    digest = hashlib.sha256(b"".join(Path(p).read_bytes() for p in sources)).hexdigest()
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass
    removed = 0
    for src in map(Path, sources):
        for f in (src.parent / "__pycache__").glob(f"{src.stem}.*.nb[ic]"):
            try:
                f.unlink()
                removed += 1
            except OSError:  # (another process removed it first)
                pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}")
        tmp.write_text(digest)
        tmp.replace(stamp)
    except OSError:  # a read-only install: nothing is edited there either
        pass
    return removed


stale_caches()


def kernel_cached(source: Path, kernel: str) -> bool:
    """Whether numba's cache beside `source` holds the compiled `kernel` (a function of that
    module): a first call then loads it in about 2 s instead of compiling it for 30-60 s."""
    return any((Path(source).parent / "__pycache__").glob(f"{Path(source).stem}.{kernel}-*.nbi"))
