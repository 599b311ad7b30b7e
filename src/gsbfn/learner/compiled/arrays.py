"""What the compiled kernels share: the backends, the cut-offs, the status codes and indices of
their state arrays, and the NamedTuples of arrays that carry one network, its index and the
features of one state into a kernel."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

BACKENDS = ("numpy", "numba", "numba-full")

CUTOFF_LOG = 36.0
"""'numba' backend: a unit enters the features at s when log a_i(s) >= log max_k a_k(s) - CUTOFF_LOG."""
FULL_CUTOFF_LOG = 708.0
"""'numba-full': only units whose a_i / max_k a_k underflows the normal doubles (< 3.3e-308) drop out."""
NEAR_RADIUS = 4.0
"""Grid search: in units of ||M (s - c)||, the distance within which the nearest unit is looked
for first (then twice as far, and so on)."""
CELLS_PER_RADIUS = 2.0
"""Grid cells per search radius (the scanned box is about 5 x 5 cells)."""
ALL_ROWS_AT = 0.5
"""The trace updates loop over all rows once this fraction of them is active (same result)."""

# Status codes of maze_trial.
DONE, STEP_LIMIT, NEED_ROOM, EVENTS_FULL, UNIT_CAP, BAD_STATE, BAD_TD, GOING = range(8)
# (GOING: a step's learning went through; internal to the kernels)

# Indices into the per-trial state arrays passed to maze_trial.
TF_X, TF_Y, TF_RET, TF_DIST, TF_DELTA, TF_VALUE = range(6)  # trial_f (float64)
TI_T, TI_DONE, TI_SUCCESS, TI_AUX = range(4)  # trial_i (int64): next step, trial over, goal reached, network at UNIT_CAP
NS_N, NS_NEXT_ID, NS_ETA = range(3)  # NetArrays.state (int64)
EV_STEP, EV_NET, EV_KIND, EV_UID = range(4)  # ev_i columns; ev_f holds centre, |h|, max a
ACTOR, CRITIC = 0, 1
ALLOCATE, ELIMINATE = 0, 1


# ====================================================================== containers
class NetArrays(NamedTuple):
    """One GSBFN's arrays, shared with the reference object (rows 0..n-1 live)."""

    c: np.ndarray  # (cap, dim) centres c_i
    w: np.ndarray  # (cap, n_out) weights omega_ij or v_i
    e: np.ndarray  # (cap,) eligibility trace e_i, Eq. (6)
    eps: np.ndarray  # (cap,) activation trace eps_i, Eq. (12)
    tau: np.ndarray  # (cap,) int64 age tau_i
    ids: np.ndarray  # (cap,) int64 unit ids
    z: np.ndarray  # (cap, n_out) trace z_ij of the weights (actor_trace), or (cap, 0) without it
    state: np.ndarray  # int64 [n, next_id, eta]


class NetConst(NamedTuple):
    m: np.ndarray  # diagonal of M, Eq. (9)
    delta_max: float
    a_min: float
    kappa: float
    eps_max: float
    t_add: int
    t_erase: int
    max_units: int
    eliminate: bool
    rule_all: bool
    test_b: bool  # Eqs. (10)-(11) test max_i b_i, not max_i a_i, against a_min
    cut: float  # CUTOFF_LOG or FULL_CUTOFF_LOG
    all_rows_at: float  # visit every row, not the active list, when active rows >= this * n


class FeatBuf(NamedTuple):
    """Features of one state. a and b are dense (one entry per row) and zero outside `rows`."""

    rows: np.ndarray  # int64 (cap,): the rows entering the sums, in summation order
    a: np.ndarray  # (cap,) a_i(s), Eq. (9)
    b: np.ndarray  # (cap,) b_i(s), Eq. (8)
    cand_rows: np.ndarray  # int64 (cap,) scratch: candidate rows
    cand_q: np.ndarray  # (cap,) scratch: log a_i of the candidates
    cand_ex: np.ndarray  # (cap,) scratch: a_i / max_k a_k
    kept: np.ndarray  # int64 [number of rows]
    scal: np.ndarray  # float64 [max_i a_i, log max_i a_i, max_i b_i]


class NetIndex(NamedTuple):
    """Uniform grid over the arena (2-D states), active rows and ages of one network."""

    count: np.ndarray  # int64 (cells,) units per cell
    cell_rows: np.ndarray  # int64 (cells, slots) rows per cell, ascending
    cell_c: np.ndarray  # (cells, 2, slots) their centres, x then y (contiguous: the scan vectorizes)
    cell_of: np.ndarray  # int64 (cap,) cell of each row
    hits: np.ndarray  # int64 (cap,) scratch: rows meeting Eq. (13)
    act: np.ndarray  # int64 (cap,) the active rows (see activity_begin), in no particular order
    pos: np.ndarray  # int64 (cap,) where each row is in `act`, -1: not there
    birth: np.ndarray  # int64 (cap,) the clock when each unit's age was 0: tau_i = clock - birth_i
    meta: np.ndarray  # int64 [number of active rows, clock (AE steps in this call)]
    geom: np.ndarray  # float64 [x0, y0, 1/hx, 1/hy, NEAR_RADIUS^2]
    dims: np.ndarray  # int64 [nx, ny, enabled (0: no grid), slots needed (after an overflow)]
    ct: np.ndarray  # (dim, cap) the centres transposed: the full scan runs along units (SIMD)


class AgentConst(NamedTuple):
    gamma: float
    beta: float
    alpha: float
    lam: float
    u_max: np.ndarray  # u_j^max of Eq. (1)
    terminal_zero: bool
    actor_trace: bool  # Eq. (4) through the actor trace z_ij (beyond the paper)
    actor_lam: float  # lambda_a of that trace
