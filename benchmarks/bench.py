"""Cost of the learner: `python benchmarks/bench.py [--out DIR] [--quick]`.

Writes DIR/results.json and DIR/results.md (DIR defaults to ./benchmarks) and prints the tables.
Each section is a function returning a dict with its `rows` and a Markdown `table`; SECTIONS
lists them.

Sections:
  maze_step_cost  us per maze step (learner + env, learning on) of the reference and of the
                  compiled backends, with N units per network pre-allocated on a square grid:
                  in the default arena (density grows with N), and in an arena scaled with N
                  (density as at N ~ 300, as a bigger maze would have), A- and AE-GSBFN;
  growth          step times over a run from empty networks with small blocks: median, 99th
                  percentile and maximum, and the steps at which the arrays grew;
  training_run    a `gsbfn.run.train.train` run (1000 trials; --quick: 100) per backend in a fresh
                  process: wall time, us per step, the recording's share, peak RSS, size of
                  recording.rrd;
  humanoid_step_cost
                  us per 10 ms control step of the humanoid training loop (train.run_trial:
                  learner, DART env, bookkeeping) with N = 300, 1000, 2000, 4000 units per network
                  pre-allocated at visited states (--quick: 300), against bare DART stepping
                  (world.step() alone) replaying the very same actions: the floor, and the ratio;
  humanoid_overhead
                  where a control step of the compiled training loop goes: DART's steps, the
                  env's Python around them, the reset, the learner's act and learn, the loop;
  humanoid_training_run
                  a humanoid `train` run (100 trials; --quick: 10) as training_run;
  startup         the wall time of `gsbfn train --task maze --trials 1` (and of `--help`) in a fresh
                  process, and which heavy modules it imported (python -X importtime);
  workflow_start  the CPU and wall time of `snakemake -n` for config.yaml and configs/small.yaml in a
                  fresh directory: what every workflow test and every cluster job pays first.

Times are medians (and minima) over repeats of time.perf_counter around many steps. The machine
may be shared (its core count and load average are recorded): compare numbers of one results
file only.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gsbfn.core import config as C
from gsbfn.learner.agent import ActorCritic
from gsbfn.learner.compiled.session import compiled_agent
from gsbfn.run.spec import run_spec
from gsbfn.run.trial import NoiseSource, Task, make_agent, make_task, run_trial, run_trial_compiled, trial_runner
from gsbfn.tasks.maze import ContinuousMaze
from gsbfn.tasks.maze.compiled import maze_session, run_maze_trial

BACKENDS = ("numpy", "numba-full", "numba")


# ---------------------------------------------------------------------- set-ups
def maze_task(cfg: dict, scale: float = 1.0) -> Task:
    """The configured maze, every length (arena, walls, S, G, goal radius) times `scale`."""
    tk = make_task(run_spec(cfg, "maze", "a", 1))
    if scale == 1.0:
        return tk
    p = tk.env.params

    def sc(v):
        return tuple(float(x) * scale for x in v)

    q = dataclasses.replace(p, arena=sc(p.arena), start=sc(p.start), goal=sc(p.goal),
                            goal_radius=p.goal_radius * scale, walls=tuple(sc(w) for w in p.walls))
    return dataclasses.replace(tk, env=ContinuousMaze(q))


def grid_units(agent: ActorCritic, arena, per_side: int):
    """per_side^2 units per network at the centres of a square grid over the arena."""
    x0, y0, x1, y1 = arena
    xs = x0 + (np.arange(per_side) + 0.5) * (x1 - x0) / per_side
    ys = y0 + (np.arange(per_side) + 0.5) * (y1 - y0) / per_side
    for net in (agent.actor, agent.critic):
        for y in ys:
            for x in xs:
                net.allocate(np.array([x, y]))


def us_per_step(tk: Task, agent: ActorCritic, noise: NoiseSource, backend: str, min_steps: int,
                repeats: int) -> tuple[float, float]:
    """Median and minimum over `repeats` of the us per step of learning trials totalling
    >= min_steps (the minimum: the least disturbed by other jobs on the machine)."""
    run = trial_runner(backend)
    run(tk, agent, noise.trial(), True)  # compile / load the cache, size the buffers
    times = []
    for _ in range(repeats):
        noises = [noise.trial() for _ in range(max(1, math.ceil(min_steps / tk.env.max_episode_steps)) * 4)]
        steps, t0 = 0, time.perf_counter()
        for z in noises:
            steps += run(tk, agent, z, True).steps
            if steps >= min_steps:
                break
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return float(np.median(times)), float(np.min(times))


# ---------------------------------------------------------------------- sections
def maze_step_cost(quick: bool) -> dict:
    cfg = C.resolve({})
    per_side = (17, 32, 55)  # 289, 1024, 3025 units per network
    cases = [("default arena", "a"), ("arena scaled with N", "a"), ("arena scaled with N", "ae")]
    rows = []
    for layout, method in cases:
        for k in per_side:
            scale = 1.0 if layout == "default arena" else k / per_side[0]
            row = {"layout": layout, "method": method, "n_per_network": k * k, "arena_scale": round(scale, 3)}
            for backend in BACKENDS:
                tk = maze_task(cfg, scale)
                agent = make_agent(run_spec(cfg, "maze", method, 1), 2)
                grid_units(agent, tk.env.params.arena, k)
                noise = NoiseSource(run_spec(cfg, "maze", method, 1).noise, tk.env.max_episode_steps, agent.k,
                                    np.random.default_rng(1))
                slow = backend == "numpy"
                steps = (600 if quick else 1800) if slow else (3_000 if quick else 6_000)
                med, low = us_per_step(tk, agent, noise, backend, steps, 3 if slow else (5 if quick else 11))
                row[backend], row[f"{backend}_min"] = round(med, 3), round(low, 3)
                row[f"n_actor_end_{backend}"] = agent.actor.n
            rows.append(row)
    for row in rows:
        first = next(r for r in rows if (r["layout"], r["method"]) == (row["layout"], row["method"]))
        row["numba_vs_n289"] = round(row["numba"] / first["numba"], 2)
        row["speedup_numba"] = round(row["numpy"] / row["numba"], 1)
    lines = ["| layout | method | N per network | numpy µs/step | numba-full µs/step | numba µs/step (min) | "
             "numba vs N=289 | speed-up |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['layout']} | {r['method']} | {r['n_per_network']} | {r['numpy']:.1f} | "
                     f"{r['numba-full']:.2f} | {r['numba']:.2f} ({r['numba_min']:.2f}) | ×{r['numba_vs_n289']} | "
                     f"×{r['speedup_numba']} |")
    return {"title": "Maze step cost (learning; units pre-allocated on a grid; env included)", "rows": rows,
            "table": "\n".join(lines),
            "note": "medians (and minima) over repeats; trials of up to 600 steps from S, learning from zero "
                    "weights; AE-GSBFN eliminates some units on the way (n_actor_end_* in results.json)"}


def _growth_run(backend: str, block: int, trials: int, chunk: int) -> dict:
    """Per-chunk step times of learning from empty networks (AE-GSBFN) with `block`-row growth."""
    cfg = C.resolve({"maze": {"network": {"initial_capacity": block, "growth_block": block}}})
    spec = run_spec(cfg, "maze", "ae", 1)
    tk = make_task(spec)
    agent = make_agent(spec, 2)
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, agent.k, np.random.default_rng(2))
    times, grew = [], []
    if backend == "numpy":  # the reference, timed step by step
        for _ in range(trials):
            z = noise.trial()
            s, _ = tk.env.reset()
            agent.begin_trial(s)
            for t in range(tk.env.max_episode_steps):
                cap = len(agent.actor.c) + len(agent.critic.c)
                t0 = time.perf_counter()
                u = agent.act(s, z[t])
                s_next, r, term, trunc, _ = tk.env.step(u)
                agent.learn(s, r, s_next, term)
                times.append((time.perf_counter() - t0) * 1e6)
                grew.append(len(agent.actor.c) + len(agent.critic.c) != cap)
                s = s_next
                if term or trunc:
                    break
    else:  # the compiled trial, timed `chunk` steps at a time (a call costs ~2 us more)
        run_maze_trial(tk, agent, noise.trial(), True, backend=backend)  # compile / load
        ses = maze_session(tk.env, agent, backend)
        for _ in range(trials):
            z = noise.trial()
            s, _ = tk.env.reset()
            agent.actor.reset_trial_traces(True)
            agent.critic.reset_trial_traces(True)
            ses.start(s)
            steps = 0
            while not ses.done:
                cap = len(agent.actor.c) + len(agent.critic.c)
                t0 = time.perf_counter()
                new_steps, _ = ses.run(z, True, t_stop=steps + chunk)
                dt = time.perf_counter() - t0
                if new_steps > steps:
                    times.append(dt * 1e6 / (new_steps - steps))
                    grew.append(len(agent.actor.c) + len(agent.critic.c) != cap)
                steps = new_steps
    times, grew = np.array(times), np.array(grew)
    return {"backend": backend, "block": block, "timed_per": "step" if backend == "numpy" else f"{chunk} steps",
            "n_timed": len(times), "units_end": agent.actor.n + agent.critic.n, "growths": int(grew.sum()),
            "median_us": round(float(np.median(times)), 3), "p99_us": round(float(np.percentile(times, 99)), 3),
            "max_us": round(float(times.max()), 3),
            "max_at_growth_us": round(float(times[grew].max()), 3) if grew.any() else None,
            "max_elsewhere_us": round(float(times[~grew].max()), 3)}


def growth(quick: bool) -> dict:
    trials = 30 if quick else 120
    rows = [_growth_run("numpy", 32, trials // 3, 1)]
    rows += [_growth_run(b, 32, trials, 10) for b in ("numba-full", "numba")]
    lines = ["| backend | timed per | growth block | growths | median µs/step | p99 | max | max at a growth | max elsewhere |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['backend']} | {r['timed_per']} | {r['block']} | {r['growths']} | {r['median_us']} | "
                     f"{r['p99_us']} | {r['max_us']} | {r['max_at_growth_us']} | {r['max_elsewhere_us']} |")
    return {"title": "Step times while units are added (AE-GSBFN from empty networks, arrays grow by blocks)",
            "rows": rows, "table": "\n".join(lines)}


# The child process: train() with the backend swapped in (what the one-line change in train.py
# does), after a 1-trial warm-up run that loads the modules and the compiled code.
_TRAIN_CHILD = """
import json, resource, sys, time
from pathlib import Path
import gsbfn.run.recording as R
import gsbfn.run.train as T
from gsbfn.core import config as C
from gsbfn.run.spec import make_run_spec
task, backend, out, trials = sys.argv[1], sys.argv[2], Path(sys.argv[3]), int(sys.argv[4])
cfg = C.resolve({task: {"backend": backend}})
T.train(make_run_spec(cfg, task, "ae", 1, trials=1), out.with_name(out.name + "-warm-up"), progress=None, record=True)
spent = [0.0]
write = R.write_recording
def timed(*a, **k):
    t0 = time.perf_counter()
    write(*a, **k)
    spent[0] += time.perf_counter() - t0
