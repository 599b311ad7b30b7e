"""The positive control's runs aggregated (summary.json, curves.npz), its Markdown section, the
report paper_report/positive_control.md and figures/positive_control.png. Reads result files
only (no torch)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ...core.files import atomic_write_bytes, atomic_write_json, npz_bytes, read_trials_csv
from ...core.stats import success_interval
from ..data import made_by, with_notice

EPISODE_COLUMNS = ("episode", "env_steps", "steps", "return", "success", "fell", "max_height", "final_height",
                   "final_pitch", "stage")
GYM_EPISODE_COLUMNS = ("episode", "env_steps", "steps", "return", "terminated")
"""episodes.csv of our PPO on a ladder rung."""
STAGES = (1, 2, 3)
CURVE_COLUMNS = ("env_steps", "steps", "return", "success", "max_height", "stage")
STAGE_NAMES = {0: "none of i–iii", 1: "i (falls backward)", 2: "ii (rises, falls forward)", 3: "iii (stands)"}


def gym_training_summary(rows: list[dict]) -> dict:
    """What a ladder rung's training episodes reached: their count and the last tenth's mean return."""
    tenth = rows[-max(1, len(rows) // 10):]
    return {"episodes": len(rows),
            "mean_return_last_tenth": float(np.mean([r["return"] for r in tenth])) if rows else None}


def training_summary(rows: list[dict]) -> dict:
    """What the training episodes reached (rows of episodes.csv as dicts)."""
    n = len(rows)
    if n == 0:
        return {"episodes": 0, "episodes_stood": 0, "fraction_stood": None, "max_height": None,
                "max_height_env_steps": None, "first_stage": {str(k): None for k in STAGES},
                "stage_counts": {str(k): 0 for k in (0, *STAGES)}, "mean_steps_last_tenth": None,
                "mean_return_last_tenth": None}
    best = max(rows, key=lambda r: r["max_height"])
    tenth = rows[-max(1, n // 10):]
    first = {}
    for k in STAGES:
        r = next((r for r in rows if r["stage"] == k), None)
        first[str(k)] = None if r is None else {"episode": int(r["episode"]), "env_steps": int(r["env_steps"])}
    stood = int(sum(int(r["success"]) for r in rows))
    return {
        "episodes": n,
        "episodes_stood": stood,
        "fraction_stood": stood / n,
        "max_height": float(best["max_height"]),
        "max_height_env_steps": int(best["env_steps"]),
        "first_stage": first,
        "stage_counts": {str(k): int(sum(int(r["stage"]) == k for r in rows)) for k in (0, *STAGES)},
        "mean_steps_last_tenth": float(np.mean([r["steps"] for r in tenth])),
        "mean_return_last_tenth": float(np.mean([r["return"] for r in tenth])),
    }


# ---------------------------------------------------------------------- aggregate
SAME_ACROSS_SEEDS = ("algorithm", "reading", "about", "set", "gamma", "gamma_from", "ppo", "humanoid", "env_steps")


def aggregate(run_dirs: list[Path], out_summary: Path, out_curves: Path) -> dict:
    """summary.json: per reading, per seed, what the trained policy does and what training
    reached, with steps, wall times and machines; curves.npz: `{reading}__seed{N}__{column}` of
    the training episodes (CURVE_COLUMNS) and `{reading}__seed{N}__eval_y`, the evaluation
    episode's breast height per control step."""
    by_reading: dict[str, list] = {}
    for d in sorted((Path(d) for d in run_dirs), key=str):
        run = json.loads((d / "run.json").read_text())
        by_reading.setdefault(run["reading"], []).append((d, run))
    summary: dict = {"readings": {}, "code_revisions": set(), "versions": {}, "interim": False}
    curves: dict = {}
    for name, runs in by_reading.items():
        runs.sort(key=lambda dr: dr[1]["seed"])
        spec0 = runs[0][1]["spec"]
        for d, run in runs[1:]:
            diff = [k for k in SAME_ACROSS_SEEDS if run["spec"].get(k) != spec0.get(k)]
            if diff:
                raise ValueError(f"{d}: reading {name!r} was trained with other {', '.join(diff)} than {runs[0][0]}")
        seeds = [run["seed"] for _, run in runs]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"reading {name!r}: seeds trained twice in {[str(d) for d, _ in runs]}")
        env = spec0["humanoid"]["env"]
        summary["readings"][name] = {
            "about": spec0["about"], "set": spec0["set"], "algorithm": spec0["algorithm"],
            "gamma": spec0["gamma"], "gamma_from": spec0["gamma_from"], "ppo": spec0["ppo"],
            "env": {k: env[k] for k in ("dt", "t_total", "l_stand", "l_down", "rise_height", "success_tol",
                                        "reward_reading", "reward_scale", "failure_weight") if k in env},
            "env_steps_budget": spec0["env_steps"],
            "seeds": seeds,
            "stands": [bool(run["evaluation"]["success"]) for _, run in runs],
            "evaluation": [run["evaluation"] for _, run in runs],
            "training": [run["training"] for _, run in runs],
            "env_steps": [run["env_steps"] for _, run in runs],
            "wall_time_s": [run["wall_time_s"] for _, run in runs],
            "learn_time_s": [run["learn_time_s"] for _, run in runs],
            "us_per_step": [run["us_per_step"] for _, run in runs],
            "machines": sorted({run["machine"] for _, run in runs}),
            "run_dirs": [str(d) for d, _ in runs],
        }
        for d, run in runs:
            summary["interim"] |= bool(run.get("interim", False))
            summary["code_revisions"].add(run["code_revision"])
            for pkg in ("stable-baselines3", "torch"):
                summary["versions"].setdefault(pkg, set()).add(run["versions"].get(pkg))
            cols = read_trials_csv(d / "episodes.csv") if run["episodes"] else {c: np.zeros(0) for c in CURVE_COLUMNS}
            for c in CURVE_COLUMNS:
                curves[f"{name}__seed{run['seed']}__{c}"] = np.asarray(cols[c], dtype=np.float64)
            with np.load(d / "evaluation.npz") as ev:
                curves[f"{name}__seed{run['seed']}__eval_y"] = ev["y"]
    summary["code_revisions"] = sorted(summary["code_revisions"])
    summary["versions"] = {k: sorted(str(x) for x in v) for k, v in summary["versions"].items()}
    atomic_write_bytes(out_curves, npz_bytes(curves))
    atomic_write_json(out_summary, summary)
    return summary


