"""Compiled (numba) kernels of the GSBFN actor-critic and the maze, and a fast trial runner.

network.py, agent.py and tasks/maze.py are the plain numpy reference; this module computes the
same math (Eqs. 1-14) in `@njit` functions and runs a whole maze trial in one compiled loop.
`run_maze_trial_fast` has the signature and result of `train.run_trial` and works on the very
arrays of the reference `GSBFN` objects (c, w, e, eps, tau, ids, n, next_id, eta), so that
`state_dict()`, the recording and a later reference trial see the state the fast trial left.

Backends (the `backend` argument):

* "numpy":      the reference `train.run_trial`.
* "numba-full": a straight port: every unit enters every sum.
* "numba":      (default) a unit enters the features only where its activation is at least
  e^-CUTOFF_LOG (about 2.3e-16) times the largest one at that state (Eqs. 8-9); such units are
  found with a uniform grid over the arena (2-D states), searching farther where no unit is
  within NEAR_RADIUS of the state. A dropped unit would have had b_i < 2.3e-16.

Neither backend is bit-identical to the reference, because the reference's own last bits come
from CPU-specific library code that a scalar port cannot reproduce: numpy's AVX-512 `exp` and
`tanh` and OpenBLAS's FMA-blocked matrix-vector products. Here exp is `_exp_nonpos` (at most one
ulp from the C library's), tanh the C library's. The maze physics (walls, reward, goal test) is
bit-identical to `ContinuousMaze` (hypot is correctly rounded like Python's `math.hypot`).
tests/test_kernels.py states the tolerances against the reference and checks that the fast path
agrees with itself bit for bit however often a trial is interrupted and resumed.

Cost per step: the features touch only the grid cells near the state; the per-unit trace updates
(Eqs. 5-6, 12) visit only the "active" rows, those with a nonzero trace (every other row would
be left as it is: 0 * decay + 0 = 0, w + 0 = w), and ages are kept as birth steps, so that no
step is O(N). What is O(N) (grid and active rows rebuilt, ages written back) happens once per
call, i.e. per trial.

Growth happens outside the compiled loop: before each step the loop checks that either network
has room for one more unit (one allocation per network and step at most, Eqs. 10-11); if not it
returns NEED_ROOM, the caller grows the network by its own blocks (`GSBFN.reserve`) and calls
again at the same step. Features are a deterministic function of the state and of the live units
(the grid cells keep their units in row order), so recomputing them on resumption changes
nothing.
"""

from __future__ import annotations

import math
import sys
import weakref
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import types
from numba.extending import intrinsic

from .network import GSBFN, UnitCapError
from .tasks.maze import CLEARANCE, END_TOLERANCE, ContinuousMaze, all_walls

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


class MazeConst(NamedTuple):
    walls: np.ndarray  # (K, 4) segments, inner walls then the arena's sides
    goal_x: float
    goal_y: float
    goal_radius: float
    u_max: float
    dt: float
    sign: float  # Eq. (14): -1 'negative', +1 'as_printed'
    max_steps: int
    slide: bool


class AgentConst(NamedTuple):
    gamma: float
    beta: float
    alpha: float
    lam: float
    u_max: np.ndarray  # u_j^max of Eq. (1)
    terminal_zero: bool


# ====================================================================== elementary functions
@intrinsic
def _bits_as_float(typingctx, bits):
    """The float64 whose bit pattern is the int64 `bits` (no instruction)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # ln 2 split so that k * _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.90821492927058770002e-10
_C = [1.0 / math.factorial(k) for k in range(14)]
_C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9, _C10, _C11, _C12, _C13 = _C[2:]


@njit(cache=True, inline="always")
def _exp_nonpos(x):
    """exp(x) for -708 <= x <= 0, at most one ulp from the C library's; branch-free so that a loop
    of it vectorizes. exp(x) = 2^k exp(r), |r| <= ln2 / 2, exp(r) by its Taylor series to r^13
    (truncation < 1e-17)."""
    kf = np.floor(x * _LOG2E + 0.5)
    r = (x - kf * _LN2_HI) - kf * _LN2_LO
    p = _C13
    p = p * r + _C12
    p = p * r + _C11
    p = p * r + _C10
    p = p * r + _C9
    p = p * r + _C8
    p = p * r + _C7
    p = p * r + _C6
    p = p * r + _C5
    p = p * r + _C4
    p = p * r + _C3
    p = p * r + _C2
    p = p * r + 1.0
    p = p * r + 1.0
    return p * _bits_as_float((np.int64(kf) + 1023) << 52)  # times 2^k, k >= -1022: a normal double


@njit(cache=True, inline="always")
def _two_prod(a, b):
    """a * b = p + err exactly (Veltkamp split; |a|, |b| < 2^996)."""
    p = a * b
    t = 134217729.0 * a
    ah = t - (t - a)
    al = a - ah
    t = 134217729.0 * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2), correctly rounded except in astronomically rare cases, so that it agrees
    with Python's math.hypot (which the reference maze uses) where the C library's does not."""
    ax, ay = abs(x), abs(y)
    big = max(ax, ay)
    if big == 0.0 or not math.isfinite(big) or math.isnan(ax + ay):
        return math.hypot(x, y)
    _, ex = math.frexp(big)
    ax = math.ldexp(ax, -ex)  # scaled so that the squares neither overflow nor underflow
    ay = math.ldexp(ay, -ex)
    p1, e1 = _two_prod(ax, ax)
    p2, e2 = _two_prod(ay, ay)
    s = p1 + p2  # s + lo = ax^2 + ay^2 (to ~2^-100)
    bb = s - p1
    lo = (((p1 - (s - bb)) + (p2 - bb)) + e1) + e2
    h = math.sqrt(s + lo)
    hh, he = _two_prod(h, h)
    h += (((s - hh) - he) + lo) / (2.0 * h)  # one Newton step on the exact residual
    return math.ldexp(h, ex)


# ====================================================================== features, Eqs. (8)-(9)
@njit(cache=True, inline="always")
def _log_act(c, i, s, m):
    """log a_i(s) = -1/2 ||M (s - c_i)||^2, M diagonal.                       Eq. (9)"""
    if c.shape[1] == 2:
        d0 = (s[0] - c[i, 0]) * m[0]
        d1 = (s[1] - c[i, 1]) * m[1]
        return (d0 * d0 + d1 * d1) * -0.5
    acc = 0.0
    for j in range(c.shape[1]):
        dj = (s[j] - c[i, j]) * m[j]
        acc += dj * dj
    return acc * -0.5


@njit(cache=True)
def _finish_features(buf, nc, q_max, cut):
    """From the candidates' log activations: the rows within `cut` of the largest, a_i and b_i."""
    if nc == 0:
        buf.kept[0] = 0
        buf.scal[0] = 0.0
        buf.scal[1] = -np.inf
        buf.scal[2] = 0.0
        return
    rows, ex = buf.rows, buf.cand_ex
    k = 0
    for j in range(nc):  # branch-free compaction: write always, advance when kept
        x = buf.cand_q[j] - q_max
        rows[k] = buf.cand_rows[j]
        ex[k] = x
        k += x >= -cut
    for j in range(k):  # a_i / max_k a_k: stable even when every a_i underflows (vectorized)
        ex[j] = _exp_nonpos(ex[j])
    total = 0.0
    for j in range(k):
        total += ex[j]
    a_max = math.exp(q_max)  # max_i a_i(s)
    a, b = buf.a, buf.b
    for j in range(k):
        i = rows[j]
        a[i] = ex[j] * a_max  # a_i(s)                                        Eq. (9)
        b[i] = ex[j] / total  # b_i = a_i / sum_k a_k                         Eq. (8)
    buf.kept[0] = k
    buf.scal[0] = a_max
    buf.scal[1] = q_max
    buf.scal[2] = 1.0 / total  # max_i b_i: a_i / max_k a_k is 1 there


