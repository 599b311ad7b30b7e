"""Compiled allocation and elimination of units (Eqs. 10-13): room for a unit, the active rows
and ages of a call, a new unit at s, the swap-remove of one, AE-GSBFN's activation traces and the
choice of the units to eliminate, and the events that record each change."""

from __future__ import annotations

import math

from numba import njit

from .arrays import ELIMINATE, EV_KIND, EV_NET, EV_STEP, EV_UID, NS_ETA, NS_N, NS_NEXT_ID
from .features import grid_insert, grid_remove, grid_room, log_act


# ====================================================================== allocation, elimination
@njit(cache=True, inline="always")
def needs_room(net, con, ix, s):
    """Before a step: this network could not take one more unit at s without growing (at
    max_units it does not grow: an allocation there is the UnitCapError of the reference).
    A full grid cell is told by dims[3] > slots."""
    n = net.state[NS_N]
    if n == net.c.shape[0] and n < con.max_units:
        return True
    if grid_room(ix, s[0], s[1]):
        return False
    ix.dims[3] = ix.cell_rows.shape[1] + 1
    return True


@njit(cache=True, inline="always")
def _any_nonzero(z, i):
    for o in range(z.shape[1]):  # (no columns without the actor trace)
        if z[i, o] != 0.0:
            return True
    return False


@njit(cache=True)
def activity_begin(net, ix):
    """At a call's start: the active rows, those with e_i, eps_i or a z_ij nonzero (the per-unit
    trace updates, Eqs. 4-6 and 12, leave every other row as it is, so only these are visited),
    and the ages as birth steps of a clock starting at 0 (so that an age costs nothing per step)."""
    k = 0
    for i in range(net.state[NS_N]):
        ix.birth[i] = -net.tau[i]
        if net.e[i] != 0.0 or net.eps[i] != 0.0 or _any_nonzero(net.z, i):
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
    for o in range(net.z.shape[1]):
        net.z[n, o] = 0.0
    net.e[n] = 0.0
    net.eps[n] = 0.0
    ix.birth[n] = ix.meta[1]  # tau = 0 (tau is written from the birth steps at the call's end)
    ix.pos[n] = -1  # zero traces: not active
    net.ids[n] = net.state[NS_NEXT_ID]
    net.state[NS_NEXT_ID] += 1
    net.state[NS_N] = n + 1
    grid_insert(ix, n, s[0], s[1])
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
    for o in range(net.z.shape[1]):  # the unit's trace goes with it
        net.z[i, o] = net.z[last, o]
    net.e[i] = net.e[last]
    net.eps[i] = net.eps[last]
    net.ids[i] = net.ids[last]
    ix.birth[i] = ix.birth[last]  # the age
    net.state[NS_N] = last
    grid_remove(ix, i, last)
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
            a = math.exp(log_act(net.c, i, s, con.m) - buf.scal[1]) * buf.scal[0]
        if a > best_a:
            best, best_a = i, a
    ix.hits[0] = best
    return 1


@njit(cache=True, inline="always")
def record_event(ev_i, ev_f, ev_n, t, net_idx, kind, uid, c_row, h, a_max):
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
def eliminate(net, con, ix, buf, s, t, net_idx, ev_i, ev_f, ev_n):
    """Eqs. (12)-(13) for one network; returns the number of units removed."""
    if not con.eliminate:
        return 0
    if traces_and_hits(net, con, ix, buf) == 0:
        return 0
    nv = choose_victims(net, con, ix, buf, s)
    for j in range(nv - 1, -1, -1):  # highest row first keeps the lower rows valid
        i = ix.hits[j]
        record_event(ev_i, ev_f, ev_n, t, net_idx, ELIMINATE, net.ids[i], net.c[i], 0.0, 0.0)
        remove(net, ix, i)
    net.state[NS_ETA] = 0  # "eta is initialized at 0, when a basis function is eliminated"
    return nv


@njit(cache=True, inline="always")
def allocation_due(net, con, h_abs, buf):
    act = buf.scal[2] if con.test_b else buf.scal[0]  # max_i b_i or max_i a_i
    due = h_abs > con.delta_max and act < con.a_min  # Eq. (10)
    if con.eliminate:
        due = due and net.state[NS_ETA] > con.t_add  # Eq. (11)
    return due
