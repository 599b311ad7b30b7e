"""One trial: a task's environment and an agent, step after step (Eqs. 1-14 through agent.act and
agent.learn), the reference loop and its compiled twins; and what builds them from a run spec."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.errors import NumericalFault, UnitCapError
from ..core.results import TrialResult
from ..learner.agent import ActorCritic
from ..learner.compiled.arrays import BACKENDS
from ..tasks.maze import ContinuousMaze
from .spec import NoiseSpec, RunSpec

COMMON_COLUMNS = (
    "trial", "steps", "return", "success", "n_actor", "n_critic",
    "alloc_actor", "alloc_critic", "elim_actor", "elim_critic",
)
# Per-task columns of trials.csv, taken from the last step's info (see task_columns()).
TASK_COLUMNS = {
    "maze": ("final_distance",),
    "humanoid": ("final_height", "max_height", "final_pitch", "fell", "stage"),
    "gym": ("terminated",),  # 1: the env's terminal state; 0: truncated (its time limit, or the budget)
}


def trial_columns(task: str) -> tuple[str, ...]:
    return COMMON_COLUMNS + TASK_COLUMNS[task]


@dataclass
class Task:
    """A task's environment and what the trainer needs to know about it."""

    name: str
    env: object
    u_max: tuple[float, ...]
    dt: float
    rise_height: float | None = None  # the humanoid's Fig. 10 stage ii height [m]
    reward_gain: float = 1.0  # the learner sees r(t) x reward_gain (the trial's return keeps r(t))

    def pose(self, obs: np.ndarray, out: np.ndarray) -> None:
        """What a recording shows of the agent, into out: the maze position, or the robot's pose."""
        if self.name == "humanoid":
            self.env.pose(out=out)
        else:
            out[:] = obs

    def pose_size(self, obs: np.ndarray) -> int:
        return len(self.env.pose()) if self.name == "humanoid" else len(obs)

    def check(self, obs: np.ndarray, pose: np.ndarray, trial: int, step: int):
        """Stop when the simulated state stops making sense (NaN, or a robot thrown away).
        (A finite sum is the cheap test of a finite state; only a suspect one is looked at.)"""
        if not math.isfinite(obs.sum()) and not np.isfinite(obs).all():
            raise NumericalFault(f"trial {trial}, step {step}: the {self.name} returned a non-finite state {obs}")
        if self.name == "humanoid" and not max(abs(pose[3]), abs(pose[7]), abs(pose[11])) < 5.0:
            raise NumericalFault(f"trial {trial}, step {step}: the simulation diverged (the trunk is at "
                                 f"{pose[[3, 7, 11]]} m)")

    def columns(self, res: TrialResult) -> dict:
        """The task's own trials.csv columns for a finished trial."""
        info = res.info
        if self.name == "maze":
            return {"final_distance": float(info.get("distance", np.nan))}
        if self.name == "gym":
            return {"terminated": int(res.terminated)}
        from ..tasks.humanoid.env import trial_stage

        fell = bool(info.get("fell", False))
        return {"final_height": float(info["y"]), "max_height": float(res.max_y), "final_pitch": float(info["pitch"]),
                "fell": int(fell),
                "stage": trial_stage(fell, float(info["pitch"]), float(res.max_y), res.success, self.rise_height)}


def task_env(task: str, params):
    """A task's environment from its parameters (spec.env)."""
    if task == "maze":
        return ContinuousMaze(params)
    if task == "gym":
        from ..tasks.external import make_box_env

        return make_box_env(params.env_id)
    from ..tasks.humanoid.env import HumanoidStandUpEnv

    # The learner never reads the sole pressures or the gyro: leave them out of info.
    return HumanoidStandUpEnv(dataclasses.replace(params, info_sensors=False))


def make_task(spec: RunSpec, env=None) -> Task:
    """The run's environment and what the trial loop needs to know about it (env: one made by
    the caller, as the Python API's user may give one; else the spec's own)."""
    env = task_env(spec.task, spec.env) if env is None else env
    return Task(spec.task, env, spec.u_max, spec.dt, spec.rise_height, spec.reward_gain)


def make_agent(spec: RunSpec, dim: int) -> ActorCritic:
    """The actor-critic of the run's spec for a dim-dimensional state (the same network
    parameters for the actor and the critic)."""
    agent = ActorCritic(dim, spec.agent, spec.network, spec.network)
    if spec.grid is not None:
        # Both networks start with one unit (zero weights, fresh traces) at every grid centre.
        for c in spec.grid.centres():
            agent.actor.allocate(c)
            agent.critic.allocate(c)
    return agent


