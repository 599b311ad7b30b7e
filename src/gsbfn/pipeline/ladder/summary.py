"""The ladder's runs into one summary (per rung, per method, per seed) and learning curves.

The runs are found by the layout rules/ladder.smk writes under one root:
  {root}/{rung}/random.json                        the random policy's returns
  {root}/{rung}/idle.json                          the do-nothing policy's (the action box's centre)
  {root}/{rung}/{method}/tuning.json               the tuning grid's table (gsbfn ladder select)
  {root}/{rung}/{method}/seed{N}/run.json, trials.csv   the evaluation runs (a, ae, grid)
  {root}/{rung}/ppo/seed{N}/run.json, episodes.csv      our PPO
(a .csv may be stored compressed, as data/ stores it: .csv.xz). Arrays in, numbers out: the intervals and verdicts are
the report's (report.py).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...core import config as C
from ...core.files import atomic_write_bytes, atomic_write_json, npz_bytes, read_trials_csv
from ...core.provenance import distinct, environment
from ...core.results import tenth_size

CURVE_BINS = 50
"""Learning curves: the mean return of the episodes ending in each fiftieth of the budget."""
THRESHOLD_WINDOW = 10
"""A run reaches a rung's threshold at the first episode whose last 10 training episodes average it."""


def _read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def first_reaching(returns: np.ndarray, ends: np.ndarray, threshold: float | None) -> tuple[int | None, int | None]:
    """(episode, env steps at its end) of the first episode at which the mean return of the last
    THRESHOLD_WINDOW episodes (fewer at the start) is at least `threshold`; (None, None) if never."""
    if threshold is None or len(returns) == 0:
        return None, None
    c = np.cumsum(returns)
    n = np.arange(1, len(returns) + 1)
    w = np.minimum(n, THRESHOLD_WINDOW)
    mean = (c - np.concatenate([np.zeros(THRESHOLD_WINDOW), c[:-THRESHOLD_WINDOW]])[: len(c)]) / w
    hits = np.flatnonzero(mean >= threshold)
    if not len(hits):
        return None, None
    return int(hits[0]) + 1, int(ends[hits[0]])


def seconds_at(timeline: list, episode: int | None) -> float | None:
    """Seconds of training when `episode` ended, interpolated in the run's timeline of (episode,
    env steps, seconds) points (None where the timeline has no time)."""
    pts = [(0, 0.0)] + [(int(t), float(s)) for t, _, s in timeline if s is not None]
    if episode is None or len(pts) < 2:
        return None
    ep, sec = zip(*pts)
    return float(np.interp(episode, ep, sec))


def binned(ends: np.ndarray, values: np.ndarray, budget: int, last: bool = False) -> np.ndarray:
    """values at the episodes' ends, per CURVE_BINS-th of the budget: the mean of those ending in
    each bin (last: the last one), carried forward over a bin without one (nan before the first)."""
    edges = np.linspace(0, budget, CURVE_BINS + 1)
    idx = np.clip(np.searchsorted(edges, ends, side="left") - 1, 0, CURVE_BINS - 1)
    out = np.full(CURVE_BINS, np.nan)
    for b in range(CURVE_BINS):
        sel = values[idx == b]
        if len(sel):
            out[b] = sel[-1] if last else sel.mean()
        elif b:
            out[b] = out[b - 1]
    return out


