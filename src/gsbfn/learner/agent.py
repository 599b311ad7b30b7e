"""Actor-critic with Gaussian softmax basis networks (Sec. 2 of the paper, Eqs. 1-7).

The actor and the critic each own a basis network (network.py: BasisNetwork) and allocate (and,
for AE-GSBFN, eliminate) units on their own. The agent sees plain state vectors and rewards; it
knows nothing of the task.
One control step is `act(s, noise)` followed by `learn(s, r, s_next, terminated)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .network import BasisNetwork, Features, NetworkParams


@dataclass(frozen=True)
class AgentParams:
    """Learning parameters of Sec. 2 and the readings of the paper this project chose."""

    gamma: float
    """Discount factor of Eq. (2)."""
    beta: float
    """Actor learning rate of Eq. (4)."""
    alpha: float
    """Critic learning rate of Eq. (5)."""
    lam: float
    """Trace-decay parameter lambda of Eq. (6)."""
    u_max: tuple[float, ...]
    """Maximal control value u_j^max of Eq. (1), one per action dimension."""
    terminal_value_zero: bool = True
    """V(s(t+dt)) = 0 when the task says the trial terminated (goal reached / fallen)."""
    reset_activation_trace: bool = True
    """eps_i (Eq. 12) restarts at 0 with each trial, like the eligibility trace."""
    actor_trace: bool = False
    """Beyond the paper: the actor's update of Eq. (4) through an eligibility trace z_ij
    (Sutton & Barto 2018, Sec. 13.5); False: Eq. (4) as printed."""
    actor_lam: float = 0.0
    """lambda_a, the actor trace's decay per control step (actor_trace only; 0 is Eq. 4 as printed)."""


