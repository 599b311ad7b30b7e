"""One training run: the run spec, its task and agent; trial after trial (checkpointed), then
an evaluation, and the run's output files."""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import config as C
from ..core.files import atomic_write_bytes, atomic_write_json, npz_bytes, rows_csv_bytes
from ..core.results import last_tenth
from ..learner.agent import ActorCritic
from .folder import CHECKPOINT, RunFolder, Sittings, provenance
from .progress import is_terminal, progress_bar
from .spec import GYM, SUCCESS_KEYS, RunSpec
from .trial import GRID_PLACED, compile_notice, start_learning, trial_columns, unit_events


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
    timeline: list = field(default_factory=list)  # (trial, global step, seconds so far) at progress lines

    def add(self, trial: int, res, row: dict, spec: RunSpec):
        """A finished trial (run.trial's result and row): its row, its events at their global
        steps, its motion if it is kept (keep_motion_reason), and the latest trial's motion."""
        stride = spec.frame_stride
        self.rows.append(row)
        self.events.extend((trial, self.global_step + t, *ev) for t, *ev in res.events)
        reason = keep_motion_reason(spec.task, trial, row, self.seen, spec.path_every)
        if reason is not None:
            self.motions[trial] = (reason, res.path[::stride].copy(), res.rewards.copy())
        self.latest = (trial, res.path[::stride].copy(), res.rewards.copy())
        self.global_step += res.steps

    def kept_motions(self) -> dict:
        """The kept motions with the last trial's added (a copy: the checkpoint's history stays as it was)."""
        motions = dict(self.motions)
        if self.latest is not None:
            last, path, rewards = self.latest
            motions[last] = (motions[last][0] + ", last" if last in motions else "last", path, rewards)
        return motions


# Fields of the run spec that do not change what is learned: a checkpoint made under other
# values of these is still resumed (the budget too, so that a finished run can be extended).
NOT_LEARNING = ("trials", "env_steps", "checkpoint_every", "progress_every", "path_every", "frame_stride",
                "eval_episodes", "eval_seed")
KEY_FORMAT = 2  # (1: keyed on the raw configuration section; such a checkpoint is not resumed)


def plain(value):
    """A spec's value as JSON: dataclasses as their fields, tuples and arrays as lists."""
    if dataclasses.is_dataclass(value):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def resume_key(spec: RunSpec) -> str:
    """What identifies a run's checkpoint: every field of its spec (the env, the calibration and
    the grid included) but the configuration's record, whose other sections the run does not read."""
    fields = {f.name: plain(getattr(spec, f.name)) for f in dataclasses.fields(spec) if f.name != "configuration"}
    return C.canonical({"key_format": KEY_FORMAT, "spec": fields})


def _learning_part(key: str) -> dict:
    d = json.loads(key)
    d["spec"] = {k: v for k, v in d["spec"].items() if k not in NOT_LEARNING}
    return d


def checkpoint_state(key: str, trial: int, agent: ActorCritic, rng: np.random.Generator, hist: History,
                     env_rng: dict | None = None) -> dict:
    state = {"key": key, "trial": trial, "agent": agent.state_dict(), "rng": rng.bit_generator.state,
             "history": hist}
    if env_rng is not None:  # a Gymnasium env draws its start states from its own generator
        state["env_rng"] = env_rng
    return state


def resumes(key: str, spec: RunSpec):
    """Whether a checkpoint's state resumes this run: made by the same learning configuration (see
    NOT_LEARNING) and not beyond the run's budget (trials or env steps). Trials recorded before
    follow the recording settings of the run that made the checkpoint."""
    def check(state: dict) -> bool:
        beyond = (state["history"].global_step > spec.env_steps if spec.env_steps is not None
                  else state["trial"] > spec.trials)
        return _learning_part(state["key"]) == _learning_part(key) and not beyond
    return check


def trials_csv_bytes(task: str, rows: list[dict]) -> bytes:
    """trials.csv: one row per trial (run.trial's rows), floats as their repr (exact)."""
    return rows_csv_bytes(rows, trial_columns(task))