R.write_recording = timed
t0 = time.perf_counter()
run = T.train(make_run_spec(cfg, task, "ae", 1, trials=trials), out, progress=None, record=True)
wall = time.perf_counter() - t0
print(json.dumps({"wall_s": wall, "recording_s": spent[0], "steps": run["summary"]["total_steps"],
                  "n_actor": run["summary"]["n_actor"],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "rrd_bytes": (out / "recording.rrd").stat().st_size}))
"""


def _training_runs(task: str, trials: int, backends) -> list[dict]:
    """A train() run per backend, each in a fresh process (seed 1, AE-GSBFN, recording on)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for backend in backends:
            out = Path(tmp) / backend
            proc = subprocess.run([sys.executable, "-c", _TRAIN_CHILD, task, backend, str(out), str(trials)],
                                  capture_output=True, text=True, check=True)
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            rows.append({"backend": backend, "trials": trials, "steps": r["steps"], "wall_s": round(r["wall_s"], 2),
                         "us_per_step": round(r["wall_s"] / r["steps"] * 1e6, 2), "n_actor_end": r["n_actor"],
                         "recording_share": round(r["recording_s"] / r["wall_s"], 3),
                         "peak_rss_mb": round(r["peak_rss_mb"], 1), "recording_kb": round(r["rrd_bytes"] / 1024, 1)})
    return rows