def _gsbfn_method(root: Path, rung: dict, method: str, seeds: list[int]) -> tuple[dict, dict, list]:
    entry = {k: [] for k in ("seeds", "final_return", "n_actor", "n_critic", "episodes", "env_steps",
                             "train_seconds", "us_per_step", "threshold_episode", "threshold_steps",
                             "threshold_seconds", "mean_return_last_tenth", "alloc_actor", "elim_actor")}
    curves = {"return": [], "n_actor": []}
    runs = []
    for seed in seeds:
        d = root / rung["env"] / method / f"seed{seed}"
        run, t = _read_json(d / "run.json"), read_trials_csv(d / "trials.csv")
        if run.get("env") != rung["env"] or run["method"] != method or run["seed"] != seed:
            raise ValueError(f"{d}: a run of {run.get('env')}/{run['method']}/seed{run['seed']}")
        runs.append(run)
        s = run["summary"]
        ends = np.cumsum(t["steps"])
        ep, at = first_reaching(t["return"], ends, rung.get("threshold"))
        train_s = run["timeline"][-1][2] if run["timeline"] else None
        tenth = tenth_size(len(t["return"]))
        for key, val in (("seeds", seed), ("final_return", s["eval_return"]), ("n_actor", s["n_actor"]),
                         ("n_critic", s["n_critic"]), ("episodes", len(t["return"])), ("env_steps", s["total_steps"]),
                         ("train_seconds", train_s),
                         ("us_per_step", None if train_s is None else 1e6 * train_s / s["total_steps"]),
                         ("threshold_episode", ep), ("threshold_steps", at),
                         ("threshold_seconds", seconds_at(run["timeline"], ep)),
                         ("mean_return_last_tenth", float(np.mean(t["return"][-tenth:]))),
                         ("alloc_actor", int(t["alloc_actor"].sum())), ("elim_actor", int(t["elim_actor"].sum()))):
            entry[key].append(val)
        curves["return"].append(binned(ends, t["return"], rung["budget"]))
        curves["n_actor"].append(binned(ends, t["n_actor"].astype(float), rung["budget"], last=True))
    entry["values"] = C.grid_values(runs[0]["config"])
    entry["shape"] = runs[0]["shape"]
    entry["reward_gain"] = runs[0]["reward_gain"]
    return entry, curves, runs


def _ppo(root: Path, rung: dict, seeds: list[int]) -> tuple[dict, dict, list]:
    entry = {k: [] for k in ("seeds", "final_return", "episodes", "env_steps", "train_seconds", "us_per_step",
                             "threshold_episode", "threshold_steps", "threshold_seconds", "mean_return_last_tenth")}
    curves = {"return": []}
    runs = []
    for seed in seeds:
        d = root / rung["env"] / "ppo" / f"seed{seed}"
        run, t = _read_json(d / "run.json"), read_trials_csv(d / "episodes.csv")
        if run.get("env") != rung["env"] or run["seed"] != seed:
            raise ValueError(f"{d}: a PPO run of {run.get('env')}/seed{run['seed']}")
        runs.append(run)
        # (the envs of a rollout are stepped in turn: each episode's own end, in env steps of the run)
        ends = np.asarray(t["env_steps"])
        ep, at = first_reaching(t["return"], ends, rung.get("threshold"))
        tenth = tenth_size(len(t["return"]))
        train_s = run["learn_time_s"]
        for key, val in (("seeds", seed), ("final_return", run["evaluation"]["mean_return"]),
                         ("episodes", len(t["return"])), ("env_steps", run["env_steps"]), ("train_seconds", train_s),
                         ("us_per_step", 1e6 * train_s / run["env_steps"]), ("threshold_episode", ep),
                         ("threshold_steps", at), ("threshold_seconds", seconds_at(run["timeline"], ep)),
                         ("mean_return_last_tenth", float(np.mean(t["return"][-tenth:])))):
            entry[key].append(val)
        curves["return"].append(binned(ends, t["return"], rung["budget"]))
    entry["hyperparameters"] = runs[0]["spec"]["source"]
    return entry, curves, runs


def _check_selected(table: dict, runs: list[dict], where: Path, ignore: tuple = ()):
    """Every evaluation run ran the cell its tuning table selects (a run trained before its rung's
    tuning runs were trained again would not: the pipeline does not retrain it by itself), on the
    grid's keys less `ignore` (those a run changes on purpose: the ablation's factors)."""
    chosen = {k: v for k, v in next(c for c in table["cells"] if c["cell"] == table["selected"])["values"].items()
              if k not in ignore}
    for run in runs:
        if {k: v for k, v in C.grid_values(run["config"]).items() if k not in ignore} != chosen:
            raise ValueError(f"{where}/seed{run['seed']}: trained with {C.grid_values(run['config'])}, but the tuning "
                             f"selects {table['selected']} ({chosen}): train it again (delete its folder under "
                             "results/ and data/)")