@njit(cache=True)
def features_full(net, con, ix, buf, s):
    """Features of state s over every live unit (the order of the rows). log a_i as _log_act
    computes it, the same operations in the same order, one dimension at a time over all units."""
    n = net.state[NS_N]
    q = buf.cand_q
    for i in range(n):
        q[i] = 0.0
    for j in range(ix.ct.shape[0]):
        sj, mj, row = s[j], con.m[j], ix.ct[j]
        for i in range(n):
            d = (sj - row[i]) * mj
            q[i] += d * d
    for i in range(n):
        q[i] *= -0.5  # log a_i(s) = -1/2 ||M (s - c_i)||^2                      Eq. (9)
        buf.cand_rows[i] = i
    _finish_features(buf, n, _max(q, n), con.cut)


@njit(cache=True, inline="always")
def _max(v, n):
    """max(v[:n]) (-inf if n = 0); four running maxima, as the order does not matter."""
    m0 = m1 = m2 = m3 = -np.inf
    for j in range(0, n - 3, 4):
        m0 = v[j] if v[j] > m0 else m0
        m1 = v[j + 1] if v[j + 1] > m1 else m1
        m2 = v[j + 2] if v[j + 2] > m2 else m2
        m3 = v[j + 3] if v[j + 3] > m3 else m3
    for j in range(n - n % 4, n):
        m0 = v[j] if v[j] > m0 else m0
    m0 = m1 if m1 > m0 else m0
    m2 = m3 if m3 > m2 else m2
    return m2 if m2 > m0 else m0


@njit(cache=True, inline="always")
def _cell_coord(v, v0, inv_h, nv):
    k = int(np.floor((v - v0) * inv_h))
    return 0 if k < 0 else (nv - 1 if k >= nv else k)


@njit(cache=True, inline="always")
def _cell_of_point(ix, x, y):
    nx, ny = ix.dims[0], ix.dims[1]
    g = ix.geom
    return _cell_coord(y, g[1], g[3], ny) * nx + _cell_coord(x, g[0], g[2], nx)


@njit(cache=True)
def features(net, con, ix, buf, s):
    """Features of state s (Eqs. 8-9), with the grid when it is on: the units in the cells within
    sqrt(rho^2 + 2 cut) of s, rho = NEAR_RADIUS. If the nearest of them is within rho, every unit
    with log a_i >= log max_k a_k - cut is among them; if not, rho doubles (until the box holds
    the whole grid)."""
    if ix.dims[2] == 0 or net.state[NS_N] == 0:
        features_full(net, con, ix, buf, s)
        return
    g = ix.geom
    nx, ny = ix.dims[0], ix.dims[1]
    x, y = s[0], s[1]
    m0, m1 = con.m[0], con.m[1]
    cand_q, cand_rows = buf.cand_q, buf.cand_rows
    rho2 = g[4]
    for _ in range(64):  # (a bound only against a non-finite s; 2^64 rho covers any grid)
        r = math.sqrt(rho2 + 2.0 * con.cut)  # search radius in units of ||M (s - c)||
        ix0 = _cell_coord(x - r / m0, g[0], g[2], nx)
        ix1 = _cell_coord(x + r / m0, g[0], g[2], nx)
        iy0 = _cell_coord(y - r / m1, g[1], g[3], ny)
        iy1 = _cell_coord(y + r / m1, g[1], g[3], ny)
        nc = 0
        for cy in range(iy0, iy1 + 1):
            for cx in range(ix0, ix1 + 1):
                cell = cy * nx + cx
                xs, ys, rows = ix.cell_c[cell, 0], ix.cell_c[cell, 1], ix.cell_rows[cell]
                for j in range(ix.count[cell]):
                    d0 = (x - xs[j]) * m0  # as _log_act                          Eq. (9)
                    d1 = (y - ys[j]) * m1
                    cand_q[nc + j] = (d0 * d0 + d1 * d1) * -0.5
                    cand_rows[nc + j] = rows[j]
                nc += ix.count[cell]
        q_max = _max(cand_q, nc)
        if (nc and -2.0 * q_max <= rho2) or (ix0 == 0 and iy0 == 0 and ix1 == nx - 1 and iy1 == ny - 1):
            break
        rho2 *= 4.0
    _finish_features(buf, nc, q_max, con.cut)


@njit(cache=True, inline="always")
def clear_features(buf):
    """Zero the dense a, b entries of buf (so the next state starts from zeros)."""
    for j in range(buf.kept[0]):
        i = buf.rows[j]
        buf.a[i] = 0.0
        buf.b[i] = 0.0
    buf.kept[0] = 0


@njit(cache=True, inline="always")
def output(w, buf, o):
    """sum_i w_io b_i(s) over the rows of buf (Eq. 1's actor sum, Eq. 3's V)."""
    acc = 0.0
    for j in range(buf.kept[0]):
        i = buf.rows[j]
        acc += buf.b[i] * w[i, o]
    return acc


@njit(cache=True, inline="always")
def outputs(w, buf, out):
    """out[o] = output(w, buf, o) for every column o of w, four columns per pass over the rows
    (the sums stay in registers; an array of sums is slower than one pass per column): each
    sum takes the same terms in the same order, so the same bits."""
    k = w.shape[1]
    for o in range(0, k, 4):
        m = min(4, k - o)
        a0 = a1 = a2 = a3 = 0.0
        for j in range(buf.kept[0]):
            i = buf.rows[j]
            bi = buf.b[i]
            a0 += bi * w[i, o]
            if m > 1:
                a1 += bi * w[i, o + 1]
            if m > 2:
                a2 += bi * w[i, o + 2]
            if m > 3:
                a3 += bi * w[i, o + 3]
        out[o] = a0
        if m > 1:
            out[o + 1] = a1
        if m > 2:
            out[o + 2] = a2
        if m > 3:
            out[o + 3] = a3


# ====================================================================== the grid
@njit(cache=True)
def grid_build(net, ix):
    """Fill the grid from the live units, each cell in row order (and ix.ct, the transposed
    centres, for the full scan). Returns True, or False when a cell overflows; dims[3] is then
    the number of slots per cell needed."""
    for i in range(net.state[NS_N]):
        for j in range(net.c.shape[1]):
            ix.ct[j, i] = net.c[i, j]
    ix.dims[3] = 0
    if ix.dims[2] == 0:
        return True
    count = ix.count
    count[:] = 0
    slots = ix.cell_rows.shape[1]
    need = 0
    for i in range(net.state[NS_N]):
        cell = _cell_of_point(ix, net.c[i, 0], net.c[i, 1])
        ix.cell_of[i] = cell
        k = count[cell]
        if k < slots:
            ix.cell_rows[cell, k] = i
            ix.cell_c[cell, 0, k] = net.c[i, 0]
            ix.cell_c[cell, 1, k] = net.c[i, 1]
        count[cell] = k + 1
        need = max(need, k + 1)
    if need > slots:
        ix.dims[3] = need
        return False
    return True


@njit(cache=True, inline="always")
def _grid_room(ix, x, y):
    """A unit allocated at (x, y) finds a free slot."""
    if ix.dims[2] == 0:
        return True
    return ix.count[_cell_of_point(ix, x, y)] < ix.cell_rows.shape[1]