def _training_table(rows: list[dict]) -> str:
    lines = ["| backend | trials | steps | wall s | µs/step (all of train) | units (actor) | recording's share | "
             "peak RSS MB | recording.rrd kB |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['backend']} | {r['trials']} | {r['steps']} | {r['wall_s']} | {r['us_per_step']} | "
                     f"{r['n_actor_end']} | {100 * r['recording_share']:.1f} % | {r['peak_rss_mb']} | "
                     f"{r['recording_kb']} |")
    return "\n".join(lines)


_TRAINING_NOTE = ("wall time: the train() call (after a 1-trial warm-up run in the same process), with checkpoints "
                  "and every output file written; the recording's share: writing recording.rrd; peak RSS: the "
                  "whole process")


def training_run(quick: bool) -> dict:
    rows = _training_runs("maze", 100 if quick else 1000, BACKENDS)
    return {"title": "A training run (gsbfn.run.train.train, maze, AE-GSBFN, seed 1, recording on), fresh process each",
            "rows": rows, "table": _training_table(rows), "note": _TRAINING_NOTE}


# ---------------------------------------------------------------------- the humanoid
def visited_states(tk: Task, agent: ActorCritic, noise: NoiseSource, n: int) -> np.ndarray:
    """n states the robot passes through under the (untrained) policy with noise."""
    out = []
    while len(out) < n:
        z = noise.trial()
        s, _ = tk.env.reset()
        for t in range(tk.env.max_episode_steps):
            s, _, terminated, truncated, _ = tk.env.step(agent.act(s, z[t]))
            out.append(s)
            if terminated or truncated:
                break
    return np.array(out[:n])


