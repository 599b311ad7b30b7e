"""paper_report/ablation.md and figures/ablation.png from the ablation's packed runs and the
ladder's summary (whose learns test, reference and chosen cells the ablation shares).

The runs are found by the layout rules/ablation.smk writes under one root:
  {root}/{rung}/{method}/{cell}/seed{N}/run.json      a rung's cell (spec.cells) of one learner
  {root}/humanoid/{method}/{cell}/seed{N}/run.json    the humanoid's (cell: a level of the actor trace)
Every number is computed here; only the prose around the numbers is fixed text."""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ...core.files import atomic_write_json
from ...core.stats import Estimate, mean_interval
from ..data import made_by
from ..figures.common import METHOD_STYLE, plt, save
from ..kit import METHOD_LABEL, duration, success_cell, write_page
from ..ladder.report import _est, learns
from ..ladder.summary import _check_selected
from . import spec

FACTOR_KEYS = ("agent.gamma", "agent.lambda")
"""The tuning grid's keys the ablation sets on purpose (the horizon): the rest is the ladder's choice."""
BEYOND = ("*Beyond the paper*: the actor trace is not in the paper (Eq. 4 updates the actor with the current "
          "step only), and nothing on this page is part of a replicated claim.")


def _read(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def gather(cfg: dict, root: Path, ladder: dict) -> dict:
    """The runs' numbers: {"rungs": [{"env", "dim", "budget", "index", "methods": {m: {cell: {"seeds",
    "final_return", "n_actor"}}}}], "humanoid": {m: {cell: {"seeds", "success", "greedy_return",
    "n_actor"}}}, "runs": [run.json, ...]}. Each rung run must have run its rung's chosen cell (the
    ladder's tuning table) on every key but the horizon's."""
    root = Path(root)
    by_env = {r["env"]: r for r in ladder["rungs"]}
    out, runs = {"rungs": [], "humanoid": {}}, []
    for i, env in enumerate(spec.rung_envs(cfg)):
        lr = by_env[env]
        entry = {"env": env, "dim": lr["dim"], "budget": lr["budget"], "index": i, "methods": {}}
        for m in spec.rung_methods(cfg, env):
            for c in spec.cells(cfg):
                d = root / env / m / c["name"]
                cell_runs = [_read(d / f"seed{s}" / "run.json") for s in spec.rung_seeds(cfg, env)]
                _check_selected(lr["tuning"][m], cell_runs, d, ignore=FACTOR_KEYS)
                entry["methods"].setdefault(m, {})[c["name"]] = {
                    "seeds": [r["seed"] for r in cell_runs],
                    "final_return": [r["summary"]["eval_return"] for r in cell_runs],
                    "n_actor": [r["summary"]["n_actor"] for r in cell_runs]}
                runs += cell_runs
        out["rungs"].append(entry)
    for m in spec.humanoid_methods(cfg):
        for t in spec.trace_levels(cfg):
            cell_runs = [_read(root / "humanoid" / m / t["name"] / f"seed{s}" / "run.json") for s in spec.humanoid_seeds(cfg)]
            out["humanoid"].setdefault(m, {})[t["name"]] = {
                "seeds": [r["seed"] for r in cell_runs], "success": [bool(r["summary"]["success"]) for r in cell_runs],
                "greedy_return": [r["summary"]["greedy_return"] for r in cell_runs],
                "n_actor": [r["summary"]["n_actor"] for r in cell_runs]}
            runs += cell_runs
    out["runs"] = runs
    return out


def cell_learns(ladder_rung: dict, method: str, final_return: list, margin: float, seed: int) -> dict:
    """The ladder's learns test on one cell's runs: the rung as the ladder saw it (its baseline and
    reference, our PPO's mean among them), the method's runs replaced by the cell's."""
    rung = {**ladder_rung, "methods": {**ladder_rung["methods"], method: {"final_return": list(final_return)}}}
    return learns(rung, method, margin, seed=seed)


def _paired(cells: dict, pairs: list[tuple[str, str]], key: str = "final_return") -> np.ndarray:
    """Differences b − a of `key` of the same seed over the (a, b) pairs of cells: shape (pairs x seeds,)."""
    out = []
    for a, b in pairs:
        ra, rb = dict(zip(cells[a]["seeds"], cells[a][key])), dict(zip(cells[b]["seeds"], cells[b][key]))
        out += [rb[s] - ra[s] for s in ra if s in rb]
    return np.asarray(out, dtype=float)


def main_effects(cfg: dict, rung: dict) -> list[dict]:
    """Each factor's main effect on one rung: the mean over paired runs (same seed, the other factors
    equal) of the last level's final return minus the first's, with its 95 % bootstrap interval.
    [{"factor", "contrast", "effect": Estimate, "pairs"}]; a factor of one level has none."""
    cells = spec.cells(cfg)
    traces = list(dict.fromkeys(c["trace"] for c in cells))
    horizons = list(dict.fromkeys(c["horizon"] for c in cells))
    label = {**{c["trace"]: "on" if c["on"] else "off" for c in cells},
             **{c["horizon"]: f"γ {c['gamma']:g}, λ {c['lambda']:g}" for c in cells}}
    name = {(c["trace"], c["horizon"]): c["name"] for c in cells}
    methods = list(rung["methods"])
    flat = {(m, n): v for m, cs in rung["methods"].items() for n, v in cs.items()}
    seed = rung["index"]
    effects = []

    def add(factor, contrast, pairs):
        d = _paired(flat, pairs)
        if len(d):
            effects.append({"factor": factor, "contrast": contrast, "effect": mean_interval(d, seed=seed), "pairs": len(d)})

    if len(traces) > 1:
        add("actor trace", f"{label[traces[-1]]} − {label[traces[0]]}",
            [((m, name[traces[0], h]), (m, name[traces[-1], h])) for m in methods for h in horizons])
    if len(horizons) > 1:
        add("horizon", f"{label[horizons[-1]]} − {label[horizons[0]]}",
            [((m, name[t, horizons[0]]), (m, name[t, horizons[-1]])) for m in methods for t in traces])
    for other in [m for m in methods if m != "a"] if "a" in methods else []:
        add("learner", f"{METHOD_LABEL[other]} − {METHOD_LABEL['a']}",
            [(("a", n), (other, n)) for n in name.values()])
    return effects


def humanoid_effects(cfg: dict, humanoid: dict, seed: int) -> list[dict]:
    """The actor trace's main effect on the humanoid's greedy return: as main_effects, over methods and seeds."""
    levels = spec.trace_levels(cfg)
    if len(levels) < 2:
        return []
    flat = {(m, n): v for m, cs in humanoid.items() for n, v in cs.items()}
    d = _paired(flat, [((m, levels[0]["name"]), (m, levels[-1]["name"])) for m in humanoid], key="greedy_return")
    label = {True: "on", False: "off"}
    return [{"factor": "actor trace", "contrast": f"{label[levels[-1]['on']]} − {label[levels[0]['on']]}",
             "effect": mean_interval(d, seed=seed), "pairs": len(d)}] if len(d) else []


def rung_table(cfg: dict, rung: dict, ladder_rung: dict, margin: float) -> list[str]:
    L = ["| learner | actor trace | γ | λ | final return (runs) | actor units (median) | learns |", "|---" * 7 + "|"]
    seed = rung["index"]
    for m, cells in rung["methods"].items():
        for c in spec.cells(cfg):
            v = cells[c["name"]]
            est = mean_interval(v["final_return"], seed=seed)
            t = cell_learns(ladder_rung, m, v["final_return"], margin, seed)
            L.append(f"| {METHOD_LABEL[m]} | {'on' if c['on'] else 'off'} | {c['gamma']:g} | {c['lambda']:g} "
                     f"| {_est(est)} ({len(v['final_return'])}) | {np.median(v['n_actor']):g} "
                     f"| {'**yes**' if t['learns'] else 'no'} |")
    return L


def effects_table(effects: list[dict], what: str = "final return") -> list[str]:
    """effects: as summarize() stores them (each interval a dict of an Estimate)."""
    L = [f"| factor | contrast | mean difference of {what} | paired runs |", "|---" * 4 + "|"]
    L += [f"| {e['factor']} | {e['contrast']} | {_est(Estimate(**e['effect']))} | {e['pairs']} |" for e in effects]
    return L


def humanoid_table(humanoid: dict, seed: int) -> list[str]:
    L = ["| learner | actor trace | stand-ups (Wilson 95 %) | greedy return | actor units (median) |", "|---" * 5 + "|"]
    for m, cells in humanoid.items():
        for name, v in cells.items():
            k = sum(v["success"])
            L.append(f"| {METHOD_LABEL[m]} | {name.removeprefix('trace-')} | {success_cell(k, len(v['success']))} "
                     f"| {_est(mean_interval(v['greedy_return'], seed=seed))} "
                     f"| {np.median(v['n_actor']):g} |")
    return L


def _points(ax, groups: list[list], methods: list[str], seed: int) -> None:
    """Each method's mean with its 95 % interval at x = 0, 1, ... (groups[j][i]: method j's values at x = i)."""
    for j, (m, values) in enumerate(zip(methods, groups)):
        x = np.arange(len(values)) + (j - (len(methods) - 1) / 2) * 0.15
        est = [mean_interval(v, seed=seed) for v in values]
        err = np.array([[e.value - e.low for e in est], [e.high - e.value for e in est]])
        st = METHOD_STYLE[m]
        ax.errorbar(x, [e.value for e in est], yerr=err, fmt="o", color=st["color"], label=st["label"], capsize=2,
                    markersize=4)


def plot(cfg: dict, gathered: dict, out_png: Path) -> None:
    """One panel per rung (each learner's mean final return per cell, with its 95 % interval) and
    one for the humanoid (the greedy return per level of the actor trace)."""
    rungs, humanoid = gathered["rungs"], gathered["humanoid"]
    cells, levels = spec.cells(cfg), spec.trace_levels(cfg)
    panels = len(rungs) + bool(humanoid)
    fig, axes = plt.subplots(1, panels, figsize=(3.6 * panels, 3.2), squeeze=False)
    for ax, rung in zip(axes[0], rungs):
        methods = list(rung["methods"])
        _points(ax, [[rung["methods"][m][c["name"]]["final_return"] for c in cells] for m in methods], methods,
                rung["index"])
        ax.set_xticks(np.arange(len(cells)))
        ax.set_xticklabels([f"{'trace' if c['on'] else 'Eq. 4'}\nγ {c['gamma']:g}, λ {c['lambda']:g}" for c in cells],
                           fontsize=7)
        ax.set_title(f"{rung['env']} ({rung['dim']}-D)")
        ax.set_ylabel("final return")
    if humanoid:
        ax = axes[0][-1]
        methods = list(humanoid)
        _points(ax, [[humanoid[m][t["name"]]["greedy_return"] for t in levels] for m in methods], methods, len(rungs))
        ax.set_xticks(np.arange(len(levels)))
        ax.set_xticklabels(["trace" if t["on"] else "Eq. 4" for t in levels], fontsize=7)
        ax.set_title(f"humanoid ({cfg['ablation']['humanoid']['reading']})")
        ax.set_ylabel("greedy return")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save(fig, out_png)


def ablation_markdown(cfg: dict, gathered: dict, ladder: dict, figure_rel: str, found: dict) -> str:
    """The page; found: summarize()'s, whose sentence it opens with and whose effects it tables."""
    by_env = {r["env"]: r for r in ladder["rungs"]}
    margin = ladder["learns"]["margin"]
    screen = cfg["ablation"]["screen"]
    n = len(gathered["runs"])
    revisions = sorted({r.get("code_revision", "unknown") for r in gathered["runs"]})
    L = ["# Which part of the method stops GSBFN? Actor trace × horizon × learner (beyond the paper)", "",
         f"Generated by `snakemake -j2 ablation` from {n} runs ({made_by([{'code_revisions': revisions}])}); "
         "do not edit by hand.", "", BEYOND, ""]
    if screen:
        L += ["**A screen** (`ablation.screen`): one seed per cell, so every interval below is a single run's "
              "value; it says where to look, not what holds.", ""]
    L += [f"**In short.** {finding(found, link=False)}", ""]
    L += ["Each cell is the ladder's chosen cell of its rung and learner ([ladder.md](ladder.md): C, σ and T_erase "
          "as tuned there) with two factors laid over it: the **actor trace** (off: Eq. 4 as printed; on: "
          "z_ij ← γλ_a z_ij + n_j b_i(s(t)), ω_ij += β δ z_ij) and the **horizon** (γ and λ per env step). "
          "A run's final return is the mean return of the ladder's noise-free evaluation episodes after training at "
          "the rung's budget, in the env's own reward units per episode; a cell **learns** by the ladder's test "
          f"(the lower end of the 95 % interval of its gain over the better of the random and the do-nothing policy "
          f"above {margin:g} × the way to the reference). A main effect is the mean over paired runs (the same seed, "
          "the other factors equal) of one level's final return minus the other's, with its 95 % bootstrap "
          "interval.", "", f"![Final return per cell and learner]({figure_rel})", ""]
    for rung, said in zip(gathered["rungs"], found["rungs"]):
        lr = by_env[rung["env"]]
        seeds = sorted({s for cs in rung["methods"].values() for v in cs.values() for s in v["seeds"]})
        which = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}–{seeds[-1]}"
        L += [f"## {rung['env']} ({rung['dim']}-D, {rung['budget']:,} env steps, {which})", "",
              *rung_table(cfg, rung, lr, margin), "", "Main effects:", "", *effects_table(said["effects"]), ""]
    if gathered["humanoid"]:
        h = cfg["ablation"]["humanoid"]
        L += [f"## The humanoid (reading `{h['reading']}`, the paper's protocol)", "",
              "The reading's own γ and λ (a horizon of the rungs' kind would change the reading); a stand-up is the "
              "main report's success test; the greedy return is the noise-free rollout's after training.", "",
              *humanoid_table(gathered["humanoid"], seed=len(gathered["rungs"])), "", "Main effect:", "",
              *effects_table(found["humanoid_effects"], "greedy return"), ""]
    return "\n".join(L)


