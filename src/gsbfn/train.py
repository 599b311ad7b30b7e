"""One training run: a task, an agent, a recorder; trial after trial, then an evaluation."""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import json
import math
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import config as C
from .agent import ActorCritic
from .network import UnitCapError
from .provenance import git_revision, machine, package_versions
from .files import atomic_write_bytes, atomic_write_json, npz_bytes
from .tasks.maze import ContinuousMaze

COMMON_COLUMNS = (
    "trial", "steps", "return", "success", "n_actor", "n_critic",
    "alloc_actor", "alloc_critic", "elim_actor", "elim_critic",
)
# Per-task columns of trials.csv, taken from the last step's info (see task_columns()).
TASK_COLUMNS = {
    "maze": ("final_distance",),
    "humanoid": ("final_height", "max_height", "final_pitch", "fell", "stage"),
}


def trial_columns(task: str) -> tuple[str, ...]:
    return COMMON_COLUMNS + TASK_COLUMNS[task]


class NumericalFault(RuntimeError):
    """Weights, values or the simulated state stopped being finite."""


@dataclass
class TrialResult:
    steps: int
    ret: float
    success: bool
    info: dict  # the last step's info
    max_y: float  # highest info["y"] of the trial (humanoid breast height); nan if none
    counts: dict = field(default_factory=dict)  # allocations / eliminations per network
    path: np.ndarray | None = None  # the pose after reset and after each step
    rewards: np.ndarray | None = None  # r(t) of each step
    events: list = field(default_factory=list)  # (step in trial, network, kind, unit id, centre, detail)


@dataclass
class Task:
    """A task's environment and what the trainer needs to know about it."""

    name: str
    env: object
    u_max: tuple[float, ...]
    dt: float
    cfg: dict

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
        from .tasks.humanoid.env import trial_stage

        fell = bool(info.get("fell", False))
        return {"final_height": float(info["y"]), "max_height": float(res.max_y), "final_pitch": float(info["pitch"]),
                "fell": int(fell),
                "stage": trial_stage(fell, float(info["pitch"]), float(res.max_y), res.success,
                                     float(self.cfg["env"]["rise_height"]))}


def make_task(task: str, cfg: dict) -> Task:
    """The environment of a task and its action bound per dimension."""
    if task == "maze":
        p = C.maze_params(cfg["maze"])
        return Task(task, ContinuousMaze(p), (p.u_max, p.u_max), p.dt, cfg[task])
    if task == "humanoid":
        from .tasks.humanoid.env import HumanoidStandUpEnv

        # The learner never reads the sole pressures or the gyro: leave them out of info.
        p = dataclasses.replace(C.humanoid_params(cfg["humanoid"]), info_sensors=False)
        return Task(task, HumanoidStandUpEnv(p), (p.u_max,) * 3, p.dt, cfg[task])
    raise C.ConfigError(f"task {task!r}; allowed: {', '.join(C.TASKS)}")


def make_agent(task: str, method: str, cfg: dict, dim: int, u_max, dt: float) -> ActorCritic:
    """The actor-critic with the task's network parameters (the same for both networks)."""
    tc = cfg[task]
    net = C.network_params(tc, method, dt)
    agent = ActorCritic(dim, C.agent_params(tc, u_max), net, net)
    if method == "grid":
        if task not in C.GRID_TASKS:
            from .baseline import humanoid_grid

            raise C.ConfigError(f"method 'grid' is defined for the {', '.join(C.GRID_TASKS)} only: the {task}'s "
                                f"grid would need {humanoid_grid(cfg).count:,} units (baseline.humanoid_box)")
        from .baseline import maze_grid

        # Both networks start with one unit (zero weights, fresh traces) at every grid centre.
        for c in maze_grid(tc).centres():
            agent.actor.allocate(c)
            agent.critic.allocate(c)
    return agent


GRID_PLACED = "grid baseline: placed before training"