class _ActionLog:
    """A learner that does what another does and keeps the actions (for the DART replay)."""

    def __init__(self, learner):
        self.learner, self.k, self.actions = learner, learner.k, []

    def begin_trial(self, s0):
        self.learner.begin_trial(s0)
        self.actions.append([])

    def act(self, s, n):
        u = self.learner.act(s, n)
        self.actions[-1].append(u.copy())
        return u

    def __getattr__(self, name):  # learn, end_trial, last_delta, last_value
        return getattr(self.learner, name)


def bare_dart_us(tk: Task, actions: list) -> float:
    """us per control step of world.step() alone, replaying the trials' actions on a fresh world
    each (the env's command path sets the servo commands; only the physics steps are timed)."""
    from gsbfn.tasks.humanoid.env import _command

    env = tk.env
    p = env.params
    scale = 1.0 / p.dt if p.u_max_per == "control_step" else 1.0
    n_sub = int(round(p.dt / p.physics_dt))
    total, steps = 0.0, 0
    for trial in actions:
        env.reset()
        world, robot, cmd = env._world, env._robot, env._cmd
        for u in trial:
            _command(u, p.u_max, scale, env._cmd_idx, cmd)
            robot.setCommands(cmd)
            t0 = time.perf_counter()
            for _ in range(n_sub):
                world.step(False)
            total += time.perf_counter() - t0
        steps += len(trial)
    return total / steps * 1e6


def _humanoid_setup(cfg: dict, n_units: int):
    """The humanoid task, an A-GSBFN learner with n_units per network allocated at states the
    untrained policy visits, and its noise source."""
    spec = run_spec(cfg, "humanoid", "a", 1)
    tk = make_task(spec)
    base = make_agent(spec, 8)
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, base.k,
                        np.random.default_rng(1))
    states = visited_states(tk, base, noise, 4 * n_units)
    for net in (base.actor, base.critic):
        for s in states[np.random.default_rng(2).choice(len(states), n_units, replace=False)]:
            net.allocate(s)
    return tk, base, noise


def _humanoid_plan(quick: bool, sizes: tuple | None, trials: int | None):
    """The default configuration, the N per network, trials per repeat and repeats of a humanoid section."""
    return (C.resolve({}), sizes or ((300,) if quick else (300, 1000, 2000, 4000)), trials or (4 if quick else 10),
            2 if quick else 3)


