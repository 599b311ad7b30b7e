"""The reward-only check of the positive control: no policy is learned. CMA-ES (the `cma`
package) searches an open-loop plan of joint-velocity commands from the sitting start that
maximizes a reading's undiscounted return, on the very env of the GSBFN runs. If it finds a
stand-up, the reward asks for one that a search can find, and a learner that never stands fails
on its own account; if it does not, the report says so beside the scripted stand-up.

The plan: K keyframes of the three joint angles (hip, knee, ankle; both legs alike, as the env's
action is), offsets from the sitting posture at the times horizon_s * k / K (k = 1..K), linear in
between and held after the last; the action of each control step is the path's increment over
that step, clipped to the env's bound (as `env.stand_up_actions` turns its keyframes into actions).
The scripted stand-up is a path of this kind (keyframes at other times), so the family holds a
stand-up; nothing of the script is given to the search, which starts from sitting (all offsets 0).

A run checkpoints after every generation that crosses a multiple of `checkpoint_every` env steps
(the search's state and numpy's generator, which cma draws from); the same call after a kill
resumes there and writes the same files. Needs only `cma` (no torch).
"""

from __future__ import annotations

import pickle
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ...core.files import atomic_write_bytes, atomic_write_json, npz_bytes, rows_csv_bytes
from ...core.provenance import cpu_label
from ...run.folder import CHECKPOINT, RunFolder, Sittings, provenance
from ...run.spec import humanoid_params
from ...run.trial import task_env
from .episodes import HumanoidEpisodeLog, Tally
from .spec import ControlSpec
from .summary import EPISODE_COLUMNS, training_summary

OUTPUTS = ("episodes.csv", "evaluation.json", "evaluation.npz", "plan.json", "run.json")


def keyframe_times(hyper: dict) -> np.ndarray:
    """0 and the K keyframe times [s]."""
    return np.linspace(0.0, float(hyper["horizon_s"]), int(hyper["keyframes"]) + 1)


def plan_actions(x: np.ndarray, params, hyper: dict) -> np.ndarray:
    """The actions (n_steps, 3) of the plan x (K x 3 joint-angle offsets [rad], row-major)."""
    n = int(round(params.t_total / params.dt))
    t = np.arange(n + 1) * params.dt
    key = np.vstack([np.zeros(3), np.asarray(x, dtype=np.float64).reshape(-1, 3)])
    tk = keyframe_times(hyper)
    path = np.stack([np.interp(t, tk, key[:, j]) for j in range(3)], axis=1)  # held after the last keyframe
    du = np.diff(path, axis=0)  # rad per control step
    if params.u_max_per == "second":
        du = du / params.dt
    return np.clip(du, -params.u_max, params.u_max)


class _Trials:
    """The env of the runs with the episode log of the learners' runs: each plan tried is one
    episode (one row of episodes.csv)."""

    def __init__(self, spec: ControlSpec):
        self.params = humanoid_params(spec.as_dict()["humanoid"])
        self.hyper = spec.params
        self.tally = Tally()
        self.log = HumanoidEpisodeLog(task_env("humanoid", self.params), spec.humanoid["env"]["rise_height"],
                                      self.tally)

    def run(self, x: np.ndarray, trajectory: bool = False):
        """The plan's trial from the sitting start: its undiscounted return (and its breast
        height, reward, action and pitch per step)."""
        self.log.reset()
        traj: dict = {"y": [], "reward": [], "action": [], "pitch": []}
        ret = 0.0
        for u in plan_actions(x, self.params, self.hyper):
            _, r, terminated, truncated, info = self.log.step(u)
            ret += r
            if trajectory:
                for k, v in (("y", info["y"]), ("reward", r), ("action", u), ("pitch", info["pitch"])):
                    traj[k].append(v)
            if terminated or truncated:
                break
        return ret, {k: np.array(v) for k, v in traj.items()}


def _state(es, trials: _Trials, key: str, wall_s: float, timeline: list, generations: int) -> dict:
    return {"key": key, "es": pickle.dumps(es, protocol=pickle.HIGHEST_PROTOCOL),
            "numpy_random": np.random.get_state(), "rows": list(trials.tally.rows),
            "env_steps": trials.tally.env_steps, "wall_s": wall_s, "timeline": list(timeline),
            "generations": generations}


