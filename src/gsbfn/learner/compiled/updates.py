"""The compiled actor-critic of one control step: the action (Eq. 1), the TD error (Eqs. 2-3),
the actor and critic updates (Eqs. 4-6), then elimination and allocation (Eqs. 10-13); and the
learner_* kernels that a task whose environment is not compiled (the humanoid) calls around its
own step."""

from __future__ import annotations

import math

from numba import njit

from .arrays import (
    ACTOR,
    ALLOCATE,
    BAD_TD,
    CRITIC,
    EVENTS_FULL,
    GOING,
    NEED_ROOM,
    NS_N,
    TF_DELTA,
    TF_VALUE,
    TI_AUX,
    UNIT_CAP,
)
from .features import clear_features, features, grid_build, output, outputs
from .units import (
    activity_begin,
    activity_end,
    allocate,
    allocation_due,
    eliminate,
    join_active,
    needs_room,
    record_event,
    visit_all_rows,
)


@njit(cache=True, inline="always")
def _critic_row(e, w, b, i, gl, ad):
    e[i] = e[i] * gl + b[i]  # e_i <- gamma lambda e_i + b_i(s(t))                  Eq. (6)
    w[i, 0] += ad * e[i]  # v_i += alpha delta e_i                                  Eq. (5)


@njit(cache=True, inline="always")
def _actor_trace_row(z, w, b, n_row, i, gl, bd):
    bi = b[i]
    for j in range(n_row.shape[0]):
        z[i, j] = z[i, j] * gl + bi * n_row[j]  # z_ij <- gamma lambda_a z_ij + n_j b_i(s(t))
        w[i, j] += bd * z[i, j]  # omega_ij += beta delta z_ij


@njit(cache=True, inline="always")
def act_step(ag, actor, actor_c, actor_ix, fa, s, n_row, u):
    """u_j = u_j^max g(sum_i omega_ij b_i(s) + n_j), g(x) = tanh(x / 2), with the actor's
    features of s written to fa.                                                      Eq. (1)"""
    features(actor, actor_c, actor_ix, fa, s)
    outputs(actor.w, fa, u)  # u_j <- sum_i omega_ij b_i(s)
    for j in range(u.shape[0]):
        u[j] = math.tanh((u[j] + n_row[j]) * 0.5) * ag.u_max[j]


@njit(cache=True)
def learn_step(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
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
    if actor_c.eliminate or ag.actor_trace:
        join_active(actor_ix, fa)  # (for eps_i, Eq. 12, and z_ij: rows with a trace are visited)
    if ag.actor_trace:
        # Eq. (4) with an actor trace (Sutton & Barto 2018, Sec. 13.5), on every row whose z_ij
        # or b_i is nonzero (the active rows, or all of them)
        gl_a = ag.gamma * ag.actor_lam
        z, w_a, b_a, act_a = actor.z, actor.w, fa.b, actor_ix.act
        if visit_all_rows(actor, actor_c, actor_ix):
            for i in range(actor.state[NS_N]):
                _actor_trace_row(z, w_a, b_a, n_row, i, gl_a, bd)
        else:
            for j in range(actor_ix.meta[0]):
                _actor_trace_row(z, w_a, b_a, n_row, act_a[j], gl_a, bd)
    else:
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
    # ---- AE-GSBFN: traces and elimination (Eqs. 12-13). Eliminating resets eta to
    # 0 <= T_add, so that network cannot also allocate in this step.
    rem_a = eliminate(actor, actor_c, actor_ix, fa, s, t, ACTOR, ev_i, ev_f, ev_n)
    rem_c = eliminate(critic, critic_c, critic_ix, fc, s, t, CRITIC, ev_i, ev_f, ev_n)
    # ---- allocation (Eqs. 10-11): h = delta n_j at the actor (largest |h|), delta at
    # the critic; a_max of s(t) from before any removal
    n_abs = 0.0
    for j in range(k):
        n_abs = max(n_abs, abs(n_row[j]))
    h_actor = abs(delta) * n_abs
    add_a = allocation_due(actor, actor_c, h_actor, fa)
    add_c = allocation_due(critic, critic_c, abs(delta), fc)
    if add_a:
        row = allocate(actor, actor_c, actor_ix, s)
        if row < 0:
            trial_i[TI_AUX] = ACTOR
            return UNIT_CAP
        record_event(ev_i, ev_f, ev_n, t, ACTOR, ALLOCATE, actor.ids[row], s, h_actor, fa.scal[0])
    if add_c:
        row = allocate(critic, critic_c, critic_ix, s)
        if row < 0:
            trial_i[TI_AUX] = CRITIC
            return UNIT_CAP
        record_event(ev_i, ev_f, ev_n, t, CRITIC, ALLOCATE, critic.ids[row], s, abs(delta), fc.scal[0])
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
    act_step(ag, actor, actor_c, actor_ix, fa, s, n_row, u)


@njit(cache=True, _nrt=False)
def learner_learn(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
                  terminated, n_row, t, trial_f, trial_i, counts, ev_i, ev_f, ev_n):
    """agent.learn for step t (see learn_step). Returns GOING (fcn then holds the critic's features
    of s_next and fc is zeroed: the caller swaps them), NEED_ROOM or EVENTS_FULL (nothing done:
    grow, learner_begin again, call again), UNIT_CAP or BAD_TD."""
    if needs_room(actor, actor_c, actor_ix, s) or needs_room(critic, critic_c, critic_ix, s):
        return NEED_ROOM
    if ev_n[0] + actor.state[NS_N] + critic.state[NS_N] + 2 > ev_i.shape[0]:
        return EVENTS_FULL
    status = learn_step(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next, r,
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
