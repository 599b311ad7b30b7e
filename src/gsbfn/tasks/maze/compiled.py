"""The maze's compiled trial: ContinuousMaze's walls and step (bit-identical to env.py: hypot is
correctly rounded like Python's math.hypot) fused with the compiled learner, so that a whole
trial (Eqs. 1-14) runs in one compiled call, and the session that keeps its buffers between
trials. run/trial.py chooses it for the maze when the task's backend is compiled."""

from __future__ import annotations

import math
import weakref
from typing import NamedTuple

import numpy as np
from numba import njit

from ...core.errors import NumericalFault
from ...core.results import TrialResult
from ...learner.compiled.arrays import (
    ACTOR,
    BAD_STATE,
    BAD_TD,
    DONE,
    EVENTS_FULL,
    GOING,
    NEED_ROOM,
    NS_N,
    STEP_LIMIT,
    TF_DELTA,
    TF_DIST,
    TF_RET,
    TF_VALUE,
    TF_X,
    TF_Y,
    TI_AUX,
    TI_DONE,
    TI_SUCCESS,
    TI_T,
    UNIT_CAP,
)
from ...learner.compiled.elementary import hypot
from ...learner.compiled.features import clear_features, features, grid_build
from ...learner.compiled.session import DirectCall, NetSide, decode_events, trial_buffers
from ...learner.compiled.units import activity_begin, activity_end, needs_room
from ...learner.compiled.updates import act_step, learn_step
from .env import CLEARANCE, END_TOLERANCE, ContinuousMaze, all_walls

COMPILED_BACKENDS = ("numba", "numba-full")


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
        act_step(ag, actor, actor_c, actor_ix, fa, s, noise[t], u)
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
            status = learn_step(ag, actor, actor_c, actor_ix, fa, critic, critic_c, critic_ix, fc, fcn, s, s_next,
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
        trial_buffers(self, agent, NetSide(agent.actor, p.arena, use_grid), NetSide(agent.critic, p.arena, use_grid))
        self.path = np.zeros((p.max_steps + 1, 2))
        self.rewards = np.zeros(p.max_steps)
        self.zero_noise = np.zeros((p.max_steps, agent.k))
        self.work = np.zeros(6)  # s, s_next, u
        self._kernel = DirectCall(maze_trial)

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


_SESSIONS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def maze_session(env, agent, backend: str = "numba") -> MazeSession:
    """The agent's session for this env and backend (made on first use, then reused)."""
    ses = _SESSIONS.get(agent)
    if ses is None or ses.env is not env or ses.backend != backend:
        ses = _SESSIONS[agent] = MazeSession(env, agent, backend)
    return ses


def fast_path_applies(task, agent) -> bool:
    """The compiled trial covers the 2-D maze with a 2-D action (anything else: the reference)."""
    return (getattr(task, "name", None) == "maze" and isinstance(task.env, ContinuousMaze)
            and agent.k == 2 and agent.actor.dim == 2)


def run_maze_trial(task, agent, noise: np.ndarray | None, learn: bool, trial: int = 0, backend: str = "numba"):
    """run/trial.py's `run_trial` for the maze computed by the compiled kernels: same arguments,
    same TrialResult (with the same events), the same NumericalFault messages."""
    if backend not in COMPILED_BACKENDS:
        raise ValueError(f"backend={backend!r}; the compiled maze trial runs on {', '.join(COMPILED_BACKENDS)}")
    if not fast_path_applies(task, agent):
        raise ValueError("the compiled maze trial needs the 2-D maze and a 2-D action")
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