@njit(cache=True)
def _grid_insert(ix, i, x, y):
    """Row i (the largest live row) is a new unit at (x, y)."""
    if ix.dims[2] == 0:
        return
    cell = _cell_of_point(ix, x, y)
    k = ix.count[cell]
    ix.cell_rows[cell, k] = i
    ix.cell_c[cell, 0, k] = x
    ix.cell_c[cell, 1, k] = y
    ix.count[cell] = k + 1
    ix.cell_of[i] = cell


@njit(cache=True)
def _grid_remove(ix, i, last):
    """Row i is removed and row `last` moves into it (swap-remove); cells stay in row order."""
    if ix.dims[2] == 0:
        return
    rows, cc = ix.cell_rows, ix.cell_c
    cell = ix.cell_of[i]
    k = ix.count[cell]
    j = 0
    while rows[cell, j] != i:
        j += 1
    for jj in range(j, k - 1):
        rows[cell, jj] = rows[cell, jj + 1]
        cc[cell, 0, jj] = cc[cell, 0, jj + 1]
        cc[cell, 1, jj] = cc[cell, 1, jj + 1]
    ix.count[cell] = k - 1
    if i == last:
        return
    cell = ix.cell_of[last]
    k = ix.count[cell]  # `last` is the largest row: the last entry of its cell
    x, y = cc[cell, 0, k - 1], cc[cell, 1, k - 1]
    j = k - 1
    while j > 0 and rows[cell, j - 1] > i:
        rows[cell, j] = rows[cell, j - 1]
        cc[cell, 0, j] = cc[cell, 0, j - 1]
        cc[cell, 1, j] = cc[cell, 1, j - 1]
        j -= 1
    rows[cell, j] = i
    cc[cell, 0, j] = x
    cc[cell, 1, j] = y
    ix.cell_of[i] = cell


# ====================================================================== allocation, elimination
@njit(cache=True, inline="always")
def needs_room(net, con, ix, s):
    """Before a step: this network could not take one more unit at s without growing (at
    max_units it does not grow: an allocation there is the UnitCapError of the reference).
    A full grid cell is told by dims[3] > slots."""
    n = net.state[NS_N]
    if n == net.c.shape[0] and n < con.max_units:
        return True
    if _grid_room(ix, s[0], s[1]):
        return False
    ix.dims[3] = ix.cell_rows.shape[1] + 1
    return True


@njit(cache=True)
def activity_begin(net, ix):
    """At a call's start: the active rows, those with e_i or eps_i nonzero (the per-unit trace
    updates, Eqs. 5-6 and 12, leave every other row as it is, so only these are visited), and
    the ages as birth steps of a clock starting at 0 (so that an age costs nothing per step)."""
    k = 0
    for i in range(net.state[NS_N]):
        ix.birth[i] = -net.tau[i]
        if net.e[i] != 0.0 or net.eps[i] != 0.0:
            ix.act[k] = i
            ix.pos[i] = k
            k += 1
        else:
            ix.pos[i] = -1
    ix.meta[0] = k
    ix.meta[1] = 0


@njit(cache=True)
def activity_end(net, ix):
    """At a call's end: the ages back into tau."""
    for i in range(net.state[NS_N]):
        net.tau[i] = ix.meta[1] - ix.birth[i]


@njit(cache=True, inline="always")
def join_active(ix, buf):
    """The rows of these features (b_i > 0) become active (a row stays active within a call)."""
    for j in range(buf.kept[0]):
        i = buf.rows[j]
        if ix.pos[i] < 0:
            ix.act[ix.meta[0]] = i
            ix.pos[i] = ix.meta[0]
            ix.meta[0] += 1


@njit(cache=True)
def allocate(net, con, ix, s):
    """A new unit at c = s with zero weights and fresh traces (Sec. 3.1, Eq. 10); its row, or -1
    when the network already has max_units units. The caller guarantees a free row."""
    n = net.state[NS_N]
    if n >= con.max_units:
        return -1
    for j in range(net.c.shape[1]):
        net.c[n, j] = s[j]  # c_i = s(t)                                     Eq. (10)
        ix.ct[j, n] = s[j]
    for o in range(net.w.shape[1]):
        net.w[n, o] = 0.0  # omega_i = 0
    net.e[n] = 0.0
    net.eps[n] = 0.0
    ix.birth[n] = ix.meta[1]  # tau = 0 (tau is written from the birth steps at the call's end)
    ix.pos[n] = -1  # zero traces: not active
    net.ids[n] = net.state[NS_NEXT_ID]
    net.state[NS_NEXT_ID] += 1
    net.state[NS_N] = n + 1
    _grid_insert(ix, n, s[0], s[1])
    return n


@njit(cache=True)
def remove(net, ix, i):
    """Eliminate row i: the last live row moves into it."""
    last = net.state[NS_N] - 1
    for j in range(net.c.shape[1]):
        net.c[i, j] = net.c[last, j]
        ix.ct[j, i] = ix.ct[j, last]
    for o in range(net.w.shape[1]):
        net.w[i, o] = net.w[last, o]
    net.e[i] = net.e[last]
    net.eps[i] = net.eps[last]
    net.ids[i] = net.ids[last]
    ix.birth[i] = ix.birth[last]  # the age
    net.state[NS_N] = last
    _grid_remove(ix, i, last)
    p = ix.pos[i]  # out of the active rows (the last one takes its place there)
    if p >= 0:
        k = ix.meta[0] - 1
        moved = ix.act[k]
        ix.act[p] = moved
        ix.pos[moved] = p
        ix.meta[0] = k
        ix.pos[i] = -1
    if i != last:  # row `last` is now row i
        q = ix.pos[last]
        ix.pos[i] = q
        if q >= 0:
            ix.act[q] = i
        ix.pos[last] = -1


@njit(cache=True, inline="always")
def visit_all_rows(net, con, ix):
    """Most rows are active: a plain loop over all rows (it vectorizes) beats the list. Both
    give the same bits, as an inactive row stays as it is."""
    return ix.meta[0] >= con.all_rows_at * net.state[NS_N]


@njit(cache=True, inline="always")
def _trace_row(eps, a, birth, i, kappa, eps_max, age_min):
    eps[i] = eps[i] * kappa + a[i]  # eps_i <- kappa eps_i + a_i(s(t))              Eq. (12)
    return (eps[i] > eps_max) & (birth[i] < age_min)  # Eq. (13)


@njit(cache=True)
def traces_and_hits(net, con, ix, buf):
    """AE-GSBFN: eps_i (Eq. 12), tau_i and eta for one control step; returns how many units meet
    Eq. (13). Only the active rows change (the others keep eps_i = 0 = kappa 0 + 0)."""
    ix.meta[1] += 1  # tau_i += 1 for every unit: existing time, one control step
    age_min = ix.meta[1] - con.t_erase  # tau_i > T_erase <=> birth_i < clock - T_erase
    eps, a, birth, act = net.eps, buf.a, ix.birth, ix.act
    hits = 0
    if visit_all_rows(net, con, ix):
        for i in range(net.state[NS_N]):
            hits += _trace_row(eps, a, birth, i, con.kappa, con.eps_max, age_min)
    else:
        for j in range(ix.meta[0]):
            hits += _trace_row(eps, a, birth, act[j], con.kappa, con.eps_max, age_min)
    net.state[NS_ETA] += 1  # eta: control time since the last elimination
    return hits