def summarize(cfg: dict, gathered: dict, ladder: dict) -> dict:
    """What the ablation found, for the pages that cite it (the headline, ladder.md): per rung, each
    cell's final return and whether it learns, and each factor's main effect; per humanoid cell its
    stand-ups; and `finding`, all of that in the one sentence those pages show."""
    by_env = {r["env"]: r for r in ladder["rungs"]}
    margin = ladder["learns"]["margin"]
    out = {"screen": cfg["ablation"]["screen"], "runs": len(gathered["runs"]), "rungs": [], "humanoid": []}
    for rung in gathered["rungs"]:
        seed = rung["index"]
        cells_out = []
        for m, cells in rung["methods"].items():
            for c in spec.cells(cfg):
                v = cells[c["name"]]
                cells_out.append({"method": m, "cell": c["name"], "actor_trace": c["on"], "gamma": c["gamma"],
                                  "lambda": c["lambda"], "runs": len(v["final_return"]),
                                  "final_return": asdict(mean_interval(v["final_return"], seed=seed)),
                                  "learns": bool(cell_learns(by_env[rung["env"]], m, v["final_return"], margin,
                                                             seed)["learns"])})
        out["rungs"].append({"env": rung["env"], "dim": rung["dim"], "cells": cells_out,
                             "effects": [{"factor": e["factor"], "contrast": e["contrast"], "pairs": e["pairs"],
                                          "effect": asdict(e["effect"])} for e in main_effects(cfg, rung)]})
    for m, cells in gathered["humanoid"].items():
        for t in spec.trace_levels(cfg):
            v = cells[t["name"]]
            out["humanoid"].append({"method": m, "actor_trace": t["on"], "stood": sum(v["success"]),
                                    "runs": len(v["success"])})
    out["humanoid_effects"] = [{"factor": e["factor"], "contrast": e["contrast"], "pairs": e["pairs"],
                                "effect": asdict(e["effect"])}
                               for e in humanoid_effects(cfg, gathered["humanoid"], len(gathered["rungs"]))]
    out["reading"] = cfg["ablation"]["humanoid"]["reading"] if gathered["humanoid"] else None
    out["finding"] = finding(out)
    return out