def tuning_runs(root: Path, envs: list[str]) -> list[dict]:
    """The tuning runs' records ({root}/{rung}/tuning/{method}/{cell}/seed{N}/run.json): the page
    names the code revisions of every run behind it, theirs too."""
    return [_read_json(p) for env in envs for p in sorted((Path(root) / env / "tuning").glob("*/*/seed*/run.json"))]


def aggregate(cfg: dict, root: Path, out_summary: Path, out_curves: Path) -> dict:
    """summary.json: per rung (in ladder.rungs' order), the random policy, the calibration, and per
    method the per-seed numbers and the tuning table; curves.npz: `{rung}__{method}__{return|n_actor}`
    of shape (seeds, CURVE_BINS) and `{rung}__steps`, the bins' right edges in env steps."""
    root = Path(root)
    lad = cfg["ladder"]
    seeds = C.seeds({"first_seed": cfg["first_seed"], "seeds": lad["seeds"]})
    ppo_seeds = seeds[: lad["ppo_seeds"]]
    rungs, curves, all_runs = [], {}, []
    for r in lad["rungs"]:
        rung = C.ladder_rung(cfg, r["env"])
        rand = _read_json(root / rung["env"] / "random.json")
        idle = _read_json(root / rung["env"] / "idle.json")
        out = {k: rung[k] for k in ("env", "dim", "budget", "tuning_budget", "anchors")}
        out.update(threshold=rung.get("threshold"), threshold_from=rung.get("threshold_from", ""),
                   extra=rung.get("extra"), random={"mean_return": rand["mean_return"], "episodes": rand["episodes"],
                                                    "returns": rand["returns"]},
                   idle={"mean_return": idle["mean_return"], "episodes": idle["episodes"], "returns": idle["returns"]},
                   methods={}, tuning={})
        curves[f"{rung['env']}__steps"] = np.linspace(0, rung["budget"], CURVE_BINS + 1)[1:]
        for m in C.ladder_methods(cfg, rung):
            entry, cv, runs = _gsbfn_method(root, rung, m, C.ladder_seeds(cfg, rung))
            out["methods"][m] = entry
            out["tuning"][m] = _read_json(root / rung["env"] / m / "tuning.json")
            _check_selected(out["tuning"][m], runs, root / rung["env"] / m)
            for k, v in cv.items():
                curves[f"{rung['env']}__{m}__{k}"] = np.array(v)
            all_runs += runs
            out.setdefault("calibration", {k: runs[0]["calibration"][k] for k in ("episodes", "spread", "reward_rms")})
        if ppo_seeds:
            entry, cv, runs = _ppo(root, rung, ppo_seeds)
            out["methods"]["ppo"] = entry
            curves[f"{rung['env']}__ppo__return"] = np.array(cv["return"])
            all_runs += runs
        rungs.append(out)
    summary = {"rungs": rungs, "seeds": seeds, "tuning_seeds": lad["tuning"]["seeds"],
               "tuning_grid": [list(a) for a in C.grid_axes(lad["tuning"]["grid"])], "learns": lad["learns"],
               "evaluation": lad["learner"]["evaluation"],
               "code_revisions": sorted({r.get("code_revision", "unknown")
                                         for r in all_runs + tuning_runs(root, [r["env"] for r in rungs])}),
               "environments": distinct([environment(r) for r in all_runs if "machine" in r and isinstance(r["machine"], dict)])}
    atomic_write_bytes(out_curves, npz_bytes(curves))
    atomic_write_json(out_summary, summary)
    return summary
