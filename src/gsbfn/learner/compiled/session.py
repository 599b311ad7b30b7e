"""The compiled learner's Python side: the kernels' view of a reference BasisNetwork (its arrays, grid
and feature buffers, grown when the network grows), the events decoded into the trainer's
tuples, and CompiledActorCritic, an ActorCritic's per-step methods on the kernels."""

from __future__ import annotations

import math
import weakref

import numpy as np

from ..network import BasisNetwork, UnitCapError
from .arrays import (
    ACTOR,
    ALL_ROWS_AT,
    ALLOCATE,
    BAD_TD,
    CELLS_PER_RADIUS,
    CUTOFF_LOG,
    EVENTS_FULL,
    FULL_CUTOFF_LOG,
    GOING,
    NEAR_RADIUS,
    NEED_ROOM,
    TF_DELTA,
    TF_VALUE,
    TI_AUX,
    UNIT_CAP,
    AgentConst,
    FeatBuf,
    NetArrays,
    NetConst,
    NetIndex,
)
from .features import grid_build
from .updates import learner_act, learner_begin, learner_end, learner_learn


def net_const(net: BasisNetwork, cut: float) -> NetConst:
    p = net.params
    return NetConst(np.ascontiguousarray(net.m, dtype=np.float64), float(p.delta_max), float(p.a_min),
                    float(p.kappa), float(p.eps_max), int(p.t_add), int(p.t_erase), int(p.max_units),
                    bool(p.eliminate), p.elimination_rule == "all", p.allocation_test == "b", float(cut),
                    ALL_ROWS_AT)


def feat_buf(cap: int) -> FeatBuf:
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
    """The kernels' view of one reference BasisNetwork and its buffers (resized when the network grew)."""

    def __init__(self, net: BasisNetwork, arena, use_grid: bool, cut: float | None = None):
        self.net = net
        use_grid = use_grid and net.dim == 2
        if cut is None:
            cut = CUTOFF_LOG if use_grid else FULL_CUTOFF_LOG
        self.const = net_const(net, cut)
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
        now = (net.c, net.w, net.e, net.eps, net.tau, net.ids, net.z)
        if len(now) != len(self._views_of) or any(a is not b for a, b in zip(now, self._views_of)) \
                or self._index.cell_rows is not self.cell_rows:
            cap = len(net.c)
            if not self._views_of or len(self._views_of[0]) != cap:
                self._bufs = (feat_buf(cap), feat_buf(cap))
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


class DirectCall:
    """Calls one compiled overload of a numba function directly after the first call.

    Resolving the types of a kernel's ~70 arrays (maze_trial's) costs the dispatcher ~15 us per call; a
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


def trial_buffers(obj, agent, actor: NetSide, critic: NetSide):
    """What a compiled trial or step needs besides the networks: the agent's constants, the
    per-trial state arrays and the event buffers (grown on demand), set on obj."""
    ap = agent.p
    obj.agent_c = AgentConst(float(ap.gamma), float(ap.beta), float(ap.alpha), float(ap.lam),
                             np.ascontiguousarray(agent.u_max, dtype=np.float64), bool(ap.terminal_value_zero),
                             bool(ap.actor_trace), float(ap.actor_lam))
    obj.actor, obj.critic = actor, critic
    obj.dim = agent.actor.dim
    obj.trial_f = np.zeros(6)
    obj.trial_i = np.zeros(4, dtype=np.int64)
    obj.counts = np.zeros(4, dtype=np.int64)
    obj.ev_i = np.zeros((0, 4), dtype=np.int64)
    obj.ev_f = np.zeros((0, obj.dim + 2))
    obj.ev_n = np.zeros(1, dtype=np.int64)


class CompiledActorCritic:
    """An ActorCritic's per-trial and per-step methods (begin_trial, act, learn, end_trial) on
    the compiled kernels, working on the reference object's own arrays; what run/trial.py's run_trial
    drives for a task whose environment is not compiled (the humanoid). Without a grid (the
    state is not 2-D), every unit is scanned; with backend "numba" a unit enters the sums only
    where a_i >= e^-CUTOFF_LOG max_k a_k (as in the maze), with "numba-full" wherever a_i / max_k a_k
    does not underflow. The network's n, next_id and eta are synchronised at end_trial (and
    before any growth or error)."""

    def __init__(self, agent, backend: str = "numba"):
        self.agent, self.backend = agent, backend
        self.p, self.k = agent.p, agent.k
        cut = CUTOFF_LOG if backend == "numba" else FULL_CUTOFF_LOG
        trial_buffers(self, agent, NetSide(agent.actor, None, False, cut), NetSide(agent.critic, None, False, cut))
        self.u = np.zeros(self.k)
        self.n_row = np.zeros(self.k)
        self._begin = DirectCall(learner_begin)
        self._act = DirectCall(learner_act)
        self._learn = DirectCall(learner_learn)
        self._end = DirectCall(learner_end)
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