def humanoid_step_cost(quick: bool, sizes: tuple | None = None, trials: int | None = None) -> dict:
    """The training loop (learner + DART env + run_trial's bookkeeping) against bare DART
    stepping of the same motions, with N units per network pre-allocated at visited states.
    A-GSBFN, so that N does not collapse (AE-GSBFN eliminates most of a crowd of new units)."""
    import copy

    cfg, sizes, trials, repeats = _humanoid_plan(quick, sizes, trials)
    rows = []
    for n_units in sizes:
        tk, base, noise = _humanoid_setup(cfg, n_units)
        row = {"n_per_network": n_units}
        for backend in ("numpy", "numba"):
            run = trial_runner(backend)
            run(tk, copy.deepcopy(base), noise.trial(), True)  # compile / load the cache
            loops, bares = [], []
            for _ in range(repeats):
                agent = copy.deepcopy(base)
                noises = [noise.trial() for _ in range(trials)]
                t0, steps = time.perf_counter(), 0
                for z in noises:
                    steps += run(tk, agent, z, True).steps
                loops.append((time.perf_counter() - t0) / steps * 1e6)
                replay = copy.deepcopy(base)  # the same trials again, keeping the actions
                log = _ActionLog(replay if backend == "numpy" else compiled_agent(replay, backend))
                for z in noises:
                    run_trial(tk, log, z, True)
                bares.append(bare_dart_us(tk, log.actions))
            row[backend], row[f"bare_{backend}"] = round(min(loops), 1), round(min(bares), 1)
            row[f"ratio_{backend}"] = round(min(loops) / min(bares), 3)
            row[f"n_actor_end_{backend}"] = agent.actor.n
        rows.append(row)
    lines = ["| N per network | bare DART µs/step | numba loop µs/step | ratio | numpy loop µs/step | ratio |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n_per_network']} | {r['bare_numba']} | {r['numba']} | ×{r['ratio_numba']} | "
                     f"{r['numpy']} | ×{r['ratio_numpy']} |")
    return {"title": "Humanoid control step (10 ms = 5 DART steps of 2 ms; learning A-GSBFN, units pre-allocated "
                     "at visited states)", "rows": rows, "table": "\n".join(lines),
            "note": f"{trials} trials per measurement from the sitting start, minima over repeats (each repeat: "
                    "new trials, timed as the loop, then replayed as bare DART); the "
                    "loop is train.run_trial with the env, the learner, the pose for the recording and the checks; "
                    "bare DART is only the world.step() calls, replaying the very actions of those trials on a "
                    "fresh world"}



class _Clock:
    """Passes everything through to obj, timing the calls of the named methods into
    spent[prefix + name]."""

    def __init__(self, obj, names, spent: dict, prefix: str = ""):
        self._obj = obj
        for name in names:
            def timed(*a, _f=getattr(obj, name), _name=prefix + name, **k):
                t0 = time.perf_counter()
                out = _f(*a, **k)
                spent[_name] += time.perf_counter() - t0
                return out

            setattr(self, name, timed)

    def __getattr__(self, name):
        return getattr(self._obj, name)


class _KeptLog(_ActionLog):
    """An _ActionLog of a compiled learner that also counts the units in the actor's sums."""

    def __init__(self, learner):
        super().__init__(learner)
        self.kept = 0

    def act(self, s, n):
        u = super().act(s, n)
        self.kept += int(self.learner._fa.kept[0])
        return u


class _TimedEnv(_Clock):
    """The env with reset and step timed, and the step() of each fresh world it builds (as
    spent["world_step"])."""

    def __init__(self, env, spent: dict):
        super().__init__(env, ("reset", "step"), spent)
        self._timed_reset, self._spent = self.__dict__.pop("reset"), spent  # (else it hides reset below)

    def reset(self, **kw):
        out = self._timed_reset(**kw)
        self._obj._world = _Clock(self._obj._world, ("step",), self._spent, prefix="world_")
        return out


OVERHEAD_PARTS = (("physics", "DART's world.step() calls (the floor), timed inside the env's step"),
                  ("env", "the env's step around them: commands, observation, contact tests"),
                  ("reset", "the env's reset: a fresh world per trial, per step of the trial"),
                  ("act", "the learner's act (Eqs. 1, 3, 6 and the noise)"),
                  ("learn", "the learner's learn (Eqs. 2, 4, 5, 7-13: TD error, updates, allocation)"),
                  ("loop", "run_trial around them: pose for the recording, checks, events"))