def grid_placement_events(agent: ActorCritic) -> list[tuple]:
    """The grid baseline's units as allocation events at the start of trial 1 (global step 0), so
    that the run's recording shows them: (trial, global step, network, kind, unit id, centre, detail)."""
    return [(1, 0, net.name, "allocate", int(net.ids[i]), net.c[i].copy(), GRID_PLACED)
            for net in (agent.actor, agent.critic) for i in range(net.n)]


class NoiseSource:
    """n_j(t) for a whole trial at once, drawn from the run's generator (Eq. 1's noise)."""

    def __init__(self, noise_cfg: dict, max_steps: int, k: int, rng: np.random.Generator):
        self.model = noise_cfg["model"]
        self.sigma = float(noise_cfg["sigma"])
        self.rho = float(noise_cfg["correlation"])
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


def run_trial(task: Task, agent: ActorCritic, noise: np.ndarray | None, learn: bool, trial: int = 0) -> TrialResult:
    """One trial from the start state. noise=None: the greedy policy (n = 0)."""
    env = task.env
    s, _ = env.reset()
    max_steps = env.max_episode_steps
    path = np.empty((max_steps + 1, task.pose_size(s)))
    task.pose(s, path[0])
    rewards = np.empty(max_steps)
    agent.begin_trial(s)
    zero = np.zeros(agent.k)
    counts = {"alloc_actor": 0, "alloc_critic": 0, "elim_actor": 0, "elim_critic": 0}
    events = []
    ret, steps, success, info, max_y = 0.0, 0, False, {}, -np.inf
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
                step_events = agent.learn(s, r, s_next, terminated)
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
                       path[: steps + 1], rewards[:steps], events)


def trial_runner(task_cfg: dict):
    """run_trial, or its compiled twin when the task's `backend` asks for it: the maze's whole
    trial in one compiled loop, the humanoid's learner compiled around DART (the same math; not
    the same last bits, so runs of different backends drift apart)."""
    backend = task_cfg.get("backend", "numpy")
    if backend == "numpy":
        return run_trial
    from .kernels import run_trial_fast

    return functools.partial(run_trial_fast, backend=backend)


def check_networks(agent: ActorCritic, trial: int):
    """Stop on non-finite weights, naming the network (the TD error is checked every step)."""
    for net in (agent.actor, agent.critic):
        w = net.weights()
        if not np.isfinite(w).all():
            bad = int(np.flatnonzero(~np.isfinite(w).all(axis=1))[0])
            raise NumericalFault(f"trial {trial}: the {net.name}'s weights are not finite "
                                 f"(unit {int(net.ids[bad])} of {net.n})")


def keep_motion_reason(task: str, trial: int, row: dict, seen: set, every: int) -> str | None:
    """Why this trial's motion is kept for the recording and motions.npz (None: it is not).
    The last trial's is added at the end of the run (see train), so that the choice does not
    depend on the trial count and a run can be extended."""
    reasons = []
    if trial == 1:
        reasons.append("first")
    if trial % every == 0:
        reasons.append(f"every {every}")
    if row["success"] and "success" not in seen:
        reasons.append("first success")
    if task == "humanoid" and row["stage"] and f"stage{row['stage']}" not in seen:
        reasons.append(f"first stage {row['stage']}")
    if not reasons:
        return None
    seen.update({"success"} if row["success"] else set())
    if task == "humanoid" and row["stage"]:
        seen.add(f"stage{row['stage']}")
    return ", ".join(reasons)


CHECKPOINT = "checkpoint.pkl"
OUTPUTS = ("trials.csv", "network.npz", "motions.npz", "recording.rrd", "run.json")


@dataclass
class History:
    """Everything a run's output files are made of, trial by trial (checkpointed with the agent)."""

    rows: list = field(default_factory=list)
    events: list = field(default_factory=list)  # (trial, global step, network, kind, unit id, centre, detail)
    motions: dict = field(default_factory=dict)  # trial -> (reason, path, rewards)
    seen: set = field(default_factory=set)
    global_step: int = 0
    latest: tuple | None = None  # (trial, path, rewards) of the latest trial
    # Seconds spent making the history so far, summed over the sittings of a resumed run (None:
    # a checkpoint from before this was kept, so earlier sittings' time is unknown).
    wall_s: float | None = 0.0


