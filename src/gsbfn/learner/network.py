"""Gaussian softmax basis function network with adaptive allocation (A-GSBFN, Sec. 3.1)
and allocation/elimination (AE-GSBFN, Sec. 3.2).

One network holds N units; unit i has a centre c_i, an output weight row w_i (one entry per
output: the actor's omega_ij of Eq. (1), or the critic's v_i of Eq. (3)), a critic eligibility
trace e_i (Eq. 6), an activation trace eps_i (Eq. 12) and an age tau_i; a network made with
`output_trace` (the actor with agent.actor_trace, beyond the paper) also has a trace z_i of one
entry per output beside its weights, which is allocated, eliminated and grown with them (without
it, z has no columns, so that nothing is done for it). All per-unit arrays live
in preallocated blocks of `capacity` rows; rows 0..N-1 are the live units. Growing the network
past its capacity enlarges every block by `growth_block` rows at once, so a step never allocates.
Eliminating unit i moves the last live unit into row i (order is not meaningful, and stays
deterministic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import UnitCapError

ELIMINATION_RULES = ("most_active", "all")
ALLOCATION_TESTS = ("a", "b")


@dataclass(frozen=True)
class NetworkParams:
    """Parameters of one basis network (Sec. 3), with times already in control steps."""

    shape: tuple[float, ...]
    """Diagonal of the shape matrix M of Eq. (9), one entry per state dimension."""
    delta_max: float
    """Allocation threshold on |h(t)|, Eqs. (10)-(11)."""
    a_min: float
    """Allocation threshold on max_i a_i(s), Eqs. (10)-(11)."""
    eliminate: bool
    """True for AE-GSBFN (Sec. 3.2: Eqs. 11-13 apply), False for A-GSBFN (Eq. 10 only)."""
    t_add: int
    """T_add of Eq. (11), in control steps."""
    kappa: float
    """Discount of the activation trace, Eq. (12)."""
    eps_max: float
    """Elimination threshold on eps_i, Eq. (13)."""
    t_erase: int
    """T_erase of Eq. (13), in control steps."""
    elimination_rule: str = "most_active"
    """'most_active': of the units meeting Eq. (13) remove the one most active at s(t) (the
    abstract's "eliminates a basis function which affects the state most"); 'all': remove every
    unit meeting Eq. (13) (Definition 3.2 read literally)."""
    allocation_test: str = "a"
    """What max_i ... < a_min of Eqs. (10)-(11) is taken over: 'a', the radial activations
    a_i(s) (Eq. 9), as printed; 'b', the normalized b_i(s) (Eq. 8). max_i b_i >= 1/N, and a
    lone unit has b = 1 everywhere, so under 'b' a network with a_min < 1 stops at one unit."""
    eta_start_open: bool = True
    """True: eta starts above T_add, so the empty network can allocate at once; False: eta starts
    at 0 like after an elimination."""
    initial_capacity: int = 256
    """Rows preallocated for units."""
    growth_block: int = 256
    """Rows added when the capacity is exhausted."""
    max_units: int = 100_000
    """A network that would grow past this raises UnitCapError."""

    def __post_init__(self):
        if self.elimination_rule not in ELIMINATION_RULES:
            raise ValueError(
                f"elimination_rule={self.elimination_rule!r}; allowed: {', '.join(ELIMINATION_RULES)}"
            )
        if self.allocation_test not in ALLOCATION_TESTS:
            raise ValueError(
                f"allocation_test={self.allocation_test!r}; allowed: {', '.join(ALLOCATION_TESTS)}"
            )


class Features:
    """Reusable buffers for the features of one state: a_i(s) (Eq. 9), b_i(s) (Eq. 8), max_i a_i
    and max_i b_i."""

    def __init__(self, capacity: int = 256):
        self.a_full = np.zeros(capacity)
        self.b_full = np.zeros(capacity)
        self.q = np.zeros(capacity)
        self.n = 0
        self.a_max = 0.0
        self.b_max = 0.0

    def reserve(self, capacity: int):
        if len(self.a_full) < capacity:  # only when the network grew a block
            self.a_full = np.zeros(capacity)
            self.b_full = np.zeros(capacity)
            self.q = np.zeros(capacity)

    @property
    def a(self) -> np.ndarray:
        return self.a_full[: self.n]

    @property
    def b(self) -> np.ndarray:
        return self.b_full[: self.n]


class BasisNetwork:
    """A normalized Gaussian basis network over a `dim`-dimensional state with `n_out` outputs.

    `features(s, f)` fills a Features buffer with a_i(s) (Eq. 9) and b_i(s) (Eq. 8). The learner
    reads the weights `w` and applies its own updates (Eqs. 4-6); allocation is `allocation_due`
    + `allocate`, elimination `update_traces_and_eliminate`. Features computed before a unit was
    added or removed are stale: compute them again.
    """

    def __init__(self, dim: int, n_out: int, params: NetworkParams, name: str = "net", output_trace: bool = False):
        if len(params.shape) != dim:
            raise ValueError(f"{name}: shape matrix has {len(params.shape)} entries, state has {dim}")
        self.name = name
        self.dim = dim
        self.n_out = n_out
        self.params = params
        self.m = np.asarray(params.shape, dtype=np.float64)
        self.n = 0
        cap = params.initial_capacity
        self.c = np.zeros((cap, dim))  # centres c_i
        self.w = np.zeros((cap, n_out))  # output weights (omega_ij or v_i)
        self.e = np.zeros(cap)  # eligibility trace e_i, Eq. (6) (critic)
        self.z = np.zeros((cap, n_out if output_trace else 0))  # trace z_ij of the weights (actor_trace)
        self.eps = np.zeros(cap)  # activation trace eps_i, Eq. (12)
        self.tau = np.zeros(cap, dtype=np.int64)  # existing time tau_i, in steps
        self.ids = np.zeros(cap, dtype=np.int64)  # stable identity of each unit, for the record
        self.next_id = 0
        # eta: control time since the last elimination (Sec. 3.2); "open" starts it past T_add.
        self.eta = params.t_add + 1 if params.eta_start_open else 0
        self._d = np.zeros((cap, dim))  # scratch for M (s - c_i)

    # ---------------------------------------------------------------- evaluation
    def features(self, s: np.ndarray, out: "Features") -> "Features":
        """Activations a_i(s) (Eq. 9) and normalized b_i(s) (Eq. 8) of the live units, into `out`."""
        n = self.n
        out.reserve(len(self.c))
        out.n = n
        if n == 0:
            out.a_max = out.b_max = 0.0
            return out
        d = self._d[:n]
        np.subtract(s, self.c[:n], out=d)
        np.multiply(d, self.m, out=d)  # M (s - c_i), M diagonal
        q = out.q[:n]
        np.einsum("ij,ij->i", d, d, out=q)
        q *= -0.5  # log a_i = -1/2 ||M (s - c_i)||^2              # Eq. (9)
        q_max = q.max()
        b = out.b_full[:n]
        np.subtract(q, q_max, out=b)
        np.exp(b, out=b)  # a_i / max_k a_k: stable even when every a_i underflows
        out.a_max = float(np.exp(q_max))
        np.multiply(b, out.a_max, out=out.a_full[:n])  # a_i(s)   # Eq. (9)
        total = b.sum()
        b /= total  # b_i = a_i / sum_k a_k                           # Eq. (8)
        out.b_max = 1.0 / total  # the largest b_i: a_i / max_k a_k is 1 there
        return out

    def output(self, f: "Features") -> np.ndarray:
        """sum_i w_i b_i(s) for features f of the current units (zeros for N = 0)."""
        return f.b @ self.w[: f.n]

    # ---------------------------------------------------------------- allocation
    def allocation_due(self, h_abs: float, f: "Features") -> bool:
        """Eq. (10) for A-GSBFN, Eq. (11) for AE-GSBFN, at the state whose features are f."""
        p = self.params
        act = f.a_max if p.allocation_test == "a" else f.b_max
        due = h_abs > p.delta_max and act < p.a_min  # Eq. (10)
        if p.eliminate:
            due = due and self.eta > p.t_add  # Eq. (11)
        return due

    def allocate(self, s: np.ndarray) -> int:
        """Add a unit at c = s with zero weights and fresh traces (Sec. 3.1); returns its id."""
        if self.n >= self.params.max_units:
            raise UnitCapError(f"{self.name}: more than max_units={self.params.max_units} units")
        if self.n == len(self.c):
            self._grow()
        i = self.n
        self.c[i] = s  # c_i = s                                   # Eq. (10)
        self.w[i] = 0.0  # omega_i = 0
        self.e[i] = 0.0
        self.z[i] = 0.0
        self.eps[i] = 0.0
        self.tau[i] = 0
        self.ids[i] = self.next_id
        self.next_id += 1
        self.n += 1
        return int(self.ids[i])

    def reserve(self, rows: int):
        """Grow by whole blocks until at least `rows` rows exist (for the compiled backend in
        learner/compiled/, which fills these arrays itself and grows them between its calls)."""
        while len(self.c) < rows:
            self._grow()

    def _grow(self):
        extra = self.params.growth_block
        for attr in ("c", "w", "z", "e", "eps", "tau", "ids", "_d"):
            old = getattr(self, attr)
            new = np.zeros((len(old) + extra,) + old.shape[1:], dtype=old.dtype)
            new[: len(old)] = old
            setattr(self, attr, new)

    # ---------------------------------------------------------------- elimination
    def update_traces_and_eliminate(self, f: "Features") -> list[tuple[int, np.ndarray]]:
        """AE-GSBFN bookkeeping for one control step at s(t), whose features are f.

        Updates eps_i (Eq. 12), tau_i and eta, then removes the units meeting Eq. (13) by the
        configured rule. Returns [(unit id, centre)] of the removed units. A-GSBFN: no-op.
        """
        p = self.params
        if not p.eliminate:
            return []
        n = self.n
        eps = self.eps[:n]
        eps *= p.kappa
        eps += f.a  # eps_i <- kappa eps_i + a_i(s(t))         # Eq. (12)
        self.tau[:n] += 1  # tau_i: existing time, one control step
        self.eta += 1  # eta: control time since the last elimination
        hit = (eps > p.eps_max) & (self.tau[:n] > p.t_erase)  # Eq. (13)
        if not hit.any():
            return []
        if p.elimination_rule == "most_active":
            victims = [int(np.argmax(np.where(hit, f.a, -1.0)))]
        else:
            victims = [int(i) for i in np.flatnonzero(hit)]
        removed = []
        for i in sorted(victims, reverse=True):  # highest row first keeps lower rows valid
            removed.append((int(self.ids[i]), self.c[i].copy()))
            self._remove(i)
        self.eta = 0  # "eta is initialized at 0, when a basis function is eliminated"
        return removed

    def _remove(self, i: int):
        last = self.n - 1
        for arr in (self.c, self.w, self.z, self.e, self.eps, self.tau, self.ids):
            arr[i] = arr[last]
        self.n = last

    # ---------------------------------------------------------------- state
    def reset_trial_traces(self, reset_activation_trace: bool):
        """At a trial start: e_i = 0 and z_ij = 0 always (a new episode); eps_i = 0 if configured."""
        self.e[: self.n] = 0.0
        self.z[: self.n] = 0.0
        if reset_activation_trace:
            self.eps[: self.n] = 0.0

    def centres(self) -> np.ndarray:
        return self.c[: self.n]

    def weights(self) -> np.ndarray:
        return self.w[: self.n]

    def load_state_dict(self, d: dict[str, np.ndarray]):
        """Restore what state_dict() saved (the capacity may differ; the values do not)."""
        n = len(d["centres"])
        while len(self.c) < n:
            self._grow()
        self.n = n
        self.c[:n] = d["centres"]
        self.w[:n] = d["weights"]
        self.e[:n] = d["eligibility"]
        if self.z.shape[1]:
            self.z[:n] = d["output_trace"]
        self.eps[:n] = d["activation_trace"]
        self.tau[:n] = d["age"]
        self.ids[:n] = d["ids"]
        self.next_id = int(d["next_id"])
        self.eta = int(d["eta"])

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild this network exactly (live rows only)."""
        n = self.n
        out = {
            "centres": self.c[:n].copy(),
            "weights": self.w[:n].copy(),
            "eligibility": self.e[:n].copy(),
            "activation_trace": self.eps[:n].copy(),
            "age": self.tau[:n].copy(),
            "ids": self.ids[:n].copy(),
            "next_id": np.int64(self.next_id),
            "eta": np.int64(self.eta),
        }
        if self.z.shape[1]:  # (only with the trace: the files of a run without it stay as they were)
            out["output_trace"] = self.z[:n].copy()
        return out