def humanoid_overhead(quick: bool, sizes: tuple | None = None, trials: int | None = None) -> dict:
    """Where a control step of the training loop goes (compiled learner), N units per network:
    the same trials run plainly (the total), then again with DART's world.step(), the env's and
    the learner's methods timed (the parts; what the timers do not cover is the loop)."""
    import copy

    cfg, sizes, trials, repeats = _humanoid_plan(quick, sizes, trials)
    rows = []
    for n_units in sizes:
        tk, base, noise = _humanoid_setup(cfg, n_units)
        run_trial_compiled(tk, copy.deepcopy(base), noise.trial(), True)  # compile / load the cache
        best = None
        for _ in range(repeats):
            noises = [noise.trial() for _ in range(trials)]
            agent = copy.deepcopy(base)
            t0, steps = time.perf_counter(), 0
            for z in noises:
                steps += run_trial_compiled(tk, agent, z, True).steps
            total = time.perf_counter() - t0
            spent = dict.fromkeys(("reset", "step", "world_step", "begin_trial", "act", "learn", "end_trial"), 0.0)
            timed_task = dataclasses.replace(tk, env=_TimedEnv(tk.env, spent))
            learner = _KeptLog(_Clock(compiled_agent(copy.deepcopy(base), "numba"),
                                      ("begin_trial", "act", "learn", "end_trial"), spent))
            t0 = time.perf_counter()
            timed_steps = sum(run_trial(timed_task, learner, z, True).steps for z in noises)
            timed_total = time.perf_counter() - t0
            assert timed_steps == steps, "the timed trials went another way"
            kept = learner.kept / steps
            us = {k: v / steps * 1e6 for k, v in spent.items()}
            row = {"total": total / steps * 1e6, "timed_total": timed_total / steps * 1e6,
                   "physics": us["world_step"], "env": us["step"] - us["world_step"],
                   "reset": us["reset"], "act": us["act"],
                   "learn": us["learn"] + us["begin_trial"] + us["end_trial"], "kept": kept}
            row["loop"] = row["timed_total"] - sum(row[k] for k, _ in OVERHEAD_PARTS if k != "loop")
            if best is None or row["timed_total"] < best["timed_total"]:
                best = row
        rows.append({"n_per_network": n_units, "steps": steps, "n_actor_end": agent.actor.n,
                     **{k: round(v, 1) for k, v in best.items()},
                     "ratio": round(best["timed_total"] / best["physics"], 3)})
    head = (["N per network", "units in the actor's sums", "untimed µs/step", "timed µs/step", "ratio"]
            + [k for k, _ in OVERHEAD_PARTS])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        parts = [f"{r[k]} ({100 * r[k] / r['timed_total']:.0f} %)" for k, _ in OVERHEAD_PARTS]
        lines.append(f"| {r['n_per_network']} | {r['kept']:.0f} ({100 * r['kept'] / r['n_actor_end']:.0f} %) | "
                     f"{r['total']} | {r['timed_total']} | ×{r['ratio']} | " + " | ".join(parts) + " |")
    legend = "; ".join(f"{k}: {v}" for k, v in OVERHEAD_PARTS)
    return {"title": "Where a humanoid control step goes (compiled learner, A-GSBFN, units pre-allocated at visited "
                     "states)", "rows": rows, "table": "\n".join(lines),
            "note": f"{trials} trials per repeat, the repeat with the least timed total of {repeats}; units in "
                    "the actor's sums: the mean number of units per step with a_i >= e^-36 max_k a_k (and their "
                    "share of the units at the end); untimed: the trials run plainly; timed: the same trials with the "
                    "timers, ratio: timed / physics (one run: the machine's speed drifts by up to 20 % between "
                    "runs of the same trials); the parts in µs per control step and their share of the timed "
                    f"total: {legend} (the timed total minus the timed parts, so it also holds the timers' own cost, "
                    "about 0.2 µs per timed call, and the action log's; physics holds its timer's, 5 calls per step)"}


def humanoid_training_run(quick: bool) -> dict:
    rows = _training_runs("humanoid", 10 if quick else 100, ("numba",))
    return {"title": "A training run (gsbfn.run.train.train, humanoid, AE-GSBFN, seed 1, recording on), fresh process",
            "rows": rows, "table": _training_table(rows), "note": _TRAINING_NOTE}


# ---------------------------------------------------------------------- start-up
_MAZE_1 = ("train", "--task", "maze", "--method", "ae", "--seed", "1", "--trials", "1", "--quiet")
STARTUP_COMMANDS = (("train --help", ("train", "--help")), ("maze, 1 trial", _MAZE_1),
                    ("maze, 1 trial, --no-record", _MAZE_1 + ("--no-record",)))
HEAVY_MODULES = ("numba", "scipy", "matplotlib", "rerun", "dartpy", "gsbfn.tasks.humanoid.env",
                 "gsbfn.tasks.humanoid.render", "gsbfn.pipeline.figures", "snakemake", "torch", "stable_baselines3")
"""The modules the start-up section looks for: each costs 0.1 s or more to import."""


def _gsbfn(argv: tuple, out: Path, *flags: str) -> subprocess.CompletedProcess:
    """`python [flags] -m gsbfn ARGV` in a fresh process, a train command writing to `out`."""
    extra = ["--out", str(out)] if argv[0] == "train" and "--help" not in argv else []
    return subprocess.run([sys.executable, *flags, "-m", "gsbfn", *argv, *extra], capture_output=True, text=True,
                          check=True)