# Keys of a task's section that do not change what is learned: a checkpoint made under other
# values of these is still resumed (trials, so that a finished run can be extended).
NOT_LEARNING = ("trials", "progress_every", "checkpoint_every", "recording")


def resume_key(task: str, method: str, seed: int, cfg: dict) -> str:
    """What identifies a run's checkpoint: the task, method, seed and the task's section."""
    tc = {k: v for k, v in cfg[task].items() if k not in ("trials", "progress_every")}
    return C.canonical({"task": task, "method": method, "seed": seed, "cfg": tc})


def _learning_part(key: str) -> dict:
    d = json.loads(key)
    d["cfg"] = {k: v for k, v in d["cfg"].items() if k not in NOT_LEARNING}
    return d


def save_checkpoint(out: Path, key: str, trial: int, agent: ActorCritic, rng: np.random.Generator, hist: History):
    state = {"key": key, "trial": trial, "agent": agent.state_dict(), "rng": rng.bit_generator.state,
             "history": hist}
    atomic_write_bytes(out / CHECKPOINT, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))


def load_checkpoint(out: Path, key: str, n_trials: int) -> dict | None:
    """The run's checkpoint, if there is one made by the same learning configuration (see
    NOT_LEARNING) and not beyond n_trials; else None (the run starts over). Trials recorded
    before follow the recording settings of the run that made the checkpoint."""
    path = out / CHECKPOINT
    if not path.exists():
        return None
    try:
        state = pickle.loads(path.read_bytes())
    except (pickle.UnpicklingError, EOFError, AttributeError, ValueError):
        return None  # unreadable (cannot happen with atomic writes, but never trust it)
    try:
        same = _learning_part(state["key"]) == _learning_part(key)
    except (KeyError, TypeError, ValueError):
        return None
    if not same or state["trial"] > n_trials:
        return None
    return state