def _named(method: str) -> str:
    """A learner as a sentence names it: `A-GSBFN`, but `the fixed grid`."""
    label = METHOD_LABEL[method]
    return label if label[0].isupper() else f"the {label}"


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _learning_cells(rung: dict) -> str:
    """A rung's cells that learn, per learner (`A-GSBFN with the trace at γ 0.99, λ 0.9 and the fixed
    grid in 3 of its 4 cells`), or `none`."""
    said = []
    for m in dict.fromkeys(c["method"] for c in rung["cells"]):
        mine = [c for c in rung["cells"] if c["method"] == m]
        yes = [c for c in mine if c["learns"]]
        if len(yes) == 1:
            c = yes[0]
            said.append(f"{_named(m)} {'with' if c['actor_trace'] else 'without'} the trace at γ {c['gamma']:g}, "
                        f"λ {c['lambda']:g}")
        elif yes:
            said.append(f"{_named(m)} in {len(yes)} of its {len(mine)} cells")
    return _and(said) if said else "none"


def finding(summary: dict, link: bool = True) -> str:
    """The ablation's answer in a few sentences (a table cell, so no line break and no `|`): where
    cells learn by the ladder's test, each factor's main effect on each rung, and the humanoid's
    stand-ups per learner and level of the trace with the trace's effect on its greedy return.
    link: name the page (the other pages' sentence), or not (its own)."""
    rungs = summary["rungs"]
    screen = "a screen: one seed per cell" if summary["screen"] else ""
    where = ", ".join(w for w in ("[ablation.md](ablation.md)" if link else "", screen) if w)
    said = [f"Beyond the paper, the ablation{f' ({where})' if where else ''} laid an actor eligibility trace and "
            f"a longer horizon over each rung's chosen cell."]
    if rungs:
        said.append("Cells that learn by the ladder's test: "
                    + "; ".join(f"{r['env']} ({r['dim']}-D), {_learning_cells(r)}" for r in rungs) + ".")
    factors = list(dict.fromkeys(e["factor"] for r in rungs for e in r["effects"] if e["factor"] != "learner"))
    for i, f in enumerate(factors):
        parts = [f"{r['env']} {_est(Estimate(**e['effect']))}" for r in rungs for e in r["effects"] if e["factor"] == f]
        contrast = next(e["contrast"] for r in rungs for e in r["effects"] if e["factor"] == f)
        said.append(f"The {f}'s main effect on the final return ({contrast}{', mean [95 % interval]' if i == 0 else ''}): "
                    f"{', '.join(parts)}.")
    if summary["humanoid"]:
        per_method = []
        for m in dict.fromkeys(h["method"] for h in summary["humanoid"]):
            levels = sorted((h for h in summary["humanoid"] if h["method"] == m), key=lambda h: not h["actor_trace"])
            per_method.append(f"{_named(m)} stood up in " + " and in ".join(
                f"{h['stood']} of {h['runs']} runs {'with the trace' if h['actor_trace'] else 'without it'}"
                for h in levels))
        effects = [f"the actor trace's main effect on its greedy return ({e['contrast']}) is "
                   f"{_est(Estimate(**e['effect']))}" for e in summary["humanoid_effects"]]
        said.append(f"On the humanoid (reading `{summary['reading']}`, the paper's protocol), "
                    + "; ".join(per_method + effects) + ".")
    return " ".join(said)