GRID_PLACED = "grid baseline: placed before training"


def unit_events(agent: ActorCritic, trial: int, step: int, detail: str) -> list[tuple]:
    """Both networks' units as they are, as allocation events at (trial, global step), so that a
    recording shows units it did not see allocated (the grid baseline's, placed before trial 1;
    a loaded model's): (trial, global step, network, kind, unit id, centre, detail)."""
    return [(trial, step, net.name, "allocate", int(net.ids[i]), net.c[i].copy(), detail)
            for net in (agent.actor, agent.critic) for i in range(net.n)]


class NoiseSource:
    """n_j(t) for a whole trial at once, drawn from the run's generator (Eq. 1's noise)."""

    def __init__(self, noise: NoiseSpec, max_steps: int, k: int, rng: np.random.Generator):
        self.model, self.sigma, self.rho = noise.model, noise.sigma, noise.rho
        self.rng = rng
        self.shape = (max_steps, k)

    def trial(self) -> np.ndarray:
        xi = self.rng.standard_normal(self.shape)
        if self.model == "lowpass" and self.rho > 0.0:
            # n(t) = rho n(t-1) + sqrt(1 - rho^2) sigma xi(t), n(0) from the stationary law.
            scale = np.sqrt(1.0 - self.rho**2)
            out = np.empty_like(xi)
            out[0] = xi[0]
            for t in range(1, len(xi)):
                out[t] = self.rho * out[t - 1] + scale * xi[t]
            xi = out
        return xi * self.sigma


@dataclass
class Learning:
    """What one run learns with: its task, its agent, the generator of Eq. (1)'s noise and the
    trial runner of its backend (start_learning makes them, in the order a run's bytes depend on)."""

    spec: RunSpec
    task: Task
    agent: ActorCritic
    rng: np.random.Generator
    noise: NoiseSource
    run_one: Callable

    def trial(self, trial: int, steps_done: int, cut: bool = True) -> tuple[TrialResult, dict]:
        """One learning trial, numbered `trial`, after steps_done env steps of the run: its result
        and its row of trials.csv. cut: the trial stops where the spec's budget of env steps ends
        (else it runs to the env's own end)."""
        agent, tk = self.agent, self.task
        res = self.run_one(tk, agent, self.noise.trial(), learn=True, trial=trial,
                           max_steps=self.spec.step_limit(steps_done) if cut else None)
        check_networks(agent, trial)
        row = {"trial": trial, "steps": res.steps, "return": res.ret, "success": int(res.success),
               "n_actor": agent.actor.n, "n_critic": agent.critic.n, **res.counts, **tk.columns(res)}
        return res, row

    def evaluate(self) -> list[TrialResult]:
        """The noise-free policy's episodes after training: the maze's and the humanoid's one from
        their fixed start; a Gymnasium env's eval_episodes, the k-th reset with eval_seed + k."""
        spec, tk, agent = self.spec, self.task, self.agent
        if spec.eval_seed is None:
            return [self.run_one(tk, agent, None, learn=False)]
        return [self.run_one(tk, agent, None, learn=False, reset_seed=spec.eval_seed + k)
                for k in range(spec.eval_episodes)]


def start_learning(spec: RunSpec, env=None) -> Learning:
    """A run's task (on env, if given), its agent and its generator seeded with the run's seed,
    the env reset with the same seed (a Gymnasium env's start states come from it)."""
    tk = make_task(spec, env)
    agent = make_agent(spec, tk.env.observation_space.shape[0])
    rng = np.random.default_rng(spec.seed)
    tk.env.reset(seed=spec.seed)
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, agent.k, rng)
    return Learning(spec, tk, agent, rng, noise, trial_runner(spec.backend))


COMPILE_NOTICE = ("compiling the learner with numba (once: numba caches it for later runs); this takes "
                  "about 30-60 s before the first trial")


def compile_notice(spec: RunSpec) -> str | None:
    """The line to print before a run's first trial when its compiled kernels are not in numba's
    cache yet (None: the numpy reference, or the kernels are cached)."""
    if spec.backend == "numpy":
        return None
    from ..learner.compiled import COMPILED_SOURCES, kernel_cached

    # The maze's whole trial is one kernel beside the maze; every other task steps the learner's.
    stem, kernel = ("compiled", "maze_trial") if spec.task == "maze" else ("updates", "learner_learn")
    source = next(p for p in COMPILED_SOURCES if p.stem == stem)
    return None if kernel_cached(source, kernel) else COMPILE_NOTICE