def train(task: str, method: str, seed: int, out: Path, cfg: dict, trials: int | None = None,
          progress=sys.stderr, record: bool = True, checkpoint_every: int | None = None) -> dict:
    """Train one (task, method, seed) run and write trials.csv, network.npz, motions.npz,
    recording.rrd and run.json into `out`, all at the end and each atomically (run.json last).
    Every `checkpoint_every` trials the whole state goes to out/checkpoint.pkl; the same command
    run again after a kill resumes from it and gives the same files as an uninterrupted run."""
    t0 = time.perf_counter()
    tc = cfg[task]
    n_trials = int(trials if trials is not None else tc["trials"])
    every_ckpt = int(checkpoint_every if checkpoint_every is not None else tc["checkpoint_every"])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in OUTPUTS:  # old outputs must not pass for this run's
        (out / name).unlink(missing_ok=True)

    tk = make_task(task, cfg)
    env = tk.env
    agent = make_agent(task, method, cfg, env.observation_space.shape[0], tk.u_max, tk.dt)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    noise = NoiseSource(tc["agent"]["noise"], env.max_episode_steps, agent.k, rng)
    rec_cfg = tc["recording"]
    stride = rec_cfg.get("frame_stride", 1)

    run_one = trial_runner(tc)
    key = resume_key(task, method, seed, cfg)
    hist, start = History(), 1
    if method == "grid":
        hist.events = grid_placement_events(agent)
    state = load_checkpoint(out, key, n_trials)
    if state is not None:
        agent.load_state_dict(state["agent"])
        rng.bit_generator.state = state["rng"]
        hist, start = state["history"], state["trial"] + 1
        if "wall_s" not in vars(hist):  # (the class default would read as 0 s)
            hist.wall_s = None
        if progress is not None:
            print(f"[{task}/{method}/seed{seed}] resuming after trial {state['trial']} from {CHECKPOINT}",
                  file=progress, flush=True)
    earlier_s = hist.wall_s

    for trial in range(start, n_trials + 1):
        res = run_one(tk, agent, noise.trial(), learn=True, trial=trial)
        check_networks(agent, trial)
        row = {"trial": trial, "steps": res.steps, "return": res.ret, "success": int(res.success),
               "n_actor": agent.actor.n, "n_critic": agent.critic.n, **res.counts, **tk.columns(res)}
        hist.rows.append(row)
        hist.events.extend((trial, hist.global_step + t, *ev) for t, *ev in res.events)
        reason = keep_motion_reason(task, trial, row, hist.seen, rec_cfg["path_every"])
        if reason is not None:
            hist.motions[trial] = (reason, res.path[::stride].copy(), res.rewards.copy())
        hist.latest = (trial, res.path[::stride].copy(), res.rewards.copy())
        hist.global_step += res.steps
        if progress is not None and (trial % tc["progress_every"] == 0 or trial == n_trials):
            recent = hist.rows[-tc["progress_every"]:]
            rate = sum(r["success"] for r in recent) / len(recent)
            print(f"[{task}/{method}/seed{seed}] trial {trial}/{n_trials}: steps {res.steps}, "
                  f"success rate (last {len(recent)}) {rate:.2f}, units actor {agent.actor.n} "
                  f"critic {agent.critic.n}", file=progress, flush=True)
        if trial % every_ckpt == 0 or trial == n_trials:
            if earlier_s is not None:
                hist.wall_s = earlier_s + time.perf_counter() - t0
            save_checkpoint(out, key, trial, agent, rng, hist)

    greedy = run_one(tk, agent, None, learn=False)
    # The last trial's motion is kept too (a copy: the checkpoint's history stays as it was).
    motions = dict(hist.motions)
    last, path, rewards = hist.latest
    motions[last] = (motions[last][0] + ", last" if last in motions else "last", path, rewards)
    rows = hist.rows
    tenth = rows[-max(1, n_trials // 10):]
    summary = {
        "success_greedy_rollout": bool(greedy.success),
        "greedy_steps": greedy.steps,
        "greedy_return": greedy.ret,
        "success_final_trial": bool(rows[-1]["success"]),
        "success_rate_last_tenth": sum(r["success"] for r in tenth) / len(tenth),
        "success_last_tenth": sum(r["success"] for r in tenth) / len(tenth) >= 0.5,
        "n_actor": agent.actor.n,
        "n_critic": agent.critic.n,
        "total_steps": hist.global_step,
    }
    criterion = tc["success"]["criterion"]
    summary["success"] = summary[{"greedy_rollout": "success_greedy_rollout",
                                  "final_trial": "success_final_trial",
                                  "last_tenth": "success_last_tenth"}[criterion]]

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=trial_columns(task), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(float(v)) if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write_bytes(out / "trials.csv", buf.getvalue().encode())
    atomic_write_bytes(out / "network.npz", npz_bytes({"greedy_path": greedy.path, **agent.state_dict()}))
    kept = sorted(motions)
    atomic_write_bytes(out / "motions.npz", npz_bytes({
        "trials": np.array(kept, dtype=np.int64),
        "reasons": np.array([motions[k][0] for k in kept], dtype="U64"),
        "frame_stride": np.int64(stride),
        "greedy": greedy.path[::stride].astype(np.float32),
        **{f"trial{k}": motions[k][1].astype(np.float32) for k in kept},
    }))
    if record:
        from .recording import write_recording

        write_recording(task, method, seed, env, hist.rows, hist.events, motions, greedy, stride,
                        out / "recording.rrd")

    wall = time.perf_counter() - t0  # this sitting
    total = None if earlier_s is None else earlier_s + wall
    run = {
        "task": task, "method": method, "seed": seed, "trials": n_trials,
        "summary": summary, "success_criterion": criterion,
        "config": cfg, "versions": package_versions(), "code_revision": git_revision(),
        "machine": machine(),  # this sitting's CPU and SIMD levels (the numpy reference's last bits follow them)
        "resumed_from_trial": None if state is None else state["trial"],
        # The whole run's (every sitting's) time; us_per_step divides it by all the run's steps.
        "wall_time_s": None if total is None else round(total, 3),
        "us_per_step": None if total is None else round(1e6 * total / max(1, hist.global_step), 3),
        "wall_time_this_sitting_s": round(wall, 3),
    }
    atomic_write_json(out / "run.json", run)
    return run