def g(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Squashing function of Eq. (1): g(x) = 2 / (1 + e^-x) - 1, computed as tanh(x / 2)."""
    out = np.multiply(x, 0.5, out=out)
    return np.tanh(out, out=out)


class ActorCritic:
    """The actor-critic of Fig. 1 with one basis network each (Fig. 2)."""

    def __init__(self, dim: int, params: AgentParams, actor_net: NetworkParams, critic_net: NetworkParams):
        self.p = params
        self.k = len(params.u_max)
        self.u_max = np.asarray(params.u_max, dtype=np.float64)
        self.actor = BasisNetwork(dim, self.k, actor_net, name="actor", output_trace=params.actor_trace)
        self.critic = BasisNetwork(dim, 1, critic_net, name="critic")
        # Reusable buffers: features of s(t) for both networks, of s(t+dt) for the critic.
        self.f_actor = Features(actor_net.initial_capacity)
        self.f_critic = Features(critic_net.initial_capacity)
        self.f_critic_next = Features(critic_net.initial_capacity)
        self.noise = np.zeros(self.k)  # n_j(t) of the last act()
        self.x = np.zeros(self.k)
        self.u = np.zeros(self.k)
        self._upd = np.zeros((actor_net.initial_capacity, self.k))
        self.last_delta = 0.0
        self.last_value = 0.0

    # ------------------------------------------------------------------ per trial
    def begin_trial(self, s0: np.ndarray):
        """A new trial starts at s0: traces restart, the critic's features of s0 are computed."""
        self.actor.reset_trial_traces(self.p.reset_activation_trace)
        self.critic.reset_trial_traces(self.p.reset_activation_trace)
        self.critic.features(s0, self.f_critic)

    def end_trial(self):
        """A trial is over (nothing to do here: the reference keeps every count current)."""

    # ------------------------------------------------------------------ per step
    def act(self, s: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """u_j(t) = u_j^max g(sum_i omega_ij b_i(s(t)) + n_j(t)); returns a reused array."""
        self.actor.features(s, self.f_actor)
        self.noise[:] = noise
        np.add(self.actor.output(self.f_actor), self.noise, out=self.x)
        g(self.x, out=self.u)
        self.u *= self.u_max  # Eq. (1)
        return self.u

    def learn(self, s: np.ndarray, r: float, s_next: np.ndarray, terminated: bool) -> list | tuple:
        """TD error, Eqs. (2)-(6), then elimination (Eqs. 12-13) and allocation (Eqs. 10-11).

        Returns the network events of this step: (network, "allocate"|"eliminate", unit id,
        centre, detail) tuples; an empty tuple on the (common) step without any.
        """
        p = self.p
        actor, critic = self.actor, self.critic
        fa, fc = self.f_actor, self.f_critic

        v_t = float(critic.output(fc)[0]) if fc.n else 0.0  # V(s(t)), Eq. (3)
        if terminated and p.terminal_value_zero:
            v_next = 0.0
        else:
            critic.features(s_next, self.f_critic_next)
            v_next = float(critic.output(self.f_critic_next)[0]) if critic.n else 0.0  # Eq. (3)
        delta = r + p.gamma * v_next - v_t  # Eq. (2)
        self.last_delta = delta
        self.last_value = v_t

        na = actor.n
        if na:
            if len(self._upd) < na:
                self._upd = np.zeros((len(actor.c), self.k))
            upd = self._upd[:na]
            np.multiply(fa.b[:, None], self.noise, out=upd)  # n_j(t) b_i(s(t))
            if p.actor_trace:
                # Eq. (4) with an actor trace (Sutton & Barto 2018, Sec. 13.5)
                z = actor.z[:na]
                z *= p.gamma * p.actor_lam
                z += upd  # z_ij <- gamma lambda_a z_ij + n_j b_i(s(t))
                np.multiply(z, p.beta * delta, out=upd)
                actor.w[:na] += upd  # omega_ij += beta delta z_ij
            else:
                upd *= p.beta * delta
                actor.w[:na] += upd  # omega_ij += beta delta n_j b_i    # Eq. (4)
        nc = critic.n
        if nc:
            e = critic.e[:nc]
            e *= p.gamma * p.lam
            e += fc.b  # e_i <- gamma lambda e_i + b_i(s(t))          # Eq. (6)
            critic.w[:nc, 0] += (p.alpha * delta) * e  # v_i += alpha delta e_i  # Eq. (5)

        # AE-GSBFN: activation traces, ages, eta; elimination (Eqs. 12-13). An elimination resets
        # eta to 0 < T_add, so the allocation test below (which reads a_max from before the
        # removal) cannot fire in the same step.
        events: list | tuple = ()
        removed_a = actor.update_traces_and_eliminate(fa)
        removed_c = critic.update_traces_and_eliminate(fc)
        # Allocation (Eq. 10 / Definition 3.1): h = delta n_j at the actor (largest |h| over j),
        # h = delta at the critic; a new unit sits at c = s(t) with zero weights.
        h_actor = abs(delta) * float(np.max(np.abs(self.noise)))
        add_a = actor.allocation_due(h_actor, fa)
        add_c = critic.allocation_due(abs(delta), fc)
        if removed_a or removed_c or add_a or add_c:
            events = []
            for net, removed in ((actor, removed_a), (critic, removed_c)):
                for uid, centre in removed:
                    events.append((net.name, "eliminate", uid, centre, "eps>eps_max and tau>T_erase"))
            if add_a:
                uid = actor.allocate(s)
                events.append(("actor", "allocate", uid, s.copy(), f"|h|={h_actor:.3g}, max a={fa.a_max:.3g}"))
            if add_c:
                uid = critic.allocate(s)
                events.append(("critic", "allocate", uid, s.copy(), f"|h|={abs(delta):.3g}, max a={fc.a_max:.3g}"))
            if removed_c or add_c:  # the critic's units changed: features of s(t+dt) again
                critic.features(s_next, self.f_critic_next)
        # s(t+dt) becomes s(t): swap the critic's feature buffers (no copy). After a terminal
        # step the buffer is stale, and begin_trial computes the next start's features.
        self.f_critic, self.f_critic_next = self.f_critic_next, self.f_critic
        return events

    # ------------------------------------------------------------------ state
    def load_state_dict(self, d: dict[str, np.ndarray]):
        for net in (self.actor, self.critic):
            prefix = f"{net.name}_"
            net.load_state_dict({k[len(prefix):]: v for k, v in d.items() if k.startswith(prefix)})

    def state_dict(self) -> dict[str, np.ndarray]:
        out = {}
        for net in (self.actor, self.critic):
            for key, val in net.state_dict().items():
                out[f"{net.name}_{key}"] = val
        return out