# ---------------------------------------------------------------------- report
def _mean(values) -> float:
    return float(np.mean([float(v) for v in values]))


def _fmt_s(seconds: list) -> str:
    known = [s for s in seconds if s is not None]
    if not known:
        return "—"
    lo, hi = min(known) / 60, max(known) / 60
    return f"{lo:.0f} min" if round(lo) == round(hi) else f"{lo:.0f}–{hi:.0f} min"


def _first_stage(training: list[dict], k: int) -> str:
    """The first episode of stage k per seed (— where it never happened)."""
    cells = []
    for t in training:
        f = t["first_stage"][str(k)]
        cells.append("—" if f is None else f"{f['episode']:,}")
    return " / ".join(cells)


def _gsbfn_rows(gsbfn_summary: Path | None) -> tuple[list[str], str]:
    """Table rows of the GSBFN main runs (A-GSBFN, AE-GSBFN), and a note on where they come from."""
    if gsbfn_summary is None or not Path(gsbfn_summary).exists():
        where = f" (`{gsbfn_summary}`)" if gsbfn_summary is not None else ""
        return [], (f"The GSBFN main runs' summary{where} was not there when this was written, so their numbers are "
                    "not beside PPO's here; the main report (paper_report/README.md, Humanoid) has them.")
    s = json.loads(Path(gsbfn_summary).read_text())
    curves_path = Path(gsbfn_summary).with_name("curves.npz")
    curves = dict(np.load(curves_path)) if curves_path.exists() else {}
    rows = []
    for method, label in (("a", "A-GSBFN"), ("ae", "AE-GSBFN")):
        m = s["methods"].get(method)
        if m is None:
            continue
        k, n = sum(m["success"]), len(m["success"])
        e = success_interval(k, n)
        if f"{method}_success" in curves:
            stood = f"{float(np.mean(curves[f'{method}_success'])):.4f}"
            height = f"{float(np.max(curves[f'{method}_max_height'])):.3f}"
        else:
            stood = height = "—"
        first = ", ".join(
            f"{sum(t is not None for t in m['first_stage_trial'][str(st)])}/{n}" for st in STAGES) \
            if "first_stage_trial" in m else "—"
        steps = f"{_mean(m['total_steps']) / 1e6:.2f} M"
        rows.append(f"| {label} (main runs, {m['trials']} trials) | {n} | {k}/{n} [{e.low:.2f}, {e.high:.2f}] | "
                    f"{stood} | {height} | {first} | {steps} | {_fmt_s(m['wall_time_s'])} |")
    return rows, f"GSBFN rows: `{gsbfn_summary}` (criterion {s['methods'][next(iter(s['methods']))]['criterion']})."