@njit(cache=True)
def choose_victims(net, con, ix, buf, s):
    """Rows meeting Eq. (13), into ix.hits in ascending order: all of them ('all') or the one
    most active at s ('most_active', first of equals). Returns how many."""
    age_min = ix.meta[1] - con.t_erase
    nh = 0
    for j in range(ix.meta[0]):
        i = ix.act[j]
        if net.eps[i] > con.eps_max and ix.birth[i] < age_min:  # Eq. (13)
            k = nh  # insertion in ascending row order
            while k > 0 and ix.hits[k - 1] > i:
                ix.hits[k] = ix.hits[k - 1]
                k -= 1
            ix.hits[k] = i
            nh += 1
    if con.rule_all or nh <= 1:
        return nh
    best, best_a = -1, -1.0
    for j in range(nh):
        i = ix.hits[j]
        a = buf.a[i]  # a_i(s(t)) as the features hold it, or, for a unit they left out, computed
        if a == 0.0:
            a = math.exp(_log_act(net.c, i, s, con.m) - buf.scal[1]) * buf.scal[0]
        if a > best_a:
            best, best_a = i, a
    ix.hits[0] = best
    return 1


# ====================================================================== the maze
@njit(cache=True)
def first_hit(walls, x, y, dx, dy):
    """ContinuousMaze.first_hit: smallest t in [0, 1] at which p + t d meets a wall, and its index."""
    t_min, hit = 2.0, -1
    for k in range(walls.shape[0]):
        ax, ay, bx, by = walls[k, 0], walls[k, 1], walls[k, 2], walls[k, 3]
        ex, ey = bx - ax, by - ay
        den = dx * ey - dy * ex
        if den == 0.0:
            continue
        wx, wy = ax - x, ay - y
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        if -END_TOLERANCE <= u <= 1.0 + END_TOLERANCE and -1e-12 <= t <= 1.0 and t < t_min:
            t_min, hit = t, k
    return t_min, hit


@njit(cache=True)
def move(walls, slide, x, y, dx, dy):
    """ContinuousMaze.move: where a move by (dx, dy) from (x, y) ends, honouring the walls."""
    t, k = first_hit(walls, x, y, dx, dy)
    if k < 0:
        return x + dx, y + dy
    f = t - CLEARANCE / hypot(dx, dy)
    if not f > 0.0:  # max(0.0, f) as Python evaluates it
        f = 0.0
    nx, ny = x + f * dx, y + f * dy
    if not slide:
        return nx, ny
    ax, ay, bx, by = walls[k, 0], walls[k, 1], walls[k, 2], walls[k, 3]
    ex, ey = bx - ax, by - ay
    rest = 1.0 - f
    proj = (dx * ex + dy * ey) * rest / (ex * ex + ey * ey)
    sx, sy = proj * ex, proj * ey
    if sx == 0.0 and sy == 0.0:
        return nx, ny
    t2, k2 = first_hit(walls, nx, ny, sx, sy)
    if k2 < 0:
        return nx + sx, ny + sy
    f2 = t2 - CLEARANCE / hypot(sx, sy)
    if not f2 > 0.0:
        f2 = 0.0
    return nx + f2 * sx, ny + f2 * sy


@njit(cache=True, inline="always")
def _clip(u, lim):
    """min(max(u, -lim), lim) as Python evaluates it."""
    if -lim > u:
        u = -lim
    if lim < u:
        u = lim
    return u


@njit(cache=True, inline="always")
def _record(ev_i, ev_f, ev_n, t, net_idx, kind, uid, c_row, h, a_max):
    k = ev_n[0]
    ev_i[k, EV_STEP] = t
    ev_i[k, EV_NET] = net_idx
    ev_i[k, EV_KIND] = kind
    ev_i[k, EV_UID] = uid
    dim = c_row.shape[0]
    for j in range(dim):
        ev_f[k, j] = c_row[j]
    ev_f[k, dim] = h
    ev_f[k, dim + 1] = a_max
    ev_n[0] = k + 1


@njit(cache=True)
def _eliminate(net, con, ix, buf, s, t, net_idx, ev_i, ev_f, ev_n):
    """Eqs. (12)-(13) for one network; returns the number of units removed."""
    if not con.eliminate:
        return 0
    if traces_and_hits(net, con, ix, buf) == 0:
        return 0
    nv = choose_victims(net, con, ix, buf, s)
    for j in range(nv - 1, -1, -1):  # highest row first keeps the lower rows valid
        i = ix.hits[j]
        _record(ev_i, ev_f, ev_n, t, net_idx, ELIMINATE, net.ids[i], net.c[i], 0.0, 0.0)
        remove(net, ix, i)
    net.state[NS_ETA] = 0  # "eta is initialized at 0, when a basis function is eliminated"
    return nv


@njit(cache=True, inline="always")
def _critic_row(e, w, b, i, gl, ad):
    e[i] = e[i] * gl + b[i]  # e_i <- gamma lambda e_i + b_i(s(t))                  Eq. (6)
    w[i, 0] += ad * e[i]  # v_i += alpha delta e_i                                  Eq. (5)


@njit(cache=True, inline="always")
def _allocation_due(net, con, h_abs, buf):
    act = buf.scal[2] if con.test_b else buf.scal[0]  # max_i b_i or max_i a_i
    due = h_abs > con.delta_max and act < con.a_min  # Eq. (10)
    if con.eliminate:
        due = due and net.state[NS_ETA] > con.t_add  # Eq. (11)
    return due


@njit(cache=True, inline="always")
def _act(ag, actor, actor_c, actor_ix, fa, s, n_row, u):
    """u_j = u_j^max g(sum_i omega_ij b_i(s) + n_j), g(x) = tanh(x / 2), with the actor's
    features of s written to fa.                                                      Eq. (1)"""
    features(actor, actor_c, actor_ix, fa, s)
    outputs(actor.w, fa, u)  # u_j <- sum_i omega_ij b_i(s)
    for j in range(u.shape[0]):
        u[j] = math.tanh((u[j] + n_row[j]) * 0.5) * ag.u_max[j]


