"""Figures 3-7 of the paper: the maze, reward and steps per trial, basis allocations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...run.spec import maze_params
from ...tasks.maze import all_walls
from .common import ACTOR_COLOR, CRITIC_COLOR, METHOD_STYLE, moving_average, plt, save, smoothing_window


def draw_maze(ax, cfg: dict):
    """Walls, S and G of the configured layout."""
    p = maze_params(cfg["maze"])
    for x1, y1, x2, y2 in all_walls(p):
        ax.plot([x1, x2], [y1, y2], color="black", lw=2.2, solid_capstyle="round", zorder=3)
    ax.add_patch(plt.Circle(p.goal, p.goal_radius, color="#c0392b", alpha=0.25, zorder=2))
    ax.plot(*p.start, "s", color="#27ae60", ms=8, zorder=4)
    ax.annotate("S", p.start, xytext=(6, -4), textcoords="offset points", fontsize=11, weight="bold")
    ax.plot(*p.goal, "*", color="#c0392b", ms=11, zorder=4)
    ax.annotate("G", p.goal, xytext=(6, -4), textcoords="offset points", fontsize=11, weight="bold")
    x0, y0, x1, y1 = p.arena
    pad = 0.02 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("$s_x$")
    ax.set_ylabel("$s_y$")
    return p


def fig3_maze(cfg, out, **_):
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    p = draw_maze(ax, cfg)
    ax.annotate("", xy=p.goal, xytext=p.start,
                arrowprops=dict(arrowstyle="->", ls="--", color="gray", lw=1))
    ax.set_title(f"Fig. 3: maze '{cfg['maze']['layout']['name']}' (straight route S→G blocked)")
    save(fig, out)


def curve_figure(curves_path, column: str, ylabel: str, title: str, out):
    c = np.load(curves_path)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for method in ("ae", "a"):
        key = f"{method}_{column}"
        if key not in c:
            continue
        data = c[key]  # (seeds, trials)
        w = smoothing_window(data.shape[1])
        sm = moving_average(data, w)
        mean = sm.mean(axis=0)
        q25, q75 = np.percentile(sm, [25, 75], axis=0)
        trials = np.arange(1, data.shape[1] + 1)
        st = METHOD_STYLE[method]
        ax.plot(trials, mean, color=st["color"], ls=st["linestyle"], lw=1.6,
                label=f"{st['label']} (mean of {data.shape[0]} runs)")
        ax.fill_between(trials, q25, q75, color=st["color"], alpha=0.15, lw=0)
    ax.set_xlabel("trial")
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title}\n(moving average over {w} trials; band: 25-75 % of runs)", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    save(fig, out)


def fig4_reward(curves, out, **_):
    curve_figure(curves, "return", "reward per trial (sum of r(t))", "Fig. 4: rewards per trial", out)


def fig5_steps(curves, out, **_):
    curve_figure(curves, "steps", "steps per trial", "Fig. 5: steps from S to G per trial", out)


def pick_run(summary: dict, method: str) -> tuple[Path, bool]:
    """The run shown in Figs. 6-7: the lowest seed that succeeded (headline criterion), else the
    run with the highest success rate over the last tenth of its trials."""
    m = summary["methods"][method]
    for d, ok in zip(m["run_dirs"], m["success"]):
        if ok:
            return Path(d), True
    best = int(np.argmax(m["success_rate_last_tenth"]))
    return Path(m["run_dirs"][best]), False


def _bases_figure(cfg, summary_path, method: str, fig_no: int, out):
    summary = json.loads(Path(summary_path).read_text())
    run_dir, ok = pick_run(summary, method)
    run = json.loads((run_dir / "run.json").read_text())
    net = np.load(run_dir / "network.npz")
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.3))
    counts = {}
    for ax, name, color in ((axes[0], "actor", ACTOR_COLOR), (axes[1], "critic", CRITIC_COLOR)):
        draw_maze(ax, cfg)
        c = net[f"{name}_centres"]
        counts[name] = len(c)
        ax.scatter(c[:, 0], c[:, 1], s=7, color=color, zorder=5, label=f"{name} centres")
        path = net["greedy_path"]
        ax.plot(path[:, 0], path[:, 1], color="#27ae60" if run["summary"]["success_greedy_rollout"] else "#8e44ad",
                lw=1.2, zorder=6, label="greedy path")
        ax.set_title(f"{name}: {len(c)} basis functions", fontsize=9)
        ax.legend(loc="lower right", fontsize=7)
    label = METHOD_STYLE[method]["label"]
    state = "a successful run" if ok else "NO successful run; best run shown"
    fig.suptitle(f"Fig. {fig_no}: allocation of basis functions with {label} "
                 f"(actor:{counts['actor']}, critic:{counts['critic']}), seed {run['seed']}, {state}",
                 fontsize=9)
    save(fig, out)


def fig6_bases_ae(cfg, summary, out, **_):
    _bases_figure(cfg, summary, "ae", 6, out)


def fig7_bases_a(cfg, summary, out, **_):
    _bases_figure(cfg, summary, "a", 7, out)
