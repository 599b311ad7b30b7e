"""paper_report/ladder.md and figures/ladder.png from the ladder's summary (summary.py), with the
project's own maze and humanoid as rungs from their main runs' summaries. Every number is computed
here from those files; only the prose around the numbers is fixed text."""

from __future__ import annotations

import itertools
import json
import os
import warnings
from pathlib import Path

import numpy as np

from ...core.config import ELIMINATION_KEYS, LADDER_GRID_IGNORES
from ...core.files import read_trials_csv
from ..data import made_by
from ..kit import METHOD_LABEL, duration, wilson_bracket, write_page
from ...core.provenance import describe
from ...core.stats import Estimate, difference_interval, mean_interval, success_interval, verdict

NAMES = {**METHOD_LABEL, "ppo": "our PPO"}
GSBFN = ("a", "ae", "grid")
PROJECT_DIMS = {"maze": 2, "humanoid": 8}
PROJECT_NAMES = {"maze": "the maze (Sec. 4.1)", "humanoid": "the humanoid (Sec. 4.2)"}


def _n(v: float | None) -> str:
    """A return or a count, to the digits it deserves."""
    if v is None or not np.isfinite(v):
        return "–"
    a = abs(v)
    return f"{v:.0f}" if a >= 100 else (f"{v:.1f}" if a >= 10 else f"{v:.2f}")


def _est(e: Estimate) -> str:
    return f"{_n(e.value)} [{_n(e.low)}, {_n(e.high)}]"