def _reward_reading(env: dict) -> str:
    parts = [f"`{env['reward_reading']}`"]
    if "reward_scale" in env:
        parts.append(f"running term `{env['reward_scale']}`")
    if "failure_weight" in env:
        parts.append(f"failure weight {env['failure_weight']:g}")
    return ", ".join(parts)


def positive_control_section(summary_path: str | Path, gsbfn_summary: str | Path | None = None,
                             figure: str | None = None, level: str = "##", note: str | None = None) -> str:
    """The positive control as a Markdown section (heading `level`): what was trained, the
    stand-up rate of the trained policies per reading with 95 % Wilson intervals, what training
    reached (episodes that stood, the highest breast height, the Fig. 10 stages), what it cost,
    beside the GSBFN main runs when their summary.json is given and exists; `figure`: a path
    (relative to the Markdown file) of figures/positive_control.png to show; `note`: a paragraph
    put first (e.g. which runs are still missing)."""
    s = json.loads(Path(summary_path).read_text())
    R = s["readings"]
    sub = level + "#"
    sb3 = ", ".join(s["versions"].get("stable-baselines3", [])) or "?"
    torch_v = ", ".join(s["versions"].get("torch", [])) or "?"
    L = [f"{level} Positive control: PPO on the same environment", "",
         f"Stable-Baselines3 {sb3} PPO (torch {torch_v}, CPU, one thread) trained on the GSBFN runs' own "
         "`HumanoidStandUpEnv`, built from the same validated humanoid section (`gsbfn.run.trial.task_env`), under "
         "each reading of `positive_control.readings`. The policy acts in [-1, 1], rescaled to the env's "
         "±u_max; PPO's discount per control step is the reading's own γ of Eq. (2) unless the configuration "
         "sets a number. **Stands** means the trained policy's deterministic (mean-action) episode from the "
         "sitting start stands at t_total, the test of the GSBFN runs' `greedy_rollout` criterion. A PPO that "
         "stands shows the task learnable as modelled (so GSBFN's failure there is the learner's); a PPO that "
         "does not leaves the task itself in doubt under that reading.", ""]
    if note:
        L += [note, ""]
    if s.get("interim"):
        done = ", ".join(f"`{n}` {', '.join(f'{x:,}' for x in r['env_steps'])} of {r['env_steps_budget']:,}"
                         for n, r in R.items())
        L += [f"**Interim: the runs are still training.** These are their checkpoints (env steps per seed: {done}); "
              "the trained policy is the policy at the checkpoint, evaluated without exploration. "
              "`snakemake -j2 positive_control` resumes the runs and rewrites this.", ""]
    if figure:
        L += [f"![PPO on the humanoid: breast height in training and in the trained policy's episode]({figure})", ""]
    L += [f"{sub} Stand-up rate and what training reached", "",
          "| learner | runs | stands (trained policy) [95 % Wilson] | fraction of training episodes that stood | "
          "highest breast height in training [m] | runs reaching stage i, ii, iii | env steps per run | "
          "wall time per run |", "|---|---|---|---|---|---|---|---|"]
    for name, r in R.items():
        n, k = len(r["seeds"]), sum(r["stands"])
        e = success_interval(k, n)
        tr = r["training"]
        episodes = sum(t["episodes"] for t in tr)
        stood = sum(t["episodes_stood"] for t in tr) / episodes if episodes else float("nan")
        heights = [t["max_height"] for t in tr if t["max_height"] is not None]
        reached = ", ".join(f"{sum(t['first_stage'][str(st)] is not None for t in tr)}/{n}" for st in STAGES)
        L.append(f"| PPO, reading `{name}` (γ = {r['gamma']:.6g}) | {n} | {k}/{n} [{e.low:.2f}, {e.high:.2f}] | "
                 f"{stood:.4f} | {max(heights):.3f} | {reached} | {_mean(r['env_steps']) / 1e6:.2f} M | "
                 f"{_fmt_s(r['wall_time_s'])} |" if heights else
                 f"| PPO, reading `{name}` | {n} | {k}/{n} [{e.low:.2f}, {e.high:.2f}] | — | — | — | "
                 f"{_mean(r['env_steps']) / 1e6:.2f} M | {_fmt_s(r['wall_time_s'])} |")
    grows, gnote = _gsbfn_rows(Path(gsbfn_summary) if gsbfn_summary is not None else None)
    L += grows + [""]
    first = next(iter(R.values()))["env"]
    L += [f"Breast height upright l_stand = {first['l_stand']} m; stage ii needs {first['rise_height']} m "
          f"(`humanoid.env.rise_height`); standing needs |y − l_stand| ≤ {first['success_tol']} m at "
          f"t_total = {first['t_total']} s. {gnote}", ""]

    L += [f"{sub} Per run", "",
          "| reading | seed | trained policy: stands, steps, return, highest breast height [m], stage | "
          "training episodes (stood) | highest breast height in training [m] (at env step) | first episode of "
          "stage i / ii / iii | episode length, last tenth (steps) | env steps | wall time | µs per env step |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in R.items():
        for seed, ev, t, steps, wall, us in zip(r["seeds"], r["evaluation"], r["training"], r["env_steps"],
                                               r["wall_time_s"], r["us_per_step"]):
            high = "—" if t["max_height"] is None else f"{t['max_height']:.3f} ({t['max_height_env_steps']:,})"
            last = "—" if t["mean_steps_last_tenth"] is None else f"{t['mean_steps_last_tenth']:.0f}"
            firsts = " / ".join("—" if t["first_stage"][str(k)] is None else f"{t['first_stage'][str(k)]['episode']:,}"
                                for k in STAGES)
            L.append(f"| `{name}` | {seed} | {'yes' if ev['success'] else 'no'}, {ev['steps']}, {ev['return']:.0f}, "
                     f"{ev['max_height']:.3f}, {STAGE_NAMES[int(ev['stage'])]} | {t['episodes']:,} "
                     f"({t['episodes_stood']:,}) | {high} | {firsts} | {last} | {steps:,} | "
                     f"{'—' if wall is None else f'{wall / 60:.1f} min'} | {'—' if us is None else f'{us:.0f}'} |")
    L.append("")

    L += [f"{sub} Readings and settings", ""]
    for name, r in R.items():
        p = r["ppo"]
        changes = json.dumps(r["set"], sort_keys=True) if r["set"] else "nothing (config.yaml's humanoid section)"
        L.append(f"- `{name}`: {r['about'] or '(no description)'}; changes {changes}; γ = {r['gamma']:.6g} per "
                 f"control step, {r['gamma_from']}; Eq. (17) read as {_reward_reading(r['env'])}; budget "
                 f"{r['env_steps_budget']:,} env steps per run (whole rollouts of {p['n_envs']} × {p['n_steps']}); machine: "
                 f"{'; '.join(r['machines'])}.")
    p = next(iter(R.values()))["ppo"]
    L += ["", f"PPO: learning rate {p['learning_rate']:g}, {p['n_envs']} env copies × n_steps {p['n_steps']} per "
          f"update, batch {p['batch_size']}, "
          f"{p['n_epochs']} epochs, GAE λ {p['gae_lambda']:g}, clip {p['clip_range']:g}, entropy {p['ent_coef']:g}, "
          f"value coefficient {p['vf_coef']:g}, gradient norm {p['max_grad_norm']:g}, log σ₀ {p['log_std_init']:g}, "
          f"networks {p['net_arch']} (tanh), observations normalized: {'yes' if p['normalize_observation'] else 'no'}, "
          f"rewards scaled: {'yes' if p['normalize_reward'] else 'no'} (positive_control.ppo in config.yaml). "
          f"Runs trained by {made_by([s])}.", ""]
    return "\n".join(L)


def write_report(summary_path: Path, curves_path: Path, out_md: Path, out_png: Path,
                 gsbfn_summary: Path | None = None, note: str | None = None, notice: str = "") -> None:
    """paper_report/positive_control.md (the section on its own) and figures/positive_control.png."""
    fig_rel = os.path.relpath(Path(out_png), Path(out_md).parent)
    body = positive_control_section(summary_path, gsbfn_summary, figure=fig_rel, level="#", note=note)
    head, rest = body.split("\n", 1)
    summary = json.loads(Path(summary_path).read_text())
    made = ("Written while the runs trained, from their checkpoints (`gsbfn positive-control snapshot`, then "
            "`aggregate` and `report`); `snakemake -j2 positive_control` rewrites it when they are done"
            if summary.get("interim") else "Generated by `snakemake -j2 positive_control` from its runs")
    text = head + f"\n\n{made}; do not edit.\n" + rest + "\n"
    atomic_write_bytes(out_md, with_notice(text, notice).encode())
    plot(summary, curves_path, out_png)


def plot(summary: dict, curves_path: Path, out_png: Path) -> None:
    """Per reading: the highest breast height of each training episode against env steps (a
    running mean over 50 episodes per seed), and the trained policy's breast height over its
    evaluation episode per seed; l_stand, the stage-ii height and l_down drawn across."""
    from ..figures.common import moving_average, plt, save

    R = summary["readings"]
    with np.load(curves_path) as z:
        curves = {k: z[k] for k in z.files}
    fig, axes = plt.subplots(len(R), 2, figsize=(9.0, 3.0 * len(R)), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for row, (name, r) in zip(axes, R.items()):
        env = r["env"]
        k, n = sum(r["stands"]), len(r["stands"])
        for i, seed in enumerate(r["seeds"]):
            c = colors[i % len(colors)]
            x = curves[f"{name}__seed{seed}__env_steps"]
            h = curves[f"{name}__seed{seed}__max_height"]
            if len(h):
                row[0].plot(x / 1e6, h, ".", color=c, ms=1.0, alpha=0.15, rasterized=False)
                row[0].plot(x / 1e6, moving_average(h, 50), color=c, lw=1.0, label=f"seed {seed}")
            y = curves[f"{name}__seed{seed}__eval_y"]
            stands = "stands" if r["stands"][i] else "does not stand"
            row[1].plot(np.arange(1, len(y) + 1) * env["dt"], y, color=c, lw=1.0, label=f"seed {seed}: {stands}")
        for ax in row:
            for level, style, label in ((env["l_stand"], "-", "l_stand"), (env["rise_height"], "--", "stage ii height"),
                                        (env["l_down"], ":", "l_down")):
                ax.axhline(level, color="0.4", ls=style, lw=0.8)
                ax.text(1.0, level, f" {label}", transform=ax.get_yaxis_transform(), fontsize=7, va="center",
                        color="0.3")
            ax.set_ylim(0.1, 0.4)
        row[0].set_xlabel("env steps [million]")
        row[0].set_ylabel("highest breast height [m]")
        row[0].set_title(f"{name}: training episodes (dots; lines: mean of 50)", fontsize=9)
        row[1].set_xlim(0, env["t_total"])
        row[1].set_xlabel("t [s]")
        row[1].set_ylabel("breast height [m]")
        row[1].set_title(f"{name}: trained policy, no exploration (stands in {k}/{n})", fontsize=9)
        row[0].legend(fontsize=7, loc="lower right")
        row[1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    save(fig, out_png)
