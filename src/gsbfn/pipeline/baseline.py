"""The fixed-grid baseline's part of the report: its table beside A-GSBFN and AE-GSBFN on the maze,
the count the humanoid's 8-D state would need, and its figure (the grid itself: learner/grid.py)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..core.files import atomic_write_bytes
from .data import made_by, with_notice
from ..core.paper import PAPER, PAPER_TRIAL
from ..core.stats import fisher_two_sided, success_interval
from ..run.spec import humanoid_grid, maze_grid
from ..tasks.humanoid import STATE_NAMES
from .figures.common import ACTOR_COLOR, CRITIC_COLOR, METHOD_STYLE, plt, save

BASELINE_METHODS = ("grid", "a", "ae")
LABEL = {"grid": "fixed grid", "a": "A-GSBFN", "ae": "AE-GSBFN"}


def _fmt_num(v: float) -> str:
    return f"{v:.3g}"


def baseline_section(cfg: dict, main_summary: dict, grid_summary: dict, fig_rel: str | None, level: str = "##") -> list[str]:
    """The baseline table: units and success of the grid, A-GSBFN and AE-GSBFN on the maze (the
    same seeds), Fisher's exact test of the grid against each, and the humanoid's 8-D grid count."""
    m = {**main_summary["methods"], "grid": grid_summary["methods"]["grid"]}
    have = [x for x in BASELINE_METHODS if x in m]
    mz = cfg["maze"]
    g = maze_grid(mz)
    net = mz["network"]
    k = {x: sum(m[x]["success"]) for x in have}
    n = {x: len(m[x]["success"]) for x in have}
    crit = m["grid"]["criterion"]
    L = [f"{level} Baseline: a fixed grid (the 'grid allocation' the paper argues against)", "",
         f"Both networks of the fixed grid start with {g.count} units ({' × '.join(map(str, g.shape))}, spacing "
         f"{' × '.join(f'{h:.3f}' for h in g.spacing)}) on a regular grid over the arena {mz['layout']['arena']}, with "
         f"zero weights, and never allocate or eliminate. The spacing is the resolution A-GSBFN's allocation test "
         f"(Eq. 10) guarantees where the agent goes: every state of the arena has max_i a_i(s) ≥ a_min = "
         f"{net['a_min']:g} for M = diag({', '.join(f'{v:g}' for v in net['shape'])}); the walls are ignored "
         f"(a unit's activation reaches across a wall, as an allocated unit's does). Same seeds ({_seed_range(m['grid']['seeds'])}), trials ({m['grid']['trials']}) "
         f"and learning parameters as the main runs; success by `maze.success.criterion: {crit}`.", "",
         "| method | units, actor / critic (mean ± s.d. over runs) | success [95 % Wilson] | Fisher p vs A-GSBFN | "
         "Fisher p vs AE-GSBFN |", "|---|---|---|---|---|"]
    for x in have:
        ci = success_interval(k[x], n[x])
        ps = [("—" if y == x or y not in k else f"{fisher_two_sided(k[x], n[x], k[y], n[y]):.3f}") for y in ("a", "ae")]
        units = " / ".join(f"{np.mean(m[x][c]):.0f} ± {np.std(m[x][c], ddof=1) if n[x] > 1 else 0.0:.0f}"
                           for c in ("n_actor", "n_critic"))
        L.append(f"| {LABEL[x]} | {units} | {k[x]}/{n[x]} [{ci.low:.2f}, {ci.high:.2f}] | {ps[0]} | {ps[1]} |")
    h = humanoid_grid(cfg)
    hn = cfg["humanoid"]["network"]
    box = cfg["baseline"]["humanoid_box"]
    L += ["", f"**The same resolution in the humanoid's 8-D state** (Eq. 15; a_min = {hn['a_min']:g}, M = diag("
          f"{', '.join(f'{v:g}' for v in hn['shape'])}), the box `baseline.humanoid_box` below): "
          f"**{h.count:,} units per network** ({' × '.join(map(str, h.shape))}), against the paper's "
          f"{PAPER['humanoid_counts'][0]} at trial {PAPER_TRIAL['humanoid']} and the maze grid's {g.count}. No "
          f"dimension needs more than {max(h.shape)} cells, yet eight of them multiply: the curse of "
          f"dimensionality, which allocation escapes by covering only the states the robot visits.", "",
          "| entry of s | low | high | cells | spacing |", "|---|---|---|---|---|"]
    for name, (lo, hi), cells, sp in zip(STATE_NAMES, box, h.shape, h.spacing):
        unit = "rad/s" if "̇" in name else "rad"
        L.append(f"| {name} [{unit}] | {_fmt_num(lo)} | {_fmt_num(hi)} | {cells} | {sp:.3f} |")
    L += ["", "The box: joint angles within the model's joint limits, every rate within the commanded joint speed "
          "u_max/dt, the trunk pitch within ±π/2 (the ledger gives the reasons). A wider box only adds cells.", ""]
    if fig_rel is not None:
        L += [f"![fixed grid vs A-GSBFN and AE-GSBFN]({fig_rel}/baseline.png)", ""]
    return L


def _seed_range(seeds: list[int]) -> str:
    return f"{seeds[0]}–{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])


def write_baseline(cfg: dict, main_summary, grid_summary, out_md, out_png, notice: str = ""):
    """paper_report/baseline.md (the report's baseline section on its own) and figures/baseline.png."""
    main = json.loads(Path(main_summary).read_text())
    grid = json.loads(Path(grid_summary).read_text())
    fig_rel = os.path.relpath(Path(out_png).parent, Path(out_md).parent)
    L = ["# The fixed-grid baseline", "",
         f"Generated by the pipeline (`snakemake -j2`) from its runs ({made_by([main, grid])}); do not edit.", ""]
    L += baseline_section(cfg, main, grid, fig_rel)[2:]
    atomic_write_bytes(out_md, with_notice("\n".join(L) + "\n", notice).encode())
    baseline_figure(cfg, main, grid, out_png)


def baseline_figure(cfg: dict, main: dict, grid: dict, out_png):
    """Success (95 % Wilson intervals) and final units per network of the grid, A-GSBFN and AE-GSBFN."""
    m = {**main["methods"], "grid": grid["methods"]["grid"]}
    have = [x for x in BASELINE_METHODS if x in m]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    x = np.arange(len(have))
    est = [success_interval(sum(m[h]["success"]), len(m[h]["success"])) for h in have]
    ax1.bar(x, [e.value for e in est], color=[METHOD_STYLE[h]["color"] for h in have], alpha=0.8,
            yerr=[[e.value - e.low for e in est], [e.high - e.value for e in est]], capsize=3, error_kw={"lw": 0.8})
    for xi, h, e in zip(x, have, est):
        ax1.text(xi, 0.03, f"{sum(m[h]['success'])}/{len(m[h]['success'])}", ha="center", color="white", fontsize=8)
    ax1.set_xticks(x, [METHOD_STYLE[h]["label"] for h in have])
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("runs that reach G")
    ax1.set_title("Success (95 % Wilson intervals)", fontsize=9)
    for off, col, color in ((-0.18, "n_actor", ACTOR_COLOR), (0.18, "n_critic", CRITIC_COLOR)):
        vals = [np.asarray(m[h][col], dtype=float) for h in have]
        ax2.bar(x + off, [v.mean() for v in vals], width=0.36, color=color, label=col[2:],
                yerr=[v.std(ddof=1) if len(v) > 1 else 0.0 for v in vals], capsize=2, error_kw={"lw": 0.8})
    ax2.set_xticks(x, [METHOD_STYLE[h]["label"] for h in have])
    ax2.set_ylabel("units after the last trial (mean ± s.d.)")
    ax2.set_title(f"Units; the humanoid's 8-D grid would need {humanoid_grid(cfg).count:,}", fontsize=9)
    ax2.legend(fontsize=8)
    save(fig, out_png)