def write_report(cfg: dict, ladder_summary: Path, root: Path, out_md: Path, out_png: Path, notice: str = "",
                 out_summary: Path | None = None) -> None:
    ladder = _read(ladder_summary)
    gathered = gather(cfg, root, ladder)
    found = summarize(cfg, gathered, ladder)
    plot(cfg, gathered, out_png)
    write_page(out_md, ablation_markdown(cfg, gathered, ladder, os.path.relpath(out_png, Path(out_md).parent), found),
               notice)
    if out_summary is not None:
        atomic_write_json(out_summary, found)


def cost_lines(estimate: dict) -> list[str]:
    """The plan's cost, as `gsbfn ablation plan` prints it: per (rung, method) the runs data/ holds,
    and what those it lacks cost."""
    L = []
    for r in estimate["rows"]:
        left = r["runs"] - r["done"]
        head = f"{r['where']} {METHOD_LABEL[r['method']]}: {r['done']} of {r['runs']} runs in data/; "
        if not left:
            L.append(head + "complete")
            continue
        cost = ("not measured" if r["seconds"] is None else
                f"{duration(r['seconds'])} (about {duration(r['seconds'] / left)} a run, by {r['priced_by']} runs)")
        L.append(head + f"the {left} left: {cost}")
    L.append(f"left in all: {duration(estimate['seconds'])} of one core, about {duration(estimate['seconds'] / 2)} "
             f"on 2 cores" + (f" (not measured: {', '.join(estimate['unmeasured'])})" if estimate["unmeasured"] else ""))
    return L