@njit(cache=True)
def _learn(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
           terminated, refresh_next, n_row, t, trial_f, trial_i, counts, ev_i, ev_f, ev_n):
    """agent.learn for step t: s(t) -> s_next under the noise n_row, with fa and fc the actor's
    and the critic's features of s(t). The TD error (Eqs. 2-3), the actor and critic updates
    (Eqs. 4-6), AE-GSBFN's traces and elimination (Eqs. 12-13), allocation (Eqs. 10-11). Leaves
    the critic's features of s_next in fcn (recomputed after a change of the critic's units if
    refresh_next), delta and V(s(t)) in trial_f. The caller has made room for one unit per
    network and for the events. Returns GOING, UNIT_CAP (trial_i[TI_AUX]: the network) or BAD_TD."""
    # ---- TD error, Eqs. (2)-(3)
    v_t = output(critic.w, fc, 0) if fc.kept[0] else 0.0  # V(s(t))                  Eq. (3)
    if terminated and ag.terminal_zero:
        v_next = 0.0
    else:
        features(critic, critic_c, critic_ix, fcn, s_next)
        v_next = output(critic.w, fcn, 0) if critic.state[NS_N] else 0.0
    delta = r + ag.gamma * v_next - v_t  # Eq. (2)
    trial_f[TF_DELTA], trial_f[TF_VALUE] = delta, v_t
    # ---- actor: omega_ij += beta delta n_j b_i(s(t))                                Eq. (4)
    bd = ag.beta * delta
    k = n_row.shape[0]
    for jj in range(fa.kept[0]):
        i = fa.rows[jj]
        for j in range(k):
            actor.w[i, j] += (fa.b[i] * n_row[j]) * bd
    # ---- critic: e_i <- gamma lambda e_i + b_i (Eq. 6); v_i += alpha delta e_i (Eq. 5)
    gl = ag.gamma * ag.lam
    ad = ag.alpha * delta
    join_active(critic_ix, fc)
    e, w_c, b_c, act = critic.e, critic.w, fc.b, critic_ix.act
    if visit_all_rows(critic, critic_c, critic_ix):
        for i in range(critic.state[NS_N]):
            _critic_row(e, w_c, b_c, i, gl, ad)
    else:
        for j in range(critic_ix.meta[0]):  # every row with e_i != 0 or b_i != 0
            _critic_row(e, w_c, b_c, act[j], gl, ad)
    if actor_c.eliminate:
        join_active(actor_ix, fa)
    # ---- AE-GSBFN: traces and elimination (Eqs. 12-13). Eliminating resets eta to
    # 0 <= T_add, so that network cannot also allocate in this step.
    rem_a = _eliminate(actor, actor_c, actor_ix, fa, s, t, ACTOR, ev_i, ev_f, ev_n)
    rem_c = _eliminate(critic, critic_c, critic_ix, fc, s, t, CRITIC, ev_i, ev_f, ev_n)
    # ---- allocation (Eqs. 10-11): h = delta n_j at the actor (largest |h|), delta at
    # the critic; a_max of s(t) from before any removal
    n_abs = 0.0
    for j in range(k):
        n_abs = max(n_abs, abs(n_row[j]))
    h_actor = abs(delta) * n_abs
    add_a = _allocation_due(actor, actor_c, h_actor, fa)
    add_c = _allocation_due(critic, critic_c, abs(delta), fc)
    if add_a:
        row = allocate(actor, actor_c, actor_ix, s)
        if row < 0:
            trial_i[TI_AUX] = ACTOR
            return UNIT_CAP
        _record(ev_i, ev_f, ev_n, t, ACTOR, ALLOCATE, actor.ids[row], s, h_actor, fa.scal[0])
    if add_c:
        row = allocate(critic, critic_c, critic_ix, s)
        if row < 0:
            trial_i[TI_AUX] = CRITIC
            return UNIT_CAP
        _record(ev_i, ev_f, ev_n, t, CRITIC, ALLOCATE, critic.ids[row], s, abs(delta), fc.scal[0])
    if not math.isfinite(delta):
        return BAD_TD
    counts[0] += add_a
    counts[1] += add_c
    counts[2] += rem_a
    counts[3] += rem_c
    if (rem_c or add_c) and refresh_next:
        clear_features(fcn)  # the critic's units changed: features of s(t+dt) again
        features(critic, critic_c, critic_ix, fcn, s_next)
    return GOING


@njit(cache=True, _nrt=False)  # no reference counting: every array belongs to the caller
def maze_trial(maze, ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc0, fc1,
               noise, learn, t_stop, path, rewards, trial_f, trial_i, counts, ev_i, ev_f, ev_n, work):
    """Run (the rest of) one maze trial from step trial_i[TI_T] at state trial_f[TF_X, TF_Y]:
    actor (Eq. 1), maze (Eq. 14), and with `learn` the critic and all updates (Eqs. 2-13), in the
    order of agent.act + ContinuousMaze.step + agent.learn. Writes s(t+1) to path[t + 1], r(t) to
    rewards[t] and the network events to ev_i, ev_f. The grids are rebuilt from the live units
    first. Returns a status:

    DONE        goal reached or time out;
    STEP_LIMIT  t reached t_stop;
    NEED_ROOM   a network or a grid cell is full (or a grid overflowed when built): nothing of
                step t is done, grow and call again;
    EVENTS_FULL the event buffer might overflow in step t: nothing of it is done;
    UNIT_CAP    an allocation beyond max_units in step t (trial_i[TI_AUX]: the network);
    BAD_STATE   the maze returned a non-finite state in step t;
    BAD_TD      the TD error of step t is not finite.
    On the last three the trial cannot go on (the reference raises there). Otherwise trial_f,
    trial_i and counts carry what is needed to continue by calling again. fa, fc0, fc1 are left
    zeroed.
    """
    if trial_i[TI_DONE]:
        return DONE
    s = work[0:2]
    s_next = work[2:4]
    u = work[4:6]
    s[0], s[1] = trial_f[TF_X], trial_f[TF_Y]
    ret = trial_f[TF_RET]
    dist = trial_f[TF_DIST]
    t = trial_i[TI_T]
    if not (grid_build(actor, actor_ix) and grid_build(critic, critic_ix)):
        return NEED_ROOM
    activity_begin(actor, actor_ix)
    activity_begin(critic, critic_ix)
    fc, fcn = fc0, fc1
    if learn:
        features(critic, critic_c, critic_ix, fc, s)  # critic features of s(t)
    status = DONE
    while True:
        if t >= t_stop:
            status = STEP_LIMIT
            break
        if learn:
            if needs_room(actor, actor_c, actor_ix, s) or needs_room(critic, critic_c, critic_ix, s):
                status = NEED_ROOM
                break
            if ev_n[0] + actor.state[NS_N] + critic.state[NS_N] + 2 > ev_i.shape[0]:
                status = EVENTS_FULL
                break
        # ---- act (Eq. 1)
        _act(ag, actor, actor_c, actor_ix, fa, s, noise[t], u)
        # ---- the maze: ContinuousMaze.step
        dx = _clip(u[0], maze.u_max) * maze.dt
        dy = _clip(u[1], maze.u_max) * maze.dt
        s_next[0], s_next[1] = move(maze.walls, maze.slide, s[0], s[1], dx, dy)
        dist = hypot(maze.goal_x - s_next[0], maze.goal_y - s_next[1])
        r = maze.sign * dist  # Eq. (14)
        terminated = dist <= maze.goal_radius
        truncated = (not terminated) and t + 1 >= maze.max_steps
        if not (math.isfinite(s_next[0]) and math.isfinite(s_next[1])):
            status = BAD_STATE
            break
        if learn:
            # ---- Eqs. (2)-(13); then s(t+dt) becomes s(t): swap the critic's buffers
            status = _learn(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next,
                            r, terminated, not (terminated or truncated), noise[t], t, trial_f, trial_i,
                            counts, ev_i, ev_f, ev_n)
            if status != GOING:
                break
            clear_features(fc)
            fc, fcn = fcn, fc
        clear_features(fa)
        ret += r
        rewards[t] = r
        path[t + 1, 0], path[t + 1, 1] = s_next[0], s_next[1]
        s[0], s[1] = s_next[0], s_next[1]
        t += 1
        if terminated or truncated:
            trial_i[TI_DONE] = 1
            trial_i[TI_SUCCESS] = terminated
            break
    clear_features(fa)
    clear_features(fc)
    clear_features(fcn)
    activity_end(actor, actor_ix)
    activity_end(critic, critic_ix)
    trial_f[TF_X], trial_f[TF_Y] = s[0], s[1]
    trial_f[TF_RET] = ret
    trial_f[TF_DIST] = dist
    trial_i[TI_T] = t
    return status


# ====================================================================== a learner for any env
# Tasks whose environment runs outside the compiled code (the humanoid: DART) call the learner
# once or twice per control step: learner_act at s(t), learner_learn after the env's step. Ages
# and active rows live in the NetIndex from learner_begin to learner_end (one trial).
@njit(cache=True, _nrt=False)
def learner_begin(actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, s, with_actor):
    """A trial's start (and its resumption after a network grew): active rows and ages of both
    networks, the critic's features of s into fc and, with_actor, the actor's into fa."""
    grid_build(actor, actor_ix)  # (no grid here: the transposed centres)
    grid_build(critic, critic_ix)
    activity_begin(actor, actor_ix)
    activity_begin(critic, critic_ix)
    features(critic, critic_c, critic_ix, fc, s)
    if with_actor:
        features(actor, actor_c, actor_ix, fa, s)


