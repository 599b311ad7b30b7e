"""The humanoid's map of readings (`snakemake -j2 humanoid_map`): what each reading of Sec. 4.2
makes optimal, what A-/AE-GSBFN learn under it and where their units go; and the claims re-tested at
the paper's protocol under the readings chosen for it (`snakemake -j2 humanoid_protocol`).

Inputs are results files only (summaries, curves, behaviours, run directories), never a live run.
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core.files import atomic_write_json
from ..core.results import tenth_size
from ..core.stats import success_interval
from .kit import success_cell, write_page
from ..run.spec import humanoid_params, step_discount
from ..tasks.humanoid import STATE_NAMES
from .data import made_by
from .figures.common import METHOD_STYLE, plt, save
from .report import BEHAVIOURS_TEXT, VERDICT_RULE, _num, behaviours_table, humanoid_section


# ---------------------------------------------------------------------- what a reading makes optimal
def behaviours(task_cfg: dict) -> dict:
    """The returns of sitting, falling at once and the scripted stand-up under one humanoid
    section (its reward reading, discount and the env parameters), as tasks.humanoid.behaviours
    computes them, with the per-step gamma of agent.gamma_per."""
    from ..tasks.humanoid.behaviours import returns_table  # DART: only where a behaviour is simulated

    params = replace(humanoid_params(task_cfg), info_sensors=False)
    return returns_table(params, step_discount(task_cfg))


def write_behaviours(task_cfg: dict, out: Path) -> dict:
    table = behaviours(task_cfg)
    atomic_write_json(out, table)
    return table


# ---------------------------------------------------------------------- one cell's outcome
def outcome(summary: dict, curves, method: str) -> dict:
    """What the runs of one method learned: stand-ups (the headline criterion), training trials
    that stood, breast heights, Fig. 10 stages, units, steps and cost (from summary.json and
    curves.npz of the cell's runs)."""
    e = summary["methods"][method]
    n = len(e["seeds"])
    succ = np.asarray(curves[f"{method}_success"], dtype=float)  # runs x trials
    max_h = np.asarray(curves[f"{method}_max_height"], dtype=float)
    tenth = tenth_size(succ.shape[1])
    firsts = e.get("first_stage_trial", {})
    walls = [w for w in e["wall_time_s"] if w is not None]
    return {
        "runs": n, "trials": e["trials"], "criterion": e["criterion"],
        "stood": int(sum(e["success"])),
        "stood_any_trial": int(np.sum(succ.max(axis=1) > 0)),
        "stood_last_tenth": float(succ[:, -tenth:].mean()),
        "max_height_best": float(np.mean(max_h.max(axis=1))),
        "max_height_last_tenth": float(np.mean(max_h[:, -tenth:])),
        "stages": {st: sum(f is not None for f in firsts.get(str(st), [])) for st in (1, 2, 3)},
        "n_actor": float(np.mean(e["n_actor"])),
        "steps_last_tenth": float(np.mean(e["mean_steps_last_tenth"])),
        "total_steps": int(sum(e["total_steps"])),
        "wall_s": float(sum(walls)) if len(walls) == n else None,
    }


def _load_cell(summary_path: Path, curves_path: Path) -> tuple[dict, dict]:
    summary = json.loads(Path(summary_path).read_text())
    with np.load(curves_path) as z:
        curves = {k: z[k] for k in z.files}
    return summary, curves


# ---------------------------------------------------------------------- the document
def _fmt_set(changes: dict, prefix: str = "") -> str:
    parts = []
    for k, v in changes.items():
        if isinstance(v, dict):
            parts.append(_fmt_set(v, f"{prefix}{k}."))
        else:
            parts.append(f"{prefix}{k} = {v}")
    return ", ".join(p for p in parts if p) or "nothing (the main configuration)"


def _behaviour_cell(b: dict) -> str:
    d = b["behaviours"]
    return (f"sit {_num(d['sit']['discounted'])}, fall {_num(d['fall']['discounted'])}, stand "
            f"{_num(d['stand']['discounted'])}: **{b['best_discounted']}**")


def _stages(o: dict) -> str:
    return " / ".join(str(o["stages"][st]) for st in (1, 2, 3))


def _cost(o: dict) -> str:
    return "—" if o["wall_s"] is None else f"{o['wall_s'] / 60:.0f}"


def map_table(cells: list[dict]) -> list[str]:
    """cells: dicts with name, what, behaviours, outcomes (method -> outcome)."""
    L = ["| cell | what changes | first by the discounted return (sit, fall, stand) | method | stands after "
         "training (95 % CI) | runs that stood in a training trial | training trials that stood, last tenth | "
         "max breast height [m]: best trial / last tenth (mean over runs) | runs reaching stage i / ii / iii | "
         "actor units | steps per trial, last tenth | wall time of the runs, summed [min] |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        for method, o in c["outcomes"].items():
            L.append(f"| {c['name']} | {c['what']} | {_behaviour_cell(c['behaviours'])} | {method.upper()}-GSBFN | "
                     f"{success_cell(o['stood'], o['runs'])} | {o['stood_any_trial']}/{o['runs']} | "
                     f"{o['stood_last_tenth']:.3f} | {o['max_height_best']:.3f} / {o['max_height_last_tenth']:.3f} | "
                     f"{_stages(o)} | {o['n_actor']:.0f} | {o['steps_last_tenth']:.0f} | {_cost(o)} |")
    return L


def map_summary(cells: list[dict]) -> str:
    """The map in two sentences: how many runs stand, how many stood in some training trial, the
    highest breast height reached and where, and which cells reached stage ii (rose, then fell forward)."""
    rows = [(c["name"], m, o) for c in cells for m, o in c["outcomes"].items()]
    runs = sum(o["runs"] for _, _, o in rows)
    stood = sum(o["stood"] for _, _, o in rows)
    any_trial = sum(o["stood_any_trial"] for _, _, o in rows)
    name, method, best = max(rows, key=lambda r: r[2]["max_height_best"])
    rising = sorted({n for n, _, o in rows if o["stages"][2]})
    return (f"Over all {len(cells)} cells, {stood} of {runs} runs stand after training and {any_trial} stood "
            f"in some training trial. The highest breast height, as a mean over a cell's runs of each run's best "
            f"trial, is {best['max_height_best']:.3f} m ({name}, {method.upper()}-GSBFN); stage ii (rose, then fell "
            f"forward) appears in {len(rising)} cells" + (f" ({', '.join(rising)})" if rising else "") + ".")


def units_tables(sets: list[tuple[str, dict]]) -> list[str]:
    """Two tables, a row per (run set, method): where the actor's units lie after training, and
    which trials (by Fig. 10 stage) allocated them. sets: (label, unit_spread(...))."""
    L = ["Where the actor's units lie after training (median over runs of each run's 5th / 50th / 95th "
         "percentile of the centres, per entry of s, Eq. 15):", "",
         "| runs | method | " + " | ".join(STATE_NAMES) + " |", "|---|---|" + "---|" * len(STATE_NAMES)]
    for name, spread in sets:
        for method, m in spread.items():
            p = np.array(m["centre_percentiles"])
            cells = (["no units"] * len(STATE_NAMES) if p.size == 0 else
                     [f"{p[0, j]:.2f} / {p[1, j]:.2f} / {p[2, j]:.2f}" for j in range(p.shape[1])])
            L.append(f"| {name} | {method.upper()}-GSBFN | " + " | ".join(cells) + " |")
    L += ["", "Allocations by the stage of the trial they happened in (all runs of a set together; stage 0: "
          "neither fell nor stood, i falls backward, ii rises then falls forward, iii stands):", "",
          "| runs | method | trials | actor units allocated | per trial | stage 0: trials, units per trial | "
          "stage i | stage ii | stage iii |", "|---|---|---|---|---|---|---|---|---|"]
    for name, spread in sets:
        for method, m in spread.items():
            cells = []
            for st in range(4):
                t, a = m["stage_trials"][st], m["stage_alloc"][st]
                cells.append(f"{t}, {a / t:.2f}" if t else "0, —")
            L.append(f"| {name} | {method.upper()}-GSBFN | {m['trials']} | {m['alloc']} | "
                     f"{m['alloc'] / max(1, m['trials']):.2f} | " + " | ".join(cells) + " |")
    return L


def units_section(unit_files: dict | None) -> list[str]:
    """'Where the units go' from units.json files (run-set label -> path); nothing without any."""
    if not unit_files:
        return []
    sets = [(name, json.loads(Path(path).read_text())) for name, path in unit_files.items()]
    return ["## Where the units go", ""] + units_tables(sets) + [""]


def plot_map(cells: list[dict], l_stand: float, out_png: Path):
    """Per cell and method: the runs that stand after training (Wilson interval) and the mean
    breast height of the last tenth of trials per run."""
    rows = [(c["name"], m, o) for c in cells for m, o in c["outcomes"].items()]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(max(6.0, 0.55 * len(rows) + 2.0), 6.0), sharex=True)
    x = np.arange(len(rows))
    for i, (_, method, o) in enumerate(rows):
        st = METHOD_STYLE[method]
        e = success_interval(o["stood"], o["runs"])
        ax1.bar(i, e.value, color=st["color"], alpha=0.7, yerr=[[e.value - e.low], [e.high - e.value]], capsize=2)
        ax1.plot(i, o["stood_any_trial"] / o["runs"], "k^", ms=4)
        ax2.bar(i, o["max_height_last_tenth"], color=st["color"], alpha=0.7)
        ax2.plot(i, o["max_height_best"], "kv", ms=4)
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("runs standing after training")
    ax1.plot([], [], "k^", ms=4, label="runs that stood in some training trial")
    ax1.legend(fontsize=7, loc="upper left")
    ax2.axhline(l_stand, color="0.4", lw=0.8, ls="--")
    ax2.text(len(rows) - 0.5, l_stand, "l_stand", fontsize=7, ha="right", va="bottom")
    ax2.set_ylabel("max breast height [m]")
    ax2.plot([], [], "kv", ms=4, label="best trial (mean over runs)")
    ax2.legend(fontsize=7, loc="lower left")
    ax2.set_ylim(0.15, l_stand + 0.03)
    ax2.set_xticks(x, [f"{n} ({m.upper()})" for n, m, _ in rows], rotation=40, ha="right", fontsize=7)
    ax1.set_title("The humanoid under each reading (bars: last tenth of trials; colour: method)", fontsize=9)
    save(fig, out_png)


def write_humanoid_map(cfg: dict, cells: list[dict], main_behaviours: Path, out_md: Path, out_png: Path,
                       unit_files: dict | None = None, notice: str = ""):
    """paper_report/humanoid_map.md and its figure.

    cells: per map cell {name, about, set, summary, curves, behaviours} (paths); unit_files:
    cell name -> its runs' units.json."""
    hm, env = cfg["humanoid_map"], cfg["humanoid"]["env"]
    loaded, summaries = [], []
    for c in cells:
        summary, curves = _load_cell(c["summary"], c["curves"])
        summaries.append(summary)
        loaded.append({"name": c["name"], "what": c.get("about") or _fmt_set(c["set"]),
                       "behaviours": json.loads(Path(c["behaviours"]).read_text()),
                       "outcomes": {m: outcome(summary, curves, m) for m in ("a", "ae") if m in summary["methods"]}})
    cost = sum(o["wall_s"] or 0.0 for c in loaded for o in c["outcomes"].values())
    steps = sum(o["total_steps"] for c in loaded for o in c["outcomes"].values())
    fig_rel = os.path.relpath(Path(out_png).parent, Path(out_md).parent)
    L = ["# The humanoid under other readings of Sec. 4.2", "",
         f"Generated by `snakemake -j2 humanoid_map` from the runs it trained ({made_by(summaries)}); "
         "do not edit by hand.", "",
         f"Each cell is one reading of the paper ([glossary](../docs/glossary.md)), screened with {', '.join(m.upper() + '-GSBFN' for m in hm['methods'])} "
         f"on {hm['seeds']} seeds × {hm['trials']} trials (the cell's `set` over config.yaml's humanoid section: "
         f"`humanoid_map.cells`). All cells together: {len(loaded)} cells, {steps:,} control steps, "
         f"{cost / 3600:.1f} hours of the runs' wall time, summed (each run holds one core).", ""]
    if hm["protocol"]:
        many = len(hm["protocol"]) > 1
        L += [f"The cell{'s' if many else ''} {', '.join(f'`{n}`' for n in hm['protocol'])} (`humanoid_map.protocol`) "
              f"{'are' if many else 'is'} also run at the paper's protocol, where every humanoid claim is re-tested: "
              "[humanoid_protocol.md](humanoid_protocol.md) (`snakemake -j2 humanoid_protocol`).", ""]
    L += ["## What each reading makes optimal", "", BEHAVIOURS_TEXT, ""]
    main_b = json.loads(Path(main_behaviours).read_text())
    L += behaviours_table([("main (config.yaml)", "—", main_b)]
                          + [(c["name"], c["what"], c["behaviours"]) for c in loaded])
    L += ["", "## The map", "",
          "Stands after training: the headline criterion (`success.criterion`) of each run. Max breast height: "
          f"per trial (l_stand = {env['l_stand']} m upright, {main_b['behaviours']['sit']['max_height']:.3f} m "
          f"sitting, below l_down = {env['l_down']} m fallen). Stages as Fig. 10 (i falls backward, ii rises then "
          "falls forward, iii stands); cost: the runs' wall time, summed.", ""]
    L += ["", map_summary(loaded), ""] + map_table(loaded)
    L += ["", f"![the map]({fig_rel}/{Path(out_png).name})", ""]
    L += units_section(unit_files)
    write_page(out_md, "\n".join(L) + "\n", notice)
    plot_map(loaded, float(env["l_stand"]), out_png)


def write_humanoid_protocol(cfg: dict, protocol: list[dict], out_md: Path, unit_files: dict | None = None,
                            notice: str = ""):
    """paper_report/humanoid_protocol.md: every humanoid claim re-tested, with the report's verdict
    rule, under each reading of humanoid_map.protocol run at the paper's protocol.

    protocol: per reading {name, about, set, summary, behaviours}; unit_files: reading -> units.json."""
    summaries = [json.loads(Path(p["summary"]).read_text()) for p in protocol]
    L = ["# The humanoid's claims re-tested under other readings of Sec. 4.2", "",
         f"Generated by `snakemake -j2 humanoid_protocol` from the runs it trained ({made_by(summaries)}); "
         "do not edit by hand. The readings are cells of [humanoid_map.md](humanoid_map.md) (`humanoid_map.protocol`), each run "
         "on the main seeds with both methods and `humanoid.trials` trials.", "", VERDICT_RULE, ""]
    for p, s in zip(protocol, summaries):
        L += humanoid_section(cfg, s, ".", title=f"Reading `{p['name']}`: {p.get('about') or _fmt_set(p['set'])}",
                              level=2, figures=False, behaviours=json.loads(Path(p["behaviours"]).read_text()),
                              reading=p["name"])
    L += units_section(unit_files)
    write_page(out_md, "\n".join(L) + "\n", notice)