def _median(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(np.median(xs)) if xs else None


def reference(rung: dict) -> tuple[float, str]:
    """The best published anchor or our PPO's mean final return, whichever is higher, and what it is."""
    cands = [(a["score"], f"{a['algorithm']} ({a.get('source', 'published')})") for a in rung["anchors"]]
    if "ppo" in rung["methods"]:
        cands.append((float(np.mean(rung["methods"]["ppo"]["final_return"])), "our PPO's mean"))
    if not cands:
        return float("nan"), "none"
    return max(cands, key=lambda c: c[0])


BASELINE_NAMES = {"random": "the random policy", "idle": "the do-nothing policy"}


def baseline(rung: dict) -> tuple[str, np.ndarray]:
    """The policy that "learns" must beat: the better (by mean return) of the random policy and the
    do-nothing policy (the action box's centre at every step), and its returns."""
    cands = [(k, np.asarray(rung[k]["returns"], dtype=float)) for k in ("random", "idle") if k in rung]
    return max(cands, key=lambda c: c[1].mean())


def learns(rung: dict, method: str, margin: float, seed: int = 0) -> dict:
    """The stated test: the lower end of the 95 % interval of (mean final return - the baseline's
    mean) lies above margin x (reference - the baseline's mean), the baseline the better of the
    random and the do-nothing policy (baseline()): over the runs alone for the do-nothing policy
    (its mean over the runs' own evaluation episodes is a constant), over the runs and the random
    policy's episodes for the random policy."""
    ref, _ = reference(rung)
    which, base = baseline(rung)
    final = np.asarray(rung["methods"][method]["final_return"], dtype=float)
    # The do-nothing policy is deterministic and played on the very episodes of each run's final return:
    # its mean there is a constant, not a sample, so only the runs are resampled. The random policy's
    # episodes are a sample of their own (other actions), resampled beside the runs.
    gain = (mean_interval(final - base.mean(), seed=seed) if which == "idle"
            else difference_interval(final, base, seed=seed))
    need = margin * (ref - base.mean())
    ok = bool(np.isfinite(need) and need > 0 and gain.low > need)
    return {"gain": gain, "need": need, "learns": ok, "baseline": which,
            "fraction": (final.mean() - base.mean()) / (ref - base.mean()) if ref > base.mean() else float("nan")}


def _rows_by_dim(summary: dict) -> list[dict]:
    return sorted(summary["rungs"], key=lambda r: (r["dim"], r["budget"]))


# A rung's bootstrap intervals are drawn with its row's index as the seed, so that a number quoted in
# two places (ladder.md, the main report's headline and section) is one interval, not two draws.
def _rung_and_seed(summary: dict, env: str) -> tuple[dict, int]:
    return next((r, i) for i, r in enumerate(_rows_by_dim(summary)) if r["env"] == env)


def final_return_interval(summary: dict, env: str, method: str) -> Estimate:
    r, seed = _rung_and_seed(summary, env)
    return mean_interval(r["methods"][method]["final_return"], seed=seed)


def ae_minus_a(summary: dict, env: str) -> Estimate:
    r, seed = _rung_and_seed(summary, env)
    return difference_interval(r["methods"]["ae"]["final_return"], r["methods"]["a"]["final_return"], seed=seed)


# ---------------------------------------------------------------------- tables
def returns_table(summary: dict) -> list[str]:
    L = ["| rung | state dim | budget (env steps) | random policy | do-nothing policy | A-GSBFN | AE-GSBFN | fixed grid | "
         "our PPO | RL Zoo (best published) | AE − A | verdict |", "|---" * 12 + "|"]
    _, verdicts = learns_table(summary)
    for r in _rows_by_dim(summary):
        m = r["methods"]
        cell = {k: (f"{_est(final_return_interval(summary, r['env'], k))} ({len(m[k]['seeds'])})" if k in m else "–")
                for k in ("a", "ae", "grid", "ppo")}
        zoo = max(r["anchors"], key=lambda a: a["score"]) if r["anchors"] else None
        zoo_s = f"{_n(zoo['score'])} ({zoo['algorithm']}, {zoo.get('steps', '?'):,} steps)" if zoo and "steps" in zoo \
            else (f"{_n(zoo['score'])} ({zoo['algorithm']})" if zoo else "–")
        if "a" in m and "ae" in m:
            d = ae_minus_a(summary, r["env"])
            diff, v = _est(d), f"**{rung_verdict(r['env'], d, verdicts)}**"
        else:
            diff = v = "–"
        idle = _n(r["idle"]["mean_return"]) if "idle" in r else "–"
        L.append(f"| {r['env']} | {r['dim']} | {r['budget']:,} | {_n(r['random']['mean_return'])} | {idle} | {cell['a']} | "
                 f"{cell['ae']} | {cell['grid']} | {cell['ppo']} | {zoo_s} | {diff} | {v} |")
    return L


def learns_table(summary: dict) -> tuple[list[str], dict]:
    margin = summary["learns"]["margin"]
    L = ["| rung | state dim | reference (what it is) | baseline (the better of random and do-nothing) | needed gain "
         "over the baseline | A-GSBFN | AE-GSBFN | fixed grid | our PPO |", "|---" * 9 + "|"]
    verdicts: dict = {}
    for i, r in enumerate(_rows_by_dim(summary)):
        ref, what = reference(r)
        which, base = baseline(r)
        need = margin * (ref - float(base.mean()))
        cells = []
        for k in ("a", "ae", "grid", "ppo"):
            if k not in r["methods"]:
                cells.append("–")
                continue
            t = learns(r, k, margin, seed=i)
            verdicts.setdefault(k, {})[r["env"]] = t["learns"]
            cells.append(f"{'**yes**' if t['learns'] else 'no'}: {_est(t['gain'])}, {_n(100 * t['fraction'])} % of the way")
        L.append(f"| {r['env']} | {r['dim']} | {_n(ref)} ({what}) | {_n(float(base.mean()))} ({BASELINE_NAMES[which]}) | "
                 f"{_n(need)} | " + " | ".join(cells) + " |")
    return L, verdicts


def units_table(summary: dict) -> list[str]:
    L = ["| rung | state dim | method | actor units at the end: mean (min–max) | critic | episodes | actor units "
         "allocated per episode | eliminated per episode | units per 1,000 env steps |", "|---" * 9 + "|"]
    for r in _rows_by_dim(summary):
        for k in GSBFN:
            if k not in r["methods"]:
                continue
            e = r["methods"][k]
            na, nc, ep = np.array(e["n_actor"]), np.array(e["n_critic"]), np.array(e["episodes"], dtype=float)
            alloc = np.array(e["alloc_actor"]) / ep
            elim = np.array(e["elim_actor"]) / ep
            per_k = 1000 * na / np.array(e["env_steps"], dtype=float)
            L.append(f"| {r['env']} | {r['dim']} | {NAMES[k]} | {_n(na.mean())} ({na.min()}–{na.max()}) | "
                     f"{_n(nc.mean())} ({nc.min()}–{nc.max()}) | {_n(ep.mean())} | {alloc.mean():.3g} | {elim.mean():.3g} | "
                     f"{per_k.mean():.3g} |")
    return L


def cost_table(summary: dict) -> list[str]:
    L = ["| rung | method | µs per env step (median) | training time per run (median) | training time, all runs | "
         "threshold | runs reaching it in training | env steps to it (median) | seconds to it (median) |",
         "|---" * 9 + "|"]
    for r in _rows_by_dim(summary):
        for k in ("a", "ae", "grid", "ppo"):
            if k not in r["methods"]:
                continue
            e = r["methods"][k]
            total = sum(s for s in e["train_seconds"] if s is not None)
            reached = [s for s in e["threshold_steps"] if s is not None]
            thr = "–" if r["threshold"] is None else _n(r["threshold"])
            med = _median(e["train_seconds"])
            to_thr = _median(e["threshold_seconds"])
            L.append(f"| {r['env']} | {NAMES[k]} | {_n(_median(e['us_per_step']))} | {'–' if med is None else duration(med)} "
                     f"| {duration(total)} | {thr} | {len(reached)}/{len(e['seeds'])} | "
                     f"{f'{_median(reached):,.0f}' if reached else '–'} | "
                     f"{duration(to_thr) if reached and to_thr is not None else '–'} |")
    return L


def rung_cost_table(summary: dict) -> list[str]:
    """What each rung cost in all: the tuning runs, the evaluation runs and PPO's, in env steps and
    in the runs' own time (wall time for the tuning runs, training time for the others)."""
    L = ["| rung | tuning runs: env steps, time | evaluation runs: env steps, time | our PPO: env steps, time | "
         "in all |", "|---" * 5 + "|"]
    for r in _rows_by_dim(summary):
        tune_steps = sum(sum(c["env_steps"]) for t in r["tuning"].values() for c in t["cells"])
        tune_s = sum(s or 0.0 for t in r["tuning"].values() for c in t["cells"] for s in c["wall_time_s"])
        ev = [e for k, e in r["methods"].items() if k != "ppo"]
        ev_steps = sum(sum(e["env_steps"]) for e in ev)
        ev_s = sum(s or 0.0 for e in ev for s in e["train_seconds"])
        p = r["methods"].get("ppo")
        p_steps, p_s = (sum(p["env_steps"]), sum(s or 0.0 for s in p["train_seconds"])) if p else (0, 0.0)
        L.append(f"| {r['env']} | {tune_steps / 1e6:.1f} M, {duration(tune_s)} | {ev_steps / 1e6:.1f} M, {duration(ev_s)} | "
                 f"{p_steps / 1e6:.1f} M, {duration(p_s)} | {(tune_steps + ev_steps + p_steps) / 1e6:.1f} M, "
                 f"{duration(tune_s + ev_s + p_s)} |")
    return L


def tuning_tables(summary: dict) -> list[str]:
    """Per rung, every cell of the grid (a row) and each method's mean final return over the tuning
    seeds there (a method that does not read a key ran one cell for all its values)."""
    grid = dict(summary["tuning_grid"])  # (a list of [key, values]: the grid's order)
    keys = [k for k, _ in summary["tuning_grid"]]
    L = []
    for r in _rows_by_dim(summary):
        methods = list(r["tuning"])
        L += [f"### {r['env']} (tuning budget {r['tuning_budget']:,} env steps)", "",
              "| " + " | ".join(keys) + " | " + " | ".join(NAMES[m] for m in methods) + " |",
              "|---" * (len(keys) + len(methods)) + "|"]
        for row in itertools.product(*grid.values()):
            cells = []
            for m in methods:
                table = r["tuning"][m]
                hit = next((c for c in table["cells"]
                            if all(c["values"][k] == v for k, v in zip(keys, row) if reads(m, k))), None)
                if hit is None:
                    cells.append("–")
                else:
                    val = _n(hit["mean_final_return"])
                    cells.append(f"**{val}**" if hit["cell"] == table["selected"] else val)
            L.append("| " + " | ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in row) + " | "
                     + " | ".join(cells) + " |")
        L.append("")
    return L


def reads(method: str, key: str) -> bool:
    """Whether a method reads a key of ladder.learner (A-GSBFN no elimination key, the grid neither
    those nor the allocation's)."""
    return key not in {"a": ELIMINATION_KEYS, "grid": LADDER_GRID_IGNORES}.get(method, ())


def project_table(project: dict) -> list[str]:
    L = ["| rung | state dim | trials per run | A-GSBFN: success (95 % interval) | AE-GSBFN | actor units at the end, "
         "A / AE (mean) | actor units per trial, A / AE |", "|---" * 7 + "|"]
    for task, s in project.items():
        m = s["methods"]
        cells = []
        for k in ("a", "ae"):
            succ = m[k]["success"]
            e = success_interval(sum(succ), len(succ))
            cells.append(f"{sum(succ)}/{len(succ)} ({e.value:.2f} {wilson_bracket(sum(succ), len(succ))})")
        units = " / ".join(_n(float(np.mean(m[k]["n_actor"]))) for k in ("a", "ae"))
        growth = " / ".join(f"{np.mean(m[k]['n_actor']) / m[k]['trials']:.3g}" for k in ("a", "ae"))
        L.append(f"| {PROJECT_NAMES[task]} | {PROJECT_DIMS[task]} | {m['a']['trials']:,} | {cells[0]} | {cells[1]} | "
                 f"{units} | {growth} |")
    return L


# ---------------------------------------------------------------------- prose
def where_it_stops(summary: dict, verdicts: dict, project: dict) -> list[str]:
    """Per method, the rungs (by state dimension) where it learns and where it does not, in words."""
    rungs = _rows_by_dim(summary)
    lines = []
    for k in ("a", "ae", "grid", "ppo"):
        if k not in verdicts:
            continue
        yes = [r for r in rungs if verdicts[k].get(r["env"])]
        no = [r for r in rungs if r["env"] in verdicts[k] and not verdicts[k][r["env"]]]
        fmt = lambda rs: ", ".join(f"{r['env']} ({r['dim']}-D)" for r in rs)  # noqa: E731
        if not no:
            lines.append(f"- **{NAMES[k]}** learns on every rung it ran: {fmt(yes)}.")
            continue
        if not yes:
            lines.append(f"- **{NAMES[k]}** learns on no rung: not on {fmt(no)}.")
            continue
        first_fail = no[0]["dim"]
        above = [r for r in yes if r["dim"] > first_fail]
        tail = (f" The first rung it fails is {first_fail}-D"
                + (f"; it learns again above it ({fmt(above)}), so within these budgets the dimension alone does "
                   "not decide." if above else "; it learns on no rung above it."))
        lines.append(f"- **{NAMES[k]}** learns on {fmt(yes)}; not on {fmt(no)}.{tail}")
    lines += ae_against_a_words(summary, verdicts)
    for task, s in project.items():
        rate = {k: sum(s["methods"][k]["success"]) / len(s["methods"][k]["success"]) for k in ("a", "ae")}
        lines.append(f"- On {PROJECT_NAMES[task]} ({PROJECT_DIMS[task]}-D, the paper's own success test), A-GSBFN "
                     f"succeeds in {rate['a']:.0%} of its runs and AE-GSBFN in {rate['ae']:.0%}.")
    return lines


def ae_against_a_words(summary: dict, verdicts: dict) -> list[str]:
    """The paper's claim on tasks it never saw: per verdict of AE − A, its rungs; where AE is the
    better, whether either method learns there at all."""
    rows = [(r, ae_minus_a(summary, r["env"])) for r in _rows_by_dim(summary) if {"a", "ae"} <= set(r["methods"])]
    if not rows:
        return []
    order = ("reproduced", "partly", "not reproduced", NO_EVIDENCE)
    rows = sorted(((r, d, rung_verdict(r["env"], d, verdicts)) for r, d in rows),
                  key=lambda x: order.index(x[2]))  # (stable: by dim within)
    parts = [f"{r['env']} ({r['dim']}-D) {_est(d)}: {v}{_learning_context(r['env'], verdicts)}" for r, d, v in rows]
    return ["- **AE − A** (the paper's claim that AE-GSBFN is the better, on tasks it never saw): " + "; ".join(parts) + "."]


NO_EVIDENCE = "no evidence"
"""The verdict on AE − A where neither method learns the rung: a difference between two failures
supports no claim about learning, whichever way it points."""


def rung_verdict(env: str, d: Estimate, verdicts: dict) -> str:
    """AE − A on a rung by the report's rule, or NO_EVIDENCE where neither A-GSBFN nor AE-GSBFN learns it."""
    a, ae = verdicts.get("a", {}).get(env), verdicts.get("ae", {}).get(env)
    if a is False and ae is False:
        return NO_EVIDENCE
    return verdict(True, d)


def _learning_context(env: str, verdicts: dict) -> str:
    """Where the two GSBFN methods stand by the learns test, said beside an AE − A verdict."""
    a, ae = verdicts.get("a", {}).get(env), verdicts.get("ae", {}).get(env)
    if a is None or ae is None:
        return ""
    return (" (both learn there)" if a and ae else " (neither learns there within its budget)" if not (a or ae)
            else f" (only {'A-GSBFN' if a else 'AE-GSBFN'} learns there)")


def positive_control_words(runs: list[Path]) -> str:
    """What the positive control's PPO runs on the humanoid did, exactly: training episodes that
    stood (of how many, in how many runs) and trained policies that stand (the GSBFN runs' test)."""
    if not runs:
        return "for PPO on it see [positive_control.md](positive_control.md)."
    stood, episodes, runs_stood, policies = 0, 0, 0, 0
    for d in runs:
        success = read_trials_csv(Path(d) / "episodes.csv")["success"]
        stood, episodes = stood + int(np.sum(success)), episodes + len(success)
        runs_stood += int(np.sum(success) > 0)
        policies += int(bool(json.loads((Path(d) / "evaluation.json").read_text())["success"]))
    return (f"our PPO's trained policies stand in {policies} of its {len(runs)} runs, and {stood} of its {episodes:,} "
            f"training episodes stood ({runs_stood} of the runs had one) ([positive_control.md](positive_control.md)).")


def humanoid_words(summary: dict, verdicts: dict, project: dict, positive_control: list[Path] | None = None) -> list[str]:
    """What the rungs of the humanoid's dimension say about its failure."""
    near = [r for r in _rows_by_dim(summary) if r["dim"] >= 8]
    if not near:
        return ["No rung has a state as large as the humanoid's (8 entries)."]
    parts = []
    for r in near:
        said = []
        for k in ("a", "ae"):
            if k in verdicts and r["env"] in verdicts[k]:
                t = learns(r, k, summary["learns"]["margin"])
                said.append(f"{NAMES[k]} {'learns' if verdicts[k][r['env']] else 'does not learn'} "
                            f"({_n(100 * t['fraction'])} % of the way from {BASELINE_NAMES[t['baseline']]} to the "
                            "reference)")
        if "ppo" in verdicts and r["env"] in verdicts["ppo"]:
            said.append(f"our PPO {'learns' if verdicts['ppo'][r['env']] else 'does not learn'}")
        parts.append(f"on {r['env']} ({r['dim']}-D) " + ", ".join(said))
    hum = project.get("humanoid")
    stood = "" if hum is None else (
        f" On the humanoid itself, A-GSBFN stood in {sum(hum['methods']['a']['success'])} of "
        f"{len(hum['methods']['a']['success'])} runs and AE-GSBFN in {sum(hum['methods']['ae']['success'])} of "
        f"{len(hum['methods']['ae']['success'])}, with about {_n(float(np.mean(hum['methods']['a']['n_actor'])))} "
        "actor units; " + positive_control_words(positive_control or []))
    return ["At the humanoid's state dimension, " + "; ".join(parts) + "." + stood]


# ---------------------------------------------------------------------- figure
def _over_seeds(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per bin, the mean over seeds and its 95 % half-width (a bin before any episode ends is nan
    for every seed: nan, without numpy's warning)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(y, axis=0)
        half = 1.96 * np.nanstd(y, axis=0, ddof=1) / np.sqrt(np.sum(np.isfinite(y), axis=0)) if len(y) > 1 else 0 * mean
    return mean, half


def plot(summary: dict, curves_path: Path, out_png: Path) -> None:
    """One column per rung (by state dimension): the learning curves (mean return of the episodes
    ending in each fiftieth of the budget, mean and 95 % band over seeds; the random and do-nothing policies and the
    best published score as lines), and the actor's units."""
    from ..figures.common import METHOD_STYLE, plt, save

    cv = np.load(curves_path)
    rungs = _rows_by_dim(summary)
    fig, axes = plt.subplots(2, len(rungs), figsize=(3.1 * len(rungs), 5.6), squeeze=False)
    style = dict(METHOD_STYLE)
    style["ppo"] = {"label": "our PPO", "color": "#27ae60", "linestyle": "-."}
    for j, r in enumerate(rungs):
        x = cv[f"{r['env']}__steps"] / 1000.0
        top, bottom = axes[0, j], axes[1, j]
        for k in ("a", "ae", "grid", "ppo"):
            key = f"{r['env']}__{k}__return"
            if key not in cv:
                continue
            y = cv[key]
            mean, half = _over_seeds(y)
            st = style[k]
            top.plot(x, mean, color=st["color"], linestyle=st["linestyle"], label=f"{st['label']} ({len(y)})")
            top.fill_between(x, mean - half, mean + half, color=st["color"], alpha=0.15, linewidth=0)
            ukey = f"{r['env']}__{k}__n_actor"
            if ukey in cv:
                bottom.plot(x, _over_seeds(cv[ukey])[0], color=st["color"], linestyle=st["linestyle"])
        top.axhline(r["random"]["mean_return"], color="#999999", linewidth=0.8, linestyle="--", label="random policy")
        if "idle" in r:
            top.axhline(r["idle"]["mean_return"], color="#555555", linewidth=0.8, linestyle=(0, (1, 2)),
                        label="do-nothing policy")
        if r["anchors"]:
            best = max(r["anchors"], key=lambda a: a["score"])
            top.axhline(best["score"], color="#8e44ad", linewidth=0.8, linestyle=":", label=f"{best['algorithm']} (published)")
        top.set_title(f"{r['env']} ({r['dim']}-D)", fontsize=9)
        bottom.set_xlabel("env steps [thousands]")
        if j == 0:
            top.set_ylabel("return per episode (training)")
            bottom.set_ylabel("actor units")
        top.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    save(fig, out_png)


# ---------------------------------------------------------------------- the page
def _seed_counts(rungs: list[dict], seeds: list[int]) -> str:
    """How many evaluation seeds each GSBFN method has, and where cost forced fewer."""
    fewer = [(r["env"], len(next(m for k, m in r["methods"].items() if k != "ppo")["seeds"])) for r in rungs]
    fewer = [(e, n) for e, n in fewer if n < len(seeds)]
    text = f"{len(seeds)} evaluation seeds per GSBFN method ({seeds[0]}–{seeds[-1]})"
    if fewer:
        text += "; for cost, " + ", ".join(f"{n} on {e}" for e, n in fewer) + " (`ladder.rungs[].seeds`)"
    return text + "."


def ablation_finding(path: Path | None) -> list[str]:
    """The ablation's finding (beyond the paper), one sentence, from its summary.json; none without it."""
    return [] if path is None else [json.loads(Path(path).read_text())["finding"]]


def ladder_markdown(summary: dict, project: dict, figure_rel: str, positive_control: list[Path] | None = None,
                    ablation: Path | None = None) -> str:
    lad_rungs = _rows_by_dim(summary)
    learn_rows, verdicts = learns_table(summary)
    margin = summary["learns"]["margin"]
    seeds = summary["seeds"]
    cal_rows = ["| rung | state dim | random policy's per-step reward RMS | spread of each state entry | M of the "
                "evaluation runs (A-GSBFN) |", "|---" * 5 + "|"]
    for r in lad_rungs:
        c = r["calibration"]
        shape = r["methods"]["a"]["shape"] if "a" in r["methods"] else []
        cal_rows.append(f"| {r['env']} | {r['dim']} | {c['reward_rms']:.3g} | {', '.join(f'{v:.3g}' for v in c['spread'])} "
                        f"| {', '.join(f'{v:.3g}' for v in shape)} |")
    n_runs = sum(len(m["seeds"]) for r in lad_rungs for m in r["methods"].values())
    n_tuning = sum(len(c["seeds"]) for r in lad_rungs for t in r["tuning"].values() for c in t["cells"])
    L = ["# Is the learner sound? A-GSBFN and AE-GSBFN on Gymnasium tasks of rising state dimension", "",
         f"Generated by `snakemake -j2 ladder` from {n_runs} evaluation runs and {n_tuning} tuning runs "
         f"({made_by([summary])}); do not edit by hand.", "",
         "Between the 2-D maze, which this replication's learner solves, and the 8-D humanoid, which it never "
         "solves, stand tasks that others have published numbers on. Each rung below is a Gymnasium task trained "
         "by the very learner of the paper's tasks (`gsbfn train --env ID`: the same compiled Eqs. 1–13), beside the "
         "RL Baselines3 Zoo's published scores (its `benchmark.md`: one run each, deterministic policy, \"not a "
         "quantitative benchmark\" in its own words) and our own PPO (Stable-Baselines3 with the Zoo's "
         "hyper-parameters, at the rung's budget).", "",
         "## In short", "", *where_it_stops(summary, verdicts, project),
         *[f"- {f}" for f in ablation_finding(ablation)], "", *humanoid_words(summary, verdicts, project, positive_control),
         "", f"![Learning curves and units per rung]({figure_rel})", "",
         "## The protocol", "",
         "- **The state and M (Eq. 9).** s(t) is the env's observation. M = diag(C / spread_i), spread_i the standard "
         "deviation of entry i over random-policy rollouts (uniform actions; 0 for an entry that never moves there). "
         "C is tuned (below).",
         "- **The rewards' scale.** The learner sees r(t) × 1 / RMS, RMS the root mean square of the random policy's "
         "per-step rewards, so that α, β and δ_max act on rewards of one scale whatever the task's units; every "
         "return reported is the env's own.",
         "- **The rest of the learner** is the paper's maze setting: β = 0.1, α = 0.02, λ = 0.6, a_min = 0.4, κ = 0.9, "
         "ε_max = 5, T_add = 100 steps, u_max half the action box, the exploration noise white and Gaussian inside g.",
         f"- **Tuning.** On the tuning seeds {', '.join(str(s) for s in summary['tuning_seeds'])} (never evaluation "
         "seeds), each method's cell of the grid below with the best mean final return is chosen, per rung; the "
         "same grid for every method (a key a method does not read is trained once).",
         f"- **Evaluation** as the RL Zoo does it: after training, the policy without noise for "
         f"{summary['evaluation']['episodes']} episodes, the k-th reset with seed {summary['evaluation']['seed']:,} + k "
         "(the same episodes for every run, PPO's too); a run's final return is their mean. "
         + _seed_counts(lad_rungs, seeds),
         f"- **Learns** within its budget when the lower end of the 95 % bootstrap interval of (mean final return − "
         "the baseline's mean) exceeds "
         f"{margin:g} × (reference − the baseline's mean), the reference being the best of the published scores and "
         "our PPO's mean, the baseline the better (by mean return) of the random policy (uniform actions, "
         f"{lad_rungs[0]['random']['episodes']} episodes) and the do-nothing policy (the centre of the action box at "
         "every step, on the evaluation's episodes): a policy that keeps still does not learn "
         "([glossary](../docs/glossary.md)).",
         "- **AE − A** is judged by the main report's rule: *reproduced* when its 95 % interval lies above 0 (AE "
         "better, the paper's claim), *not reproduced* when below or when the estimate is not above 0, *partly* "
         f"when it straddles 0 with the estimate above; *{NO_EVIDENCE}* on a rung where neither A-GSBFN nor AE-GSBFN "
         "learns, whichever way the difference points: a difference between two failures supports no claim about "
         "learning. A claim tested on several rungs takes the weakest verdict of the rungs that are not "
         f"*{NO_EVIDENCE}* (*{NO_EVIDENCE}* when all are).", "",
         *cal_rows, "",
         "## Final return per rung", "",
         "Mean final return over the seeds with its 95 % bootstrap interval (number of runs in brackets).", "",
         *returns_table(summary), "",
         "## Does each method learn within its budget?", "",
         "Per method: the verdict, the gain over the baseline with its 95 % interval, and how far the mean "
         "got from the baseline to the reference.", "",
         *learn_rows, "",
         "## Units and their growth against the state dimension", "",
         *units_table(summary), "",
         "## The project's own tasks as rungs", "",
         "From the main runs ([README.md](README.md)), with the paper's success tests rather than returns.", "",
         *project_table(project), "",
         "## Cost", "",
         "Training time only (the calibration, the evaluation and writing the files left out), measured on the "
         "machines below while other jobs shared them; a threshold is reached at the first episode whose last 10 "
         "training episodes average it.", "",
         *cost_table(summary), "",
         "Each rung in all (the time as the runs measured it, two at a time on the two cores):", "",
         *rung_cost_table(summary), "",
         "## Tuning", "", *tuning_tables(summary),
         "## Where the runs ran", "",
         *[f"- {describe(e)}" for e in summary["environments"]], ""]
    return "\n".join(L)


def write_report(summary_path: Path, curves_path: Path, out_md: Path, out_png: Path,
                 project_summaries: dict[str, Path] | None = None, notice: str = "",
                 positive_control: list[Path] | None = None, ablation: Path | None = None) -> None:
    summary = json.loads(Path(summary_path).read_text())
    project = {t: json.loads(Path(p).read_text()) for t, p in (project_summaries or {}).items()}
    plot(summary, curves_path, out_png)
    rel = os.path.relpath(out_png, Path(out_md).parent)
    write_page(out_md, ladder_markdown(summary, project, rel, positive_control, ablation), notice)


def learner_soundness_section(summary_path: Path, link: str = "ladder.md") -> list[str]:
    """The main report's short section "Is the learner sound?": the answer, and the link."""
    summary = json.loads(Path(summary_path).read_text())
    _, verdicts = learns_table(summary)
    rungs = _rows_by_dim(summary)
    said = []
    for k in ("a", "ae"):
        if k in verdicts:
            yes = [f"{r['env']} ({r['dim']}-D)" for r in rungs if verdicts[k].get(r["env"])]
            said.append(f"{NAMES[k]} learns on {len(yes)} of {len(verdicts[k])} rungs ({', '.join(yes) or 'none'})")
    pend = next((r for r in rungs if r["env"].startswith("Pendulum") and "a" in r["methods"]), None)
    extra = ""
    if pend is not None:
        e = final_return_interval(summary, pend["env"], "a")
        best = max(pend["anchors"], key=lambda a: a["score"]) if pend["anchors"] else None
        extra = (f" On Pendulum-v1 A-GSBFN's final return is {_est(e)}"
                 + (f" against the RL Zoo's best {_n(best['score'])} ({best['algorithm']})" if best else "") + ".")
    return ["## Is the learner sound?", "",
            "The same learner, on Gymnasium tasks with published deep-RL scores, tuned on seeds of their own and "
            "evaluated as the RL Zoo evaluates: " + "; ".join(said) + "." + extra
            + f" The rungs, the test, the costs and what they say about the humanoid: [{link}]({link}).", ""]


def combined_verdict(verdicts: list[str]) -> str:
    """One verdict for a claim tested on several rungs: the weakest of the rungs' verdicts, over the
    rungs that can say anything (where at least one method learns); NO_EVIDENCE where none can. So
    "partly" keeps its one meaning: the direction holds on every such rung, and on one of them the
    interval includes 0."""
    said = [v for v in verdicts if v != NO_EVIDENCE]
    if not said:
        return NO_EVIDENCE
    return max(said, key=("reproduced", "partly", "not reproduced").index)


def ladder_claim_row(summary_path: Path, ablation: Path | None = None) -> str:
    """The headline's row for the paper's claim that AE-GSBFN "overcomes the curse of
    dimensionality": AE − A by the report's rule on every rung whose state is as large as the
    humanoid's (8 entries) or larger: reproduced where it is reproduced on each of them, not
    reproduced where on none, partly otherwise. The ablation's finding (its summary.json), beyond
    the paper, is said beside the evidence and leaves the verdict alone."""
    summary = json.loads(Path(summary_path).read_text())
    big = [r for r in _rows_by_dim(summary) if r["dim"] >= 8 and {"a", "ae"} <= set(r["methods"])]
    _, learned = learns_table(summary)
    parts, verdicts = [], []
    for r in big:
        d = ae_minus_a(summary, r["env"])
        verdicts.append(rung_verdict(r["env"], d, learned))
        parts.append(f"{r['env']} ({r['dim']}-D) AE − A {_est(d)}: {verdicts[-1]}{_learning_context(r['env'], learned)}")
    if not big:
        return "| AE-GSBFN overcomes the curse of dimensionality (Sec. 5) | the 8-D humanoid learned | no rung of 8 or more entries | **not tested** |"
    overall = combined_verdict(verdicts)
    return (f"| AE-GSBFN overcomes the curse of dimensionality (Sec. 5) | the 8-D humanoid learned, with fewer units | "
            f"final return on Gymnasium tasks with published scores ([ladder.md](ladder.md)): {'; '.join(parts)}"
            f"{''.join(f'. {f}' for f in ablation_finding(ablation))} | "
            f"**{overall}** |")