@njit(cache=True, _nrt=False)
def learner_act(ag, actor, actor_c, actor_ix, fa, s, n_row, u):
    """agent.act: u(t) at s(t) under the noise n_row into u (Eq. 1); fa becomes the actor's
    features of s(t), which learner_learn uses."""
    clear_features(fa)
    _act(ag, actor, actor_c, actor_ix, fa, s, n_row, u)


@njit(cache=True, _nrt=False)
def learner_learn(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
                  terminated, n_row, t, trial_f, trial_i, counts, ev_i, ev_f, ev_n):
    """agent.learn for step t (see _learn). Returns GOING (fcn then holds the critic's features
    of s_next and fc is zeroed: the caller swaps them), NEED_ROOM or EVENTS_FULL (nothing done:
    grow, learner_begin again, call again), UNIT_CAP or BAD_TD."""
    if needs_room(actor, actor_c, actor_ix, s) or needs_room(critic, critic_c, critic_ix, s):
        return NEED_ROOM
    if ev_n[0] + actor.state[NS_N] + critic.state[NS_N] + 2 > ev_i.shape[0]:
        return EVENTS_FULL
    status = _learn(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
                    terminated, True, n_row, t, trial_f, trial_i, counts, ev_i, ev_f, ev_n)
    if status == GOING:
        clear_features(fc)
    return status


@njit(cache=True, _nrt=False)
def learner_end(actor, actor_ix, fa, critic, critic_ix, fc, fcn):
    """A trial's end (or a pause to grow): the ages back into tau, the feature buffers zeroed."""
    clear_features(fa)
    clear_features(fc)
    clear_features(fcn)
    activity_end(actor, actor_ix)
    activity_end(critic, critic_ix)


# ====================================================================== Python side
def _net_const(net: GSBFN, cut: float) -> NetConst:
    p = net.params
    return NetConst(np.ascontiguousarray(net.m, dtype=np.float64), float(p.delta_max), float(p.a_min),
                    float(p.kappa), float(p.eps_max), int(p.t_add), int(p.t_erase), int(p.max_units),
                    bool(p.eliminate), p.elimination_rule == "all", p.allocation_test == "b", float(cut),
                    ALL_ROWS_AT)


def _feat_buf(cap: int) -> FeatBuf:
    return FeatBuf(np.zeros(cap, np.int64), np.zeros(cap), np.zeros(cap), np.zeros(cap, np.int64),
                   np.zeros(cap), np.zeros(cap), np.zeros(1, np.int64), np.zeros(3))


def grid_geometry(arena, m, cut: float) -> tuple[np.ndarray, np.ndarray]:
    """Cells square in ||M (s - c)|| units, CELLS_PER_RADIUS per search radius
    sqrt(NEAR_RADIUS^2 + 2 cut), covering the arena (units outside it go to the border cells)."""
    x0, y0, x1, y1 = (float(v) for v in arena)
    radius = math.sqrt(NEAR_RADIUS**2 + 2.0 * cut)
    h = radius / CELLS_PER_RADIUS
    hx, hy = h / float(m[0]), h / float(m[1])
    nx = max(1, math.ceil((x1 - x0) / hx))
    ny = max(1, math.ceil((y1 - y0) / hy))
    geom = np.array([x0, y0, 1.0 / hx, 1.0 / hy, NEAR_RADIUS**2])
    return geom, np.array([nx, ny, 1, 0], dtype=np.int64)


class NetSide:
    """The kernels' view of one reference GSBFN and its buffers (resized when the network grew)."""

    def __init__(self, net: GSBFN, arena, use_grid: bool, cut: float | None = None):
        self.net = net
        use_grid = use_grid and net.dim == 2
        if cut is None:
            cut = CUTOFF_LOG if use_grid else FULL_CUTOFF_LOG
        self.const = _net_const(net, cut)
        self.state = np.zeros(3, dtype=np.int64)
        self.meta = np.zeros(2, dtype=np.int64)
        if use_grid:
            self.geom, self.dims = grid_geometry(arena, net.m, self.const.cut)
        else:
            self.geom, self.dims = np.zeros(5), np.array([1, 1, 0, 0], dtype=np.int64)
        self.count = np.zeros(int(self.dims[0] * self.dims[1]), dtype=np.int64)
        self._cells(16 if use_grid else 1)
        self._views_of = ()  # the network's arrays the cached views were made for

    def _cells(self, slots: int):
        self.cell_rows = np.zeros((len(self.count), slots), dtype=np.int64)
        self.cell_c = np.zeros((len(self.count), 2, slots))

    def views(self) -> tuple[NetArrays, NetIndex, FeatBuf, FeatBuf]:
        """Before a kernel call: n, next_id, eta copied in; the arrays, grid and feature buffers
        (made anew only after the network grew or the grid needed more slots)."""
        net = self.net
        self.state[0], self.state[1], self.state[2] = net.n, net.next_id, net.eta
        now = (net.c, net.w, net.e, net.eps, net.tau, net.ids)
        if len(now) != len(self._views_of) or any(a is not b for a, b in zip(now, self._views_of)) \
                or self._index.cell_rows is not self.cell_rows:
            cap = len(net.c)
            if not self._views_of or len(self._views_of[0]) != cap:
                self._bufs = (_feat_buf(cap), _feat_buf(cap))
                self._cell_of = np.zeros(cap, dtype=np.int64)
                self._rows = [np.zeros(cap, dtype=np.int64) for _ in range(4)]  # hits, act, pos, birth
                self._ct = np.zeros((net.dim, cap))
            self._arrays = NetArrays(*now, self.state)
            self._index = NetIndex(self.count, self.cell_rows, self.cell_c, self._cell_of, *self._rows,
                                   self.meta, self.geom, self.dims, self._ct)
            self._views_of = now
        return self._arrays, self._index, self._bufs[0], self._bufs[1]

    def built(self) -> tuple[NetArrays, NetIndex, FeatBuf, FeatBuf]:
        """views() with the grid built from the live units (for calling the kernels directly)."""
        while True:
            views = self.views()
            if grid_build(views[0], views[1]):
                return views
            self._cells(int(self.dims[3]))

    def write_back(self):
        self.net.n, self.net.next_id, self.net.eta = int(self.state[0]), int(self.state[1]), int(self.state[2])

    def make_room(self):
        """After NEED_ROOM: one more row (by the network's own blocks) and enough grid slots."""
        net = self.net
        if net.n == len(net.c) and net.n < net.params.max_units:
            net.reserve(net.n + 1)
        slots = self.cell_rows.shape[1]
        if self.dims[3] > slots:
            self._cells(max(int(self.dims[3]), 2 * slots))


def decode_events(ev_i: np.ndarray, ev_f: np.ndarray, n: int, dim: int) -> list[tuple]:
    """The first n events of the kernels' buffers as (step, network, kind, unit id, centre,
    detail) tuples, like TrialResult.events (the details worded as agent.learn words them)."""
    out = []
    for k in range(n):
        t, net, kind, uid = (int(v) for v in ev_i[k])
        centre = ev_f[k, :dim].copy()
        name = "actor" if net == ACTOR else "critic"
        if kind == ALLOCATE:
            h, a_max = float(ev_f[k, dim]), float(ev_f[k, dim + 1])
            out.append((t, name, "allocate", uid, centre, f"|h|={h:.3g}, max a={a_max:.3g}"))
        else:
            out.append((t, name, "eliminate", uid, centre, "eps>eps_max and tau>T_erase"))
    return out