def run_trial(task: Task, agent: ActorCritic, noise: np.ndarray | None, learn: bool, trial: int = 0,
              max_steps: int | None = None, reset_seed: int | None = None) -> TrialResult:
    """One trial from the start state. noise=None: the greedy policy (n = 0). max_steps cuts the
    trial shorter than the env's own limit (a budget of env steps); reset_seed reseeds the env's
    start state (evaluation episodes)."""
    env = task.env
    s, _ = env.reset() if reset_seed is None else env.reset(seed=reset_seed)
    max_steps = env.max_episode_steps if max_steps is None else min(max_steps, env.max_episode_steps)
    gain = task.reward_gain
    path = np.empty((max_steps + 1, task.pose_size(s)))
    task.pose(s, path[0])
    rewards = np.empty(max_steps)
    agent.begin_trial(s)
    zero = np.zeros(agent.k)
    counts = {"alloc_actor": 0, "alloc_critic": 0, "elim_actor": 0, "elim_critic": 0}
    events = []
    ret, steps, success, info, max_y, terminated = 0.0, 0, False, {}, -np.inf, False
    for t in range(max_steps):
        u = agent.act(s, zero if noise is None else noise[t])
        s_next, r, terminated, truncated, info = env.step(u)
        ret += r
        rewards[t] = r
        steps = t + 1
        task.pose(s_next, path[steps])
        task.check(s_next, path[steps], trial, t)
        y = info.get("y")
        if y is not None and y > max_y:
            max_y = y
        if learn:
            try:
                step_events = agent.learn(s, r * gain, s_next, terminated)
            except UnitCapError as exc:
                raise NumericalFault(f"trial {trial}, step {t}: {exc}") from None
            if not math.isfinite(agent.last_delta):
                raise NumericalFault(f"trial {trial}, step {t}: the critic's TD error is {agent.last_delta} "
                                     f"(V(s) = {agent.last_value})")
            for ev in step_events:
                counts[("alloc_" if ev[1] == "allocate" else "elim_") + ev[0]] += 1
                events.append((t, *ev))
        s = s_next
        if terminated or truncated:
            success = bool(info.get("success", False))
            break
    agent.end_trial()
    return TrialResult(steps, ret, success, info, float(max_y) if np.isfinite(max_y) else np.nan, counts,
                       path[: steps + 1], rewards[:steps], events, terminated=bool(terminated))


def trial_runner(backend: str):
    """run_trial on this backend (a task's `backend` key): "numpy", the reference run_trial
    itself; "numba" or "numba-full", the maze's whole trial in one compiled loop and any other
    task's learner compiled around its env (the same math; not the same last bits, so runs of
    different backends drift apart)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend == "numpy":
        return run_trial
    return functools.partial(run_trial_compiled, backend=backend)


def run_trial_compiled(task: Task, agent: ActorCritic, noise: np.ndarray | None, learn: bool, trial: int = 0,
                       max_steps: int | None = None, reset_seed: int | None = None,
                       backend: str = "numba") -> TrialResult:
    """run_trial on the compiled kernels: the maze's whole trial in one compiled call, any other
    task's trial by this loop with the agent's compiled twin (CompiledActorCritic)."""
    from ..learner.compiled.session import compiled_agent
    from ..tasks.maze.compiled import fast_path_applies, run_maze_trial

    if fast_path_applies(task, agent):
        assert max_steps is None and reset_seed is None, "the maze's trials are its own length, from S"
        return run_maze_trial(task, agent, noise, learn, trial=trial, backend=backend)
    return run_trial(task, compiled_agent(agent, backend), noise, learn, trial=trial, max_steps=max_steps,
                     reset_seed=reset_seed)


def check_networks(agent: ActorCritic, trial: int):
    """Stop on non-finite weights, naming the network (the TD error is checked every step)."""
    for net in (agent.actor, agent.critic):
        w = net.weights()
        if not np.isfinite(w).all():
            bad = int(np.flatnonzero(~np.isfinite(w).all(axis=1))[0])
            raise NumericalFault(f"trial {trial}: the {net.name}'s weights are not finite "
                                 f"(unit {int(net.ids[bad])} of {net.n})")