def train(spec: RunSpec, out: Path, progress=sys.stderr, record: bool = True) -> dict:
    """Train the run of `spec` (spec.make_run_spec) and write trials.csv, network.npz, motions.npz,
    recording.rrd and run.json into `out`, all at the end and each atomically (run.json last).
    Every spec.checkpoint_every trials the whole state goes to out/checkpoint.pkl; the same command
    run again after a kill resumes from it and gives the same files as an uninterrupted run.
    A spec of task "gym" trains on its Gymnasium env for spec.env_steps env steps."""
    task, method, seed = spec.task, spec.method, spec.seed
    env_id = spec.env.env_id if task == GYM else None
    every_ckpt, every_line = spec.checkpoint_every, spec.progress_every
    label = f"{env_id if task == GYM else task}/{method}/seed{seed}"
    clock = Sittings()  # (this sitting from its start: the compile and the calibration count)
    folder = RunFolder(out, OUTPUTS)
    out = folder.path

    run = start_learning(spec)
    tk, agent, rng = run.task, run.agent, run.rng
    env = tk.env
    stride = spec.frame_stride
    key = resume_key(spec)
    hist, start = History(), 1
    if spec.grid is not None:
        hist.events = unit_events(agent, 1, 0, GRID_PLACED)
    state = folder.checkpoint(resumes(key, spec))
    if state is not None:
        agent.load_state_dict(state["agent"])
        rng.bit_generator.state = state["rng"]
        if "env_rng" in state:
            env.set_rng_state(state["env_rng"])
        hist, start = state["history"], state["trial"] + 1
        if "wall_s" not in vars(hist):  # (the class default would read as 0 s)
            hist.wall_s = None
        if "timeline" not in vars(hist):  # a checkpoint from before the timeline was kept
            hist.timeline = []
        if progress is not None:
            print(f"[{label}] resuming after trial {state['trial']} from {CHECKPOINT}", file=progress, flush=True)
    clock.earlier_s = hist.wall_s
    elapsed = clock.elapsed
    env_rng = env.rng_state if task == GYM else (lambda: None)

    trial = start - 1
    notice = compile_notice(spec)
    if notice is not None and progress is not None:
        print(f"[{label}] {notice}", file=progress, flush=True)
    bar = None  # a terminal gets a bar of the trials (of env steps on a Gymnasium env); a log, lines
    if progress is not None and is_terminal(progress):
        total, done_before = (spec.trials, trial) if spec.env_steps is None else (spec.env_steps, hist.global_step)
        bar = progress_bar(total, "trial" if spec.env_steps is None else "step", progress, done_before,
                           f"[{label}]")
    try:
        while not spec.finished(trial, hist.global_step):
            trial += 1
            res, row = run.trial(trial, hist.global_step)
            hist.add(trial, res, row, spec)
            done = spec.finished(trial, hist.global_step)
            if bar is not None:
                bar.update(1 if spec.env_steps is None else res.steps)
            if trial % every_line == 0 or done:
                hist.timeline.append((trial, hist.global_step, elapsed()))
                recent = hist.rows[-every_line:]
                rate = sum(r["success"] for r in recent) / len(recent)
                mean_ret = sum(r["return"] for r in recent) / len(recent)
                recent_text = (f"return (last {len(recent)}) {mean_ret:.4g}, success rate {rate:.2f}, "
                               f"units actor {agent.actor.n} critic {agent.critic.n}")
                if bar is not None:
                    bar.set_postfix_str(recent_text)
                elif progress is not None:
                    print(f"[{label}] trial {trial}{'' if spec.trials is None else f'/{spec.trials}'}, "
                          f"{hist.global_step} steps: steps {res.steps}, {recent_text}", file=progress, flush=True)
            # A trial cut by a budget of env steps is not checkpointed: a larger budget replays it whole.
            cut = spec.env_steps is not None and done and not (res.terminated or res.steps == env.max_episode_steps)
            if (trial % every_ckpt == 0 or done) and not cut:
                hist.wall_s = elapsed()
                folder.save_checkpoint(checkpoint_state(key, trial, agent, rng, hist, env_rng()))
    finally:
        if bar is not None:
            bar.close()

    evaluation = run.evaluate()
    greedy = evaluation[0]
    motions = hist.kept_motions()  # (the last trial's too)
    rows = hist.rows
    tenth = last_tenth(rows)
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
    if spec.eval_seed is not None:
        summary.update(trials=len(rows), eval_returns=[e.ret for e in evaluation],
                       eval_steps=[e.steps for e in evaluation],
                       eval_return=float(np.mean([e.ret for e in evaluation])))
    criterion = spec.success_criterion
    summary["success"] = summary[SUCCESS_KEYS[criterion]]

    atomic_write_bytes(out / "trials.csv", trials_csv_bytes(task, rows))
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
        from .recording import write_recording  # Rerun: imported when a run is recorded

        write_recording(task, method, seed, env, hist.rows, hist.events, motions, greedy, stride,
                        out / "recording.rrd")

    run = {
        "task": task, "method": method, "seed": seed, "trials": spec.trials,
        "summary": summary, "success_criterion": criterion,
        "config": json.loads(spec.configuration),
        # (machine: this sitting's CPU and SIMD levels; the numpy reference's last bits follow them)
        **provenance(),
        "resumed_from_trial": None if state is None else state["trial"],
        # The whole run's (every sitting's) time; us_per_step divides it by all the run's steps.
        **clock.timing(hist.global_step),
        # (trial, env steps, seconds of the run so far) at each progress line: time to a threshold.
        "timeline": [[t, n, None if sec is None else round(sec, 3)] for t, n, sec in hist.timeline],
    }
    if task == GYM:
        run.update(env=env_id, env_steps=spec.env_steps, calibration=spec.calibration.as_dict(),
                   shape=list(spec.network.shape), reward_gain=spec.reward_gain, u_max=list(spec.u_max))
    atomic_write_json(out / "run.json", run)
    return run