class _DirectCall:
    """Calls one compiled overload of a numba function directly after the first call.

    Resolving the types of maze_trial's ~70 arrays costs the dispatcher ~15 us per call; a
    session's argument types never change (every array is made here with a fixed dtype and
    layout, noise is made float64 C-contiguous 2-D), so the overload found at the first call
    serves all later ones."""

    def __init__(self, dispatcher):
        self.dispatcher = dispatcher
        self.entry = None

    def __call__(self, *args):
        if self.entry is None:
            out = self.dispatcher(*args)
            sig = tuple(self.dispatcher.typeof_pyval(a) for a in args)
            self.entry = self.dispatcher.overloads[sig].entry_point
            return out
        return self.entry(*args)


def _trial_buffers(obj, agent, actor: NetSide, critic: NetSide):
    """What a compiled trial or step needs besides the networks: the agent's constants, the
    per-trial state arrays and the event buffers (grown on demand), set on obj."""
    ap = agent.p
    obj.agent_c = AgentConst(float(ap.gamma), float(ap.beta), float(ap.alpha), float(ap.lam),
                             np.ascontiguousarray(agent.u_max, dtype=np.float64), bool(ap.terminal_value_zero))
    obj.actor, obj.critic = actor, critic
    obj.dim = agent.actor.dim
    obj.trial_f = np.zeros(6)
    obj.trial_i = np.zeros(4, dtype=np.int64)
    obj.counts = np.zeros(4, dtype=np.int64)
    obj.ev_i = np.zeros((0, 4), dtype=np.int64)
    obj.ev_f = np.zeros((0, obj.dim + 2))
    obj.ev_n = np.zeros(1, dtype=np.int64)


class MazeSession:
    """Everything the compiled trial needs for one (env, agent, backend), kept between trials.
    It holds the agent's networks and the env, not the agent (which keys the session cache)."""

    def __init__(self, env: ContinuousMaze, agent, backend: str):
        p = env.params
        self.env, self.backend = env, backend
        self.maze = MazeConst(np.ascontiguousarray(all_walls(p)), float(p.goal[0]), float(p.goal[1]),
                              float(p.goal_radius), float(p.u_max), float(p.dt),
                              -1.0 if p.reward_sign == "negative" else 1.0, int(p.max_steps),
                              p.wall_contact == "slide")
        use_grid = backend == "numba"
        _trial_buffers(self, agent, NetSide(agent.actor, p.arena, use_grid), NetSide(agent.critic, p.arena, use_grid))
        self.path = np.zeros((p.max_steps + 1, 2))
        self.rewards = np.zeros(p.max_steps)
        self.zero_noise = np.zeros((p.max_steps, agent.k))
        self.work = np.zeros(6)  # s, s_next, u
        self._kernel = _DirectCall(maze_trial)

    def start(self, s0: np.ndarray):
        """A new trial at s0 (the networks' traces are the caller's business)."""
        self.trial_f[:] = 0.0
        self.trial_f[TF_X], self.trial_f[TF_Y] = s0
        self.trial_f[TF_DIST] = np.nan
        self.trial_i[:] = 0
        self.counts[:] = 0
        self.path[0] = s0

    def call(self, noise: np.ndarray, learn: bool, t_stop: int) -> tuple[int, list]:
        """One maze_trial call from the current trial state: its status and its events as
        (step, network, kind, unit id, centre, detail) tuples, like TrialResult.events."""
        a_arr, a_ix, fa, _ = self.actor.views()
        c_arr, c_ix, fc0, fc1 = self.critic.views()
        room = 2 * (self.actor.net.n + self.critic.net.n + 2) + 256  # events of >= 1 step
        if len(self.ev_i) < room:
            self.ev_i = np.zeros((2 * room, 4), dtype=np.int64)
            self.ev_f = np.zeros((2 * room, self.dim + 2))
        self.ev_n[0] = 0
        try:
            status = self._kernel(self.maze, self.agent_c, a_arr, self.actor.const, a_ix, fa,
                                  c_arr, self.critic.const, c_ix, fc0, fc1, noise, bool(learn), int(t_stop),
                                  self.path, self.rewards, self.trial_f, self.trial_i, self.counts,
                                  self.ev_i, self.ev_f, self.ev_n, self.work)
        finally:
            self.actor.write_back()
            self.critic.write_back()
        return status, self._events()

    def _events(self) -> list[tuple]:
        return decode_events(self.ev_i, self.ev_f, int(self.ev_n[0]), self.dim)

    @property
    def done(self) -> bool:
        """The trial is over (goal reached or time out)."""
        return bool(self.trial_i[TI_DONE])

    def run(self, noise: np.ndarray, learn: bool, trial: int = 0, t_stop: int | None = None) -> tuple[int, list]:
        """Run the trial started by start() to its end, or on to step t_stop (a later run()
        continues it; `done` tells which). Returns the steps done and the events. Grows the
        networks and the grid when the kernel asks; raises NumericalFault where the reference
        run_trial does."""
        limit = self.env.max_episode_steps if t_stop is None else min(int(t_stop), self.env.max_episode_steps)
        events = []
        while True:
            status, new = self.call(noise, learn, limit)
            events.extend(new)
            if status == DONE or status == STEP_LIMIT:
                return int(self.trial_i[TI_T]), events
            if status == NEED_ROOM:
                self.actor.make_room()
                self.critic.make_room()
            elif status in (UNIT_CAP, BAD_STATE, BAD_TD):
                self._raise(status, trial)
            # EVENTS_FULL: the events are out of the buffer now; go on

    def _raise(self, status: int, trial: int):
        """The reference run_trial's NumericalFault for a kernel's stop in step t."""
        from .train import NumericalFault

        t = int(self.trial_i[TI_T])
        if status == BAD_STATE:
            obs = self.work[2:4].copy()
            raise NumericalFault(f"trial {trial}, step {t}: the maze returned a non-finite state {obs}")
        if status == UNIT_CAP:
            net = self.actor.net if self.trial_i[TI_AUX] == ACTOR else self.critic.net
            raise NumericalFault(f"trial {trial}, step {t}: {net.name}: more than "
                                 f"max_units={net.params.max_units} units")
        delta, v = float(self.trial_f[TF_DELTA]), float(self.trial_f[TF_VALUE])
        raise NumericalFault(f"trial {trial}, step {t}: the critic's TD error is {delta} (V(s) = {v})")