def train_open_loop(spec: ControlSpec, out: Path, progress=sys.stderr) -> dict:
    """Search one (reading, seed) run of `spec` (spec.run_spec with learner `cma`) and write into
    `out` episodes.csv (every plan tried), evaluation.json and .npz (the best plan's trial),
    plan.json (its keyframes) and run.json last, each atomically. The search stops at the end of
    the generation that reaches `env_steps`, or earlier where CMA-ES itself stops (its reason is
    in run.json)."""
    import cma

    clock = Sittings()
    folder = RunFolder(out, OUTPUTS)
    out = folder.path
    hyper, budget, key = spec.params, spec.env_steps, spec.key
    tag = f"[{spec.label}/seed{spec.seed}]"
    trials = _Trials(spec)
    dim = 3 * int(hyper["keyframes"])

    state = folder.checkpoint(lambda state: state["key"] == key)
    if state is None:
        es = cma.CMAEvolutionStrategy(np.zeros(dim), float(hyper["sigma0"]),
                                      {"seed": spec.seed, "popsize": int(hyper["popsize"]), "verbose": -9})
        earlier_s, timeline, generations = 0.0, [], 0
    else:
        es = pickle.loads(state["es"])
        np.random.set_state(state["numpy_random"])
        trials.tally.rows, trials.tally.env_steps = list(state["rows"]), state["env_steps"]
        earlier_s, timeline, generations = state["wall_s"], list(state["timeline"]), state["generations"]
        if progress is not None:
            print(f"{tag} resuming after generation {generations} (env step {trials.tally.env_steps}) from "
                  f"{CHECKPOINT}", file=progress, flush=True)
    resumed_from = None if state is None else state["env_steps"]
    clock.earlier_s = earlier_s
    elapsed = clock.elapsed

    every = spec.checkpoint_every
    while trials.tally.env_steps < budget and not es.stop():
        before = trials.tally.env_steps
        X = es.ask()
        es.tell(X, [-trials.run(x)[0] for x in X])  # cma minimizes: the negated return
        generations += 1
        timeline.append([len(trials.tally.rows), trials.tally.env_steps, round(elapsed(), 3)])
        if before // every != trials.tally.env_steps // every:
            folder.save_checkpoint(_state(es, trials, key, elapsed(), timeline, generations))
            if progress is not None:
                rows = trials.tally.rows[-50:]
                print(f"{tag} env steps {trials.tally.env_steps}/{budget}: generation {generations}, best return "
                      f"{-es.result.fbest:.4g}; last {len(rows)} trials: stood {sum(r['success'] for r in rows)}, "
                      f"max height {max(r['max_height'] for r in rows):.3f} m; "
                      f"{1e6 * elapsed() / max(1, trials.tally.env_steps):.0f} us/step", file=progress, flush=True)
    folder.save_checkpoint(_state(es, trials, key, elapsed(), timeline, generations))
    stop = {k: (float(v) if isinstance(v, (int, float, np.floating)) else str(v)) for k, v in es.stop().items()}
    learn_s, steps, rows = elapsed(), trials.tally.env_steps, list(trials.tally.rows)

    best = np.asarray(es.result.xbest, dtype=np.float64)
    ret, traj = trials.run(best, trajectory=True)
    row = trials.tally.rows[-1]
    evaluation = {k: row[k] for k in ("steps", "return", "success", "fell", "max_height", "final_height",
                                      "final_pitch", "stage")}
    evaluation["success"], evaluation["fell"] = bool(evaluation["success"]), bool(evaluation["fell"])
    if progress is not None:
        print(f"{tag} best plan: return {ret:.6g}, stands {evaluation['success']}, max height "
              f"{evaluation['max_height']:.3f} m, stage {evaluation['stage']}", file=progress, flush=True)
    offsets = best.reshape(-1, 3)
    plan = {"times_s": keyframe_times(hyper)[1:].tolist(), "joints": ["hip", "knee", "ankle"],
            "offsets_rad": offsets.tolist(), "offsets_deg": np.degrees(offsets).tolist(),
            "about": "joint-angle offsets from the sitting posture at each time; linear in between, held after"}

    atomic_write_bytes(out / "episodes.csv", rows_csv_bytes(rows, EPISODE_COLUMNS))
    atomic_write_json(out / "evaluation.json", evaluation)
    atomic_write_bytes(out / "evaluation.npz", npz_bytes(traj))
    atomic_write_json(out / "plan.json", plan)
    run = {
        "algorithm": "cma", "seed": spec.seed, "reading": spec.reading, "spec": spec.as_dict(),
        "env_steps": steps, "episodes": len(rows), "generations": generations, "stop": stop,
        "evaluation": evaluation, "training": training_summary(rows), "timeline": timeline,
        **provenance({"cma": version("cma")}, cpu_label), "resumed_from_env_step": resumed_from,
        **clock.timing(steps, learn_s),
    }
    atomic_write_json(out / "run.json", run)
    return run