def imported_modules(importtime_stderr: str) -> dict[str, float]:
    """Every module in a `python -X importtime` log, with the seconds its import took (cumulative:
    with the modules it imported first)."""
    out = {}
    for line in importtime_stderr.splitlines():
        parts = line.removeprefix("import time:").split("|")
        if len(parts) == 3 and parts[1].strip().isdigit():
            out[parts[2].strip()] = int(parts[1]) / 1e6
    return out


def startup(quick: bool, repeats: int | None = None) -> dict:
    repeats = repeats or (3 if quick else 7)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        _gsbfn(_MAZE_1, Path(tmp) / "warm-up")  # compiles the kernels if the cache lacks them
        for label, argv in STARTUP_COMMANDS:
            times = []
            for i in range(repeats):
                t0 = time.perf_counter()
                _gsbfn(argv, Path(tmp) / f"{label}-{i}")
                times.append(time.perf_counter() - t0)
            mods = imported_modules(_gsbfn(argv, Path(tmp) / f"{label}-imports", "-X", "importtime").stderr)
            heavy = {m: round(mods[m], 3) for m in HEAVY_MODULES if m in mods}
            rows.append({"command": label, "argv": "gsbfn " + " ".join(argv), "repeats": repeats,
                         "median_s": round(float(np.median(times)), 3), "min_s": round(min(times), 3),
                         "heavy_imported": heavy, "modules": len(mods)})
    lines = ["| command | wall s, median (min) | modules imported | heavy ones among them (import s) |",
             "|---|---|---|---|"]
    for r in rows:
        heavy = ", ".join(f"{m} ({s:.2f})" for m, s in r["heavy_imported"].items()) or "none"
        lines.append(f"| `{r['argv']}` | {r['median_s']:.2f} ({r['min_s']:.2f}) | {r['modules']} | {heavy} |")
    return {"title": "Start-up: a command in a fresh process", "rows": rows, "table": "\n".join(lines),
            "note": f"`python -m gsbfn ...`, wall time over {repeats} runs each after a warm-up run (the compiled "
                    "kernels loaded from numba's cache), `--out` a new directory each time; the modules from one "
                    "more run under `python -X importtime` (its timer slows imports), the heavy ones of "
                    + ", ".join(HEAVY_MODULES) + " with their cumulative import time"}


# ---------------------------------------------------------------------- a workflow's start
REPO = Path(__file__).resolve().parent.parent
# (label, arguments): the default target of config.yaml over the checkout's data/, and of the small configuration
WORKFLOW_STARTS = (("config.yaml over data/", ("--configfile", str(REPO / "config.yaml"), "--config",
                                               f"data_dir={REPO / 'data'}")),
                   ("the small configuration", ("--configfile", str(REPO / "configs" / "small.yaml"))))


def _cpu_of_children() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def workflow_start(quick: bool, repeats: int | None = None, starts: tuple = WORKFLOW_STARTS) -> dict:
    """What every test and every cluster job pays before its first job: `snakemake -n` (read the
    Snakefile, validate the configuration, build the DAG) in a directory of its own."""
    repeats = repeats or (1 if quick else 3)
    rows = []
    for label, args in starts:
        cpu, wall = [], []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                c0, t0 = _cpu_of_children(), time.perf_counter()
                subprocess.run([sys.executable, "-m", "snakemake", "-n", "-j1", "-s", str(REPO / "Snakefile"), "-d", tmp,
                                *args], cwd=REPO, capture_output=True, text=True, check=True)
                wall.append(time.perf_counter() - t0)
                cpu.append(_cpu_of_children() - c0)
        rows.append({"start": label, "args": " ".join(["snakemake -n -j1", *args]).replace(str(REPO) + "/", ""),
                     "repeats": repeats, "cpu_s": round(float(np.median(cpu)), 2), "min_cpu_s": round(min(cpu), 2),
                     "wall_s": round(float(np.median(wall)), 2)})
    lines = ["| dry run | CPU s, median (min) | wall s, median |", "|---|---|---|"]
    lines += [f"| `{r['args']}` ({r['start']}) | {r['cpu_s']:.2f} ({r['min_cpu_s']:.2f}) | {r['wall_s']:.2f} |"
              for r in rows]
    return {"title": "A workflow's start: Snakemake's dry run in a fresh directory", "rows": rows,
            "table": "\n".join(lines),
            "note": f"{repeats} runs each in a new working directory without results (config.yaml's reads the "
                    "checkout's data/, so its packed runs are not planned again); CPU: user + system seconds of "
                    "the process (less disturbed by other work than the wall time)"}


