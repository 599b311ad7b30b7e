"""Compiled features of a state, Eqs. (8)-(9): a_i(s) and b_i(s) over the units that matter at s,
the network outputs built on them (Eq. 1's sum, Eq. 3's V), and the uniform grid over a 2-D
arena that finds those units without scanning all of them."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .arrays import NS_N
from .elementary import exp_nonpos


# ====================================================================== features, Eqs. (8)-(9)
@njit(cache=True, inline="always")
def log_act(c, i, s, m):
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
        ex[j] = exp_nonpos(ex[j])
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
    """Features of state s over every live unit (the order of the rows). log a_i as log_act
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
def cell_of_point(ix, x, y):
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
                    d0 = (x - xs[j]) * m0  # as log_act                          Eq. (9)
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
        cell = cell_of_point(ix, net.c[i, 0], net.c[i, 1])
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
def grid_room(ix, x, y):
    """A unit allocated at (x, y) finds a free slot."""
    if ix.dims[2] == 0:
        return True
    return ix.count[cell_of_point(ix, x, y)] < ix.cell_rows.shape[1]


@njit(cache=True)
def grid_insert(ix, i, x, y):
    """Row i (the largest live row) is a new unit at (x, y)."""
    if ix.dims[2] == 0:
        return
    cell = cell_of_point(ix, x, y)
    k = ix.count[cell]
    ix.cell_rows[cell, k] = i
    ix.cell_c[cell, 0, k] = x
    ix.cell_c[cell, 1, k] = y
    ix.count[cell] = k + 1
    ix.cell_of[i] = cell


@njit(cache=True)
def grid_remove(ix, i, last):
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
