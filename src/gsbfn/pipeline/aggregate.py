"""Many runs of one task into a summary (per-seed numbers) and learning curves (seeds x trials)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.files import atomic_write_bytes, atomic_write_json, npz_bytes, read_trials_csv
from ..core.paper import PAPER_TRIAL
from ..core.provenance import distinct, environment
from ..core.results import tenth_size

CURVE_COLUMNS = ("return", "steps", "success", "n_actor", "n_critic", "elim_actor", "elim_critic",
                 "final_height", "max_height", "stage")


def load_run(run_dir: Path) -> tuple[dict, dict[str, np.ndarray]]:
    run_dir = Path(run_dir)
    run = json.loads((run_dir / "run.json").read_text())
    return run, read_trials_csv(run_dir / "trials.csv")


def aggregate(task: str, run_dirs: list[Path], out_summary: Path, out_curves: Path) -> dict:
    """summary.json: per method, per seed: success by each criterion, final unit counts, wall
    time; curves.npz: `{method}_{column}` arrays of shape (n_seeds, n_trials), `{method}_seeds`."""
    by_method: dict[str, list] = {}
    for d in sorted(run_dirs, key=str):
        run, trials = load_run(d)
        if run["task"] != task:
            raise ValueError(f"{d}: run of task {run['task']!r}, expected {task!r}")
        by_method.setdefault(run["method"], []).append((run, trials))

    summary = {"task": task, "methods": {},
               "code_revisions": sorted({r.get("code_revision", "unknown") for rs in by_method.values() for r, _ in rs}),
               "environments": distinct([environment(r) for rs in by_method.values() for r, _ in rs])}
    curves = {}
    for method, runs in sorted(by_method.items()):
        runs.sort(key=lambda rt: rt[0]["seed"])
        n_trials = {r["trials"] for r, _ in runs}
        if len(n_trials) != 1:
            raise ValueError(f"{task}/{method}: runs differ in trial count {sorted(n_trials)}")
        seeds = [r["seed"] for r, _ in runs]
        sm = [r["summary"] for r, _ in runs]
        tenth = tenth_size(runs[0][0]["trials"])
        entry = {
            "seeds": seeds,
            "trials": runs[0][0]["trials"],
            "criterion": runs[0][0]["success_criterion"],
            "success": [bool(s["success"]) for s in sm],
            "success_greedy_rollout": [bool(s["success_greedy_rollout"]) for s in sm],
            "success_final_trial": [bool(s["success_final_trial"]) for s in sm],
            "success_last_tenth": [bool(s["success_last_tenth"]) for s in sm],
            "success_rate_last_tenth": [s["success_rate_last_tenth"] for s in sm],
            "n_actor": [s["n_actor"] for s in sm],
            "n_critic": [s["n_critic"] for s in sm],
            "mean_return_last_tenth": [float(np.mean(t["return"][-tenth:])) for _, t in runs],
            "mean_steps_last_tenth": [float(np.mean(t["steps"][-tenth:])) for _, t in runs],
            "eliminations_actor": [int(np.sum(t["elim_actor"])) for _, t in runs],
            "eliminations_critic": [int(np.sum(t["elim_critic"])) for _, t in runs],
            "wall_time_s": [r["wall_time_s"] for r, _ in runs],
            "us_per_step": [r["us_per_step"] for r, _ in runs],
            "total_steps": [s["total_steps"] for s in sm],
        }
        if "stage" in runs[0][1]:
            entry["first_stage_trial"] = {
                str(k): [_first(t["stage"] == k) for _, t in runs] for k in (1, 2, 3)}
        if task in PAPER_TRIAL:
            k = PAPER_TRIAL[task]
            entry["paper_trial"] = k
            entry["n_actor_at_paper_trial"] = [int(t["n_actor"][k - 1]) if len(t["n_actor"]) >= k else None
                                               for _, t in runs]
            entry["n_critic_at_paper_trial"] = [int(t["n_critic"][k - 1]) if len(t["n_critic"]) >= k else None
                                                for _, t in runs]
        entry["run_dirs"] = [str(Path(d)) for d in _dirs_in_seed_order(run_dirs, method, seeds)]
        summary["methods"][method] = entry
        curves[f"{method}_seeds"] = np.array(seeds)
        for col in (c for c in CURVE_COLUMNS if c in runs[0][1]):
            curves[f"{method}_{col}"] = np.stack([np.asarray(t[col], dtype=np.float64) for _, t in runs])
    atomic_write_bytes(out_curves, npz_bytes(curves))
    atomic_write_json(out_summary, summary)
    return summary


def _first(mask: np.ndarray) -> int | None:
    """The 1-based trial of the first True, or None."""
    hits = np.flatnonzero(mask)
    return int(hits[0]) + 1 if len(hits) else None


def _dirs_in_seed_order(run_dirs, method, seeds):
    found = {}
    for d in run_dirs:
        run = json.loads((Path(d) / "run.json").read_text())
        if run["method"] == method:
            found[run["seed"]] = d
    return [found[s] for s in seeds]