SECTIONS = (maze_step_cost, growth, training_run, humanoid_step_cost, humanoid_overhead, humanoid_training_run,
            startup, workflow_start)


# ---------------------------------------------------------------------- driver
def busy_cpus(seconds: float = 2.0) -> float | None:
    """CPUs' worth of work other processes did over the last `seconds` (Linux /proc/stat; None
    elsewhere). Unlike the load average, it does not lag behind work that just ended."""
    def sample():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]  # total, idle + iowait

    try:
        t0, i0 = sample()
        time.sleep(seconds)
        t1, i1 = sample()
    except (OSError, ValueError, IndexError):
        return None
    return (os.cpu_count() or 1) * (1.0 - (i1 - i0) / max(1, t1 - t0))


def machine() -> dict:
    import numba

    load = [round(v, 2) for v in os.getloadavg()]
    others = busy_cpus()
    # Before the benchmark starts: someone else's work.
    busy = others > 0.25 if others is not None else load[0] > 0.5
    return {"cpus": os.cpu_count(), "load_average_1_5_15": load,
            "busy_cpus_before": None if others is None else round(others, 2),
            "processor": platform.processor() or platform.machine(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__,
            "note": ("other jobs were running on the machine (load average above), so the times are inflated "
                     "and noisy; the minima are the least disturbed" if busy else
                     "the machine was otherwise idle when the benchmark started")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/bench.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks"), help="directory for results.json / results.md")
    ap.add_argument("--quick", action="store_true", help="fewer steps and trials (a rough look)")
    ap.add_argument("--only", nargs="*", choices=[f.__name__ for f in SECTIONS],
                    help="run only these sections; the others keep their results from DIR/results.json")
    args = ap.parse_args(argv)
    started = time.perf_counter()
    results = {"machine_at_start": machine(), "quick": args.quick, "sections": {}}
    old = args.out / "results.json"
    if args.only and old.exists():
        kept = json.loads(old.read_text())
        results["sections"] = {k: {**v, "machine_at_start": v.get("machine_at_start", kept["machine_at_start"])}
                               for k, v in kept["sections"].items() if k not in args.only}
    print(f"machine: {results['machine_at_start']}", flush=True)
    for section in SECTIONS:
        if args.only and section.__name__ not in args.only:
            continue
        t0 = time.perf_counter()
        res = section(args.quick)
        res["seconds"] = round(time.perf_counter() - t0, 1)
        res["machine_at_start"] = results["machine_at_start"]
        results["sections"][section.__name__] = res
        print(f"\n## {res['title']}\n\n{res['table']}\n{res.get('note', '')}\n", flush=True)
    results["load_average_at_end"] = [round(v, 2) for v in os.getloadavg()]
    results["seconds"] = round(time.perf_counter() - started, 1)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    m = results["machine_at_start"]
    section_minutes = sum(r.get("seconds", 0.0) for r in results["sections"].values()) / 60
    md = [f"# Benchmarks (`python benchmarks/bench.py{' --quick' if args.quick else ''}`)", "",
          f"{m['cpus']} CPUs, {m['processor']}; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}. "
          f"Load average at start {m['load_average_1_5_15']}, at end {results['load_average_at_end']}; "
          f"CPUs busy with other work in the 2 s before the start: {m.get('busy_cpus_before')}: "
          f"{m['note']}.", "", f"Reproduce: `python benchmarks/bench.py` (its sections took {section_minutes:.0f} minutes "
          "here; `--quick` is a rough look in a fraction of that). Times are µs per control step, learner "
          "and env together.", ""]
    for name in [f.__name__ for f in SECTIONS if f.__name__ in results["sections"]]:
        res = results["sections"][name]
        md += [f"## {res['title']}", "", res["table"], ""]
        m = res["machine_at_start"]
        if m is not results["machine_at_start"]:
            md += [f"(Measured in an earlier run: load average at start {m['load_average_1_5_15']}.)", ""]
        if res.get("note"):
            md += [res["note"] + ".", ""]
    (args.out / "results.md").write_text("\n".join(md))
    print(f"wrote {args.out / 'results.json'} and {args.out / 'results.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