class CompiledActorCritic:
    """An ActorCritic's per-trial and per-step methods (begin_trial, act, learn, end_trial) on
    the compiled kernels, working on the reference object's own arrays; what train.run_trial
    drives for a task whose environment is not compiled (the humanoid). Without a grid (the
    state is not 2-D), every unit is scanned; with backend "numba" a unit enters the sums only
    where a_i >= e^-CUTOFF_LOG max_k a_k (as in the maze), with "numba-full" wherever a_i / max_k a_k
    does not underflow. The network's n, next_id and eta are synchronised at end_trial (and
    before any growth or error)."""

    def __init__(self, agent, backend: str = "numba"):
        self.agent, self.backend = agent, backend
        self.p, self.k = agent.p, agent.k
        cut = CUTOFF_LOG if backend == "numba" else FULL_CUTOFF_LOG
        _trial_buffers(self, agent, NetSide(agent.actor, None, False, cut), NetSide(agent.critic, None, False, cut))
        self.u = np.zeros(self.k)
        self.n_row = np.zeros(self.k)
        self._begin = _DirectCall(learner_begin)
        self._act = _DirectCall(learner_act)
        self._learn = _DirectCall(learner_learn)
        self._end = _DirectCall(learner_end)
        self._t = 0
        self.last_delta = 0.0
        self.last_value = 0.0

    def _views(self):
        self._a_arr, self._a_ix, self._fa, _ = self.actor.views()
        self._c_arr, self._c_ix, self._fc, self._fcn = self.critic.views()

    def _call_begin(self, s: np.ndarray, with_actor: bool):
        self._views()
        self._begin(self._a_arr, self.actor.const, self._a_ix, self._fa, self._c_arr, self.critic.const,
                    self._c_ix, self._fc, s, with_actor)

    def _call_end(self):
        self._end(self._a_arr, self._a_ix, self._fa, self._c_arr, self._c_ix, self._fc, self._fcn)
        self.actor.write_back()
        self.critic.write_back()

    def begin_trial(self, s0: np.ndarray):
        """agent.begin_trial: traces restart; the critic's features of s0."""
        self.agent.actor.reset_trial_traces(self.p.reset_activation_trace)
        self.agent.critic.reset_trial_traces(self.p.reset_activation_trace)
        self._t = 0
        self._call_begin(np.ascontiguousarray(s0, dtype=np.float64), False)

    def act(self, s: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """agent.act: u(t) (a reused array)."""
        self.n_row[:] = noise
        self._act(self.agent_c, self._a_arr, self.actor.const, self._a_ix, self._fa, s, self.n_row, self.u)
        return self.u

    def learn(self, s: np.ndarray, r: float, s_next: np.ndarray, terminated: bool) -> list | tuple:
        """agent.learn: this step's events as (network, kind, unit id, centre, detail) tuples."""
        while True:
            status = self._learn(self.agent_c, self._a_arr, self.actor.const, self._a_ix, self._fa,
                                 self._c_arr, self.critic.const, self._c_ix, self._fc, self._fcn, s, s_next,
                                 float(r), bool(terminated), self.n_row, self._t, self.trial_f, self.trial_i,
                                 self.counts, self.ev_i, self.ev_f, self.ev_n)
            if status == GOING or status == BAD_TD:
                break
            self._call_end()  # pause: grow, then go on at the same step
            if status == NEED_ROOM:
                self.actor.make_room()
                self.critic.make_room()
            elif status == EVENTS_FULL:
                room = 2 * (self.agent.actor.n + self.agent.critic.n + 2) + 256
                self.ev_i = np.zeros((room, 4), dtype=np.int64)
                self.ev_f = np.zeros((room, self.dim + 2))
            elif status == UNIT_CAP:
                net = self.agent.actor if self.trial_i[TI_AUX] == ACTOR else self.agent.critic
                raise UnitCapError(f"{net.name}: more than max_units={net.params.max_units} units")
            self._call_begin(s, True)
        self.last_delta, self.last_value = float(self.trial_f[TF_DELTA]), float(self.trial_f[TF_VALUE])
        self._t += 1
        if status == BAD_TD:
            self._call_end()
            return ()
        self._fc, self._fcn = self._fcn, self._fc  # s(t+dt) becomes s(t)
        if not self.ev_n[0]:
            return ()
        events = [ev[1:] for ev in decode_events(self.ev_i, self.ev_f, int(self.ev_n[0]), self.dim)]
        self.ev_n[0] = 0
        return events

    def end_trial(self):
        """Ages, n, next_id and eta back into the networks (before the trainer reads them)."""
        self._call_end()


def compiled_agent(agent, backend: str = "numba") -> CompiledActorCritic:
    """The agent's compiled twin for this backend (made on first use, then reused)."""
    ses = _STEPPERS.get(agent)
    if ses is None or ses.backend != backend:
        ses = _STEPPERS[agent] = CompiledActorCritic(agent, backend)
    return ses


_STEPPERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


_SESSIONS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def maze_session(env, agent, backend: str = "numba") -> MazeSession:
    """The agent's session for this env and backend (made on first use, then reused)."""
    ses = _SESSIONS.get(agent)
    if ses is None or ses.env is not env or ses.backend != backend:
        ses = _SESSIONS[agent] = MazeSession(env, agent, backend)
    return ses


def _reference_run_trial():
    """train.run_trial as train.py defines it, also after the name was rebound to the fast path
    (taken when this module is imported, if train is loaded by then, else at the first call)."""
    global _REFERENCE
    if _REFERENCE is None:
        from . import train

        _REFERENCE = train.run_trial
    if _REFERENCE is run_maze_trial_fast:
        raise RuntimeError("train.run_trial was rebound before the reference could be kept: import "
                           "gsbfn.kernels before rebinding it")
    return _REFERENCE


_REFERENCE = getattr(sys.modules.get(__package__ + ".train"), "run_trial", None)


def fast_path_applies(task, agent) -> bool:
    """The compiled trial covers the 2-D maze with a 2-D action (anything else: the reference)."""
    return (getattr(task, "name", None) == "maze" and isinstance(task.env, ContinuousMaze)
            and agent.k == 2 and agent.actor.dim == 2)


def run_trial_fast(task, agent, noise: np.ndarray | None, learn: bool, trial: int = 0, backend: str = "numba"):
    """`train.run_trial` on the compiled kernels: the maze's whole trial in one compiled call
    (run_maze_trial_fast), any other task's learner per step (CompiledActorCritic)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend == "numpy":
        return _reference_run_trial()(task, agent, noise, learn, trial=trial)
    if fast_path_applies(task, agent):
        return run_maze_trial_fast(task, agent, noise, learn, trial=trial, backend=backend)
    return _reference_run_trial()(task, compiled_agent(agent, backend), noise, learn, trial=trial)


def run_maze_trial_fast(task, agent, noise: np.ndarray | None, learn: bool, trial: int = 0,
                        backend: str = "numba"):
    """`train.run_trial` computed by the compiled kernels: same arguments, same TrialResult
    (with the same events), the same NumericalFault messages. Tasks other than the maze, and
    backend="numpy", run the reference `train.run_trial` itself."""
    from .train import TrialResult

    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend == "numpy" or not fast_path_applies(task, agent):
        return _reference_run_trial()(task, agent, noise, learn, trial=trial)
    env = task.env
    ses = maze_session(env, agent, backend)
    s, _ = env.reset()
    # What agent.begin_trial does to the networks (the critic's features are the kernel's job).
    agent.actor.reset_trial_traces(agent.p.reset_activation_trace)
    agent.critic.reset_trial_traces(agent.p.reset_activation_trace)
    ses.start(s)
    if noise is None:
        noise = ses.zero_noise
    noise = np.ascontiguousarray(noise, dtype=np.float64)
    if noise.ndim != 2 or noise.shape[0] < env.max_episode_steps or noise.shape[1] != agent.k:
        raise ValueError(f"noise has shape {noise.shape}; needs ({env.max_episode_steps}, {agent.k})")
    try:
        steps, events = ses.run(noise, learn, trial)
    finally:
        if learn:
            agent.last_delta, agent.last_value = float(ses.trial_f[TF_DELTA]), float(ses.trial_f[TF_VALUE])
    tf, c = ses.trial_f, ses.counts
    env.s[0], env.s[1] = tf[TF_X], tf[TF_Y]
    env.t = steps
    success = bool(ses.trial_i[TI_SUCCESS])
    counts = {"alloc_actor": int(c[0]), "alloc_critic": int(c[1]), "elim_actor": int(c[2]), "elim_critic": int(c[3])}
    info = {"distance": float(tf[TF_DIST]), "success": success}  # ContinuousMaze.step's info
    return TrialResult(steps, float(tf[TF_RET]), success, info, np.nan, counts,
                       ses.path[: steps + 1].copy(), ses.rewards[:steps].copy(), events)
