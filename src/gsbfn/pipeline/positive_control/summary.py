"""The positive control's runs aggregated (summary.json, curves.npz), its Markdown section, the
report paper_report/positive_control.md and figures/positive_control.png, and what each reading
makes optimal for each learner (behaviours.json). Reads result files only (no torch)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ...core.files import atomic_write_bytes, atomic_write_json, npz_bytes, read_trials_csv
from ...core.results import last_tenth
from ..kit import METHOD_LABEL, success_cell, write_page
from ..data import made_by
from .spec import LEARNERS, UNDISCOUNTED_LEARNERS

OPEN_LOOP = ("cma",)
"""Rows that learn no policy: the open-loop search of the reward alone (open_loop.py)."""

EPISODE_COLUMNS = ("episode", "env_steps", "steps", "return", "success", "fell", "max_height", "final_height",
                   "final_pitch", "stage")
GYM_EPISODE_COLUMNS = ("episode", "env_steps", "steps", "return", "terminated")
"""episodes.csv of our PPO on a ladder rung."""
STAGES = (1, 2, 3)
CURVE_COLUMNS = ("env_steps", "steps", "return", "success", "max_height", "stage")
STAGE_NAMES = {0: "none of i–iii", 1: "i (falls backward)", 2: "ii (rises, falls forward)", 3: "iii (stands)"}


def gym_training_summary(rows: list[dict]) -> dict:
    """What a ladder rung's training episodes reached: their count and the last tenth's mean return."""
    tenth = last_tenth(rows)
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
    tenth = last_tenth(rows)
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


# ---------------------------------------------------------------------- what a reading makes optimal
def behaviours_table(cfg: dict, name: str, learner: str) -> dict:
    """The returns of sitting, falling at once and the scripted stand-up under a reading, ranked by
    the learner's own objective: discounted from t = 0 with its γ per control step (ARS: 1, the
    undiscounted return). Simulates the three behaviours (DART)."""
    from dataclasses import replace

    from ...run.spec import humanoid_params
    from ...tasks.humanoid.behaviours import returns_table  # DART: only where a behaviour is simulated
    from .spec import discount, reading_task_config

    gamma, gamma_from = discount(cfg, name, learner)
    params = replace(humanoid_params(reading_task_config(cfg, name)), info_sensors=False)
    return {"learner": learner, "reading": name, "gamma_from": gamma_from, **returns_table(params, gamma)}


def write_behaviours(cfg: dict, name: str, learner: str, out: Path) -> dict:
    table = behaviours_table(cfg, name, learner)
    atomic_write_json(out, table)
    return table


# ---------------------------------------------------------------------- aggregate
# What a row's seeds must share (its discount, not the words that say where the discount comes from,
# which a revision may reword: ARS's seeds of rate-gl-s-dmax were specified by two revisions).
SAME_ACROSS_SEEDS = ("algorithm", "reading", "about", "set", "gamma", "ppo", "sac", "ars", "cma", "humanoid",
                     "env_steps")
BEHAVIOURS = "behaviours.json"
"""Beside a (learner, reading)'s seed folders: what the reading makes optimal for that learner."""


def row_name(learner: str, reading: str) -> str:
    return f"{learner}/{reading}"


def aggregate(run_dirs: list[Path], out_summary: Path, out_curves: Path) -> dict:
    """summary.json: per (learner, reading), per seed, what the trained policy does and what
    training reached, with steps, wall times and machines, and what the reading makes optimal for
    the learner (its behaviours.json, beside the seed folders, where there); curves.npz:
    `{learner}/{reading}__seed{N}__{column}` of the training episodes (CURVE_COLUMNS) and
    `...__eval_y`, the evaluation episode's breast height per control step."""
    by_row: dict[str, list] = {}
    for d in sorted((Path(d) for d in run_dirs), key=str):
        run = json.loads((d / "run.json").read_text())
        by_row.setdefault(row_name(run["algorithm"], run["reading"]), []).append((d, run))
    summary: dict = {"rows": {}, "code_revisions": set(), "versions": {}, "interim": False}
    curves: dict = {}
    for name, runs in sorted(by_row.items(), key=lambda kv: _row_order(kv[1][0][1]["spec"])):
        runs.sort(key=lambda dr: dr[1]["seed"])
        spec0 = runs[0][1]["spec"]
        for d, run in runs[1:]:
            diff = [k for k in SAME_ACROSS_SEEDS if run["spec"].get(k) != spec0.get(k)]
            if diff:
                raise ValueError(f"{d}: {name!r} was trained with other {', '.join(diff)} than {runs[0][0]}")
        seeds = [run["seed"] for _, run in runs]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"{name!r}: seeds trained twice in {[str(d) for d, _ in runs]}")
        env = spec0["humanoid"]["env"]
        algo = spec0["algorithm"]
        beh = runs[0][0].parent / BEHAVIOURS
        summary["rows"][name] = {
            "learner": algo, "reading": spec0["reading"],
            "about": spec0["about"], "set": spec0["set"], "algorithm": algo,
            "gamma": spec0["gamma"], "gamma_from": spec0["gamma_from"], "hyper": spec0[algo],
            "source": spec0.get("source", ""),
            "env": {k: env[k] for k in ("dt", "t_total", "l_stand", "l_down", "rise_height", "success_tol",
                                        "reward_reading", "reward_scale", "failure_weight") if k in env},
            "behaviours": json.loads(beh.read_text()) if beh.exists() else None,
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
            for pkg in ("stable-baselines3", "sb3-contrib", "torch", "cma"):
                if pkg in run["versions"]:
                    summary["versions"].setdefault(pkg, set()).add(run["versions"][pkg])
            cols = read_trials_csv(d / "episodes.csv") if run["episodes"] else {c: np.zeros(0) for c in CURVE_COLUMNS}
            for c in CURVE_COLUMNS:
                curves[f"{name}__seed{run['seed']}__{c}"] = np.asarray(cols[c], dtype=np.float64)
            with np.load(d / "evaluation.npz") as ev:
                curves[f"{name}__seed{run['seed']}__eval_y"] = ev["y"]
    summary["code_revisions"] = sorted(summary["code_revisions"])
    summary["versions"] = {k: sorted(str(x) for x in v) for k, v in summary["versions"].items()}
    summary["verdict"] = verdict(summary)
    atomic_write_bytes(out_curves, npz_bytes(curves))
    atomic_write_json(out_summary, summary)
    return summary


def _row_order(spec: dict) -> tuple:
    """Rows by learner (PPO, SAC, ARS), then reading name."""
    return (LEARNERS.index(spec["algorithm"]), spec["reading"])


def ordered_rows(summary: dict) -> dict:
    """The summary's rows in the pages' order (by learner, then reading): summary.json keeps its
    keys sorted, which would put ARS first."""
    return dict(sorted(summary["rows"].items(), key=lambda kv: _row_order(kv[1])))


def optimal(row: dict) -> str | None:
    """The behaviour (sit, fall, stand) the row's learner's objective ranks first under its reading
    (None: no behaviours.json)."""
    b = row.get("behaviours")
    return None if b is None else b["best_discounted"]


def verdict(summary: dict) -> dict:
    """Whether the humanoid as modelled is learnable, by the controls: `yes` when some trained
    policy of a learner stands (the GSBFN criterion, an existence proof: the reward led a
    learner to a standing policy); `undetermined` when none does. And whether the reward alone
    leads a search to a stand-up (`solvable`, the open-loop CMA-ES rows: yes, no, or None where
    none ran): with no learner standing, a search that stands puts the failure on the learners, one
    that does not points at the model of the task. With the rows that stood, the rows where
    standing is what the objective ranks first, and the closest rows (highest breast height in
    training)."""
    R = ordered_rows(summary)
    searches = {n: r for n, r in R.items() if r["learner"] in OPEN_LOOP}
    solvable = None if not searches else ("yes" if any(any(r["stands"]) for r in searches.values()) else "no")
    stood = [n for n, r in R.items() if any(r["stands"]) and n not in searches]
    searched = [n for n, r in searches.items() if any(r["stands"])]
    stand_first = [n for n, r in R.items() if optimal(r) == "stand"]
    heights = {n: max((t["max_height"] for t in r["training"] if t["max_height"] is not None), default=None)
               for n, r in R.items()}
    known = {n: h for n, h in heights.items() if h is not None and n not in searches}  # (the learners')
    closest = sorted(known, key=lambda n: -known[n])[:2]
    return {"learnable": "yes" if stood else "undetermined", "stood": stood, "stand_first": stand_first,
            "closest": closest, "closest_heights": [known[n] for n in closest], "solvable": solvable,
            "searched": searched}


# ---------------------------------------------------------------------- report
def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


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


def _gsbfn_rows(gsbfn_summary: Path | None, reading: str = "main", runs: str = "main runs") -> tuple[list[str], str]:
    """Table rows of GSBFN runs (A-GSBFN, AE-GSBFN) under a reading (the main runs; a map cell's
    screen under a control's reading), and a note on where they come from."""
    if gsbfn_summary is None or not Path(gsbfn_summary).exists():
        where = f" (`{gsbfn_summary}`)" if gsbfn_summary is not None else ""
        return [], (f"The GSBFN main runs' summary{where} was not there when this was written, so their numbers are "
                    "not beside PPO's here; the main report (paper_report/README.md, Humanoid) has them.")
    s = json.loads(Path(gsbfn_summary).read_text())
    curves_path = Path(gsbfn_summary).with_name("curves.npz")
    curves = dict(np.load(curves_path)) if curves_path.exists() else {}
    rows = []
    for method, label in ((m, METHOD_LABEL[m]) for m in ("a", "ae")):
        m = s["methods"].get(method)
        if m is None:
            continue
        k, n = sum(m["success"]), len(m["success"])
        if f"{method}_success" in curves:
            stood = f"{float(np.mean(curves[f'{method}_success'])):.4f}"
            height = f"{float(np.max(curves[f'{method}_max_height'])):.3f}"
        else:
            stood = height = "—"
        first = ", ".join(
            f"{sum(t is not None for t in m['first_stage_trial'][str(st)])}/{n}" for st in STAGES) \
            if "first_stage_trial" in m else "—"
        steps = f"{_mean(m['total_steps']) / 1e6:.2f} M"
        rows.append(f"| {label} ({runs}, {m['trials']} trials) | `{reading}` | Eq. (2)'s, humanoid.agent | — | {n} | "
                    f"{success_cell(k, n)} | "
                    f"{stood} | {height} | {first} | {steps} | {_fmt_s(m['wall_time_s'])} |")
    return rows, f"GSBFN rows: `{gsbfn_summary}` (criterion {s['methods'][next(iter(s['methods']))]['criterion']})."


def _gsbfn_map_rows(gsbfn_map: dict | None) -> tuple[list[str], str]:
    """Rows of the humanoid map's GSBFN screens under the controls' readings (reading -> (map
    cell, its summary.json)): one task, one reading, one criterion beside the controls."""
    rows, notes = [], []
    for reading, (cell, path) in sorted((gsbfn_map or {}).items()):
        r, _ = _gsbfn_rows(Path(path), reading, f"map cell `{cell}`, a screen")
        if r:
            rows += r
            notes.append(f"`{path}`")
    note = (f" GSBFN under the controls' readings: the humanoid map's cells with the same env and discount "
            f"([humanoid_map.md](humanoid_map.md)), {', '.join(notes)}.") if notes else ""
    return rows, note


PROTOCOL_SOURCE = "the ablation's runs without the actor trace"
PROTOCOL_RUNS = f"{PROTOCOL_SOURCE}, the paper's protocol"


def _gsbfn_protocol_rows(gsbfn_protocol: dict | None) -> tuple[list[str], str]:
    """Rows of GSBFN at the paper's protocol under a control's reading (reading -> summary.json of
    the ablation's trace-off humanoid runs): item 6's one task, one reading, one criterion."""
    rows, notes = [], []
    for reading, path in sorted((gsbfn_protocol or {}).items()):
        r, _ = _gsbfn_rows(Path(path), reading, PROTOCOL_RUNS)
        rows += r
        notes.append(f"`{path}`")
    note = (f" GSBFN at the paper's protocol under a control's reading: {', '.join(notes)} "
            "(`ablation.humanoid` in config.yaml).") if notes else ""
    return rows, note


def protocol_line(s: dict, gsbfn_protocol: dict | None) -> list[str]:
    """A sentence per reading where GSBFN ran at the paper's protocol: its stand-up counts beside
    the controls' there, and whose failure a GSBFN 0 is."""
    R = ordered_rows(s)
    lines = []
    for reading, path in sorted((gsbfn_protocol or {}).items()):
        m = json.loads(Path(path).read_text())["methods"]
        counts = ", ".join(f"{METHOD_LABEL[x]} {sum(m[x]['success'])}/{len(m[x]['success'])}"
                           for x in ("a", "ae") if x in m)
        trials = m[next(iter(m))]["trials"]
        here = [r for r in R.values() if r["reading"] == reading]
        stood = [r for r in here if r["learner"] not in OPEN_LOOP and any(r["stands"])]
        controls = ", ".join(f"{_label(r)} {sum(r['stands'])}/{len(r['stands'])}" for r in here)
        line = (f"**GSBFN under `{reading}` at the paper's protocol** ({trials} trials, {PROTOCOL_SOURCE}): "
                f"{counts}; the controls there: {controls}.")
        if stood and not any(any(m[x]["success"]) for x in m):
            line += " A control stands the robot up where GSBFN does not: under this reading too, the failure is the method's."
        lines.append(line)
    return lines


def _reward_reading(env: dict) -> str:
    parts = [f"`{env['reward_reading']}`"]
    if "reward_scale" in env:
        parts.append(f"running term `{env['reward_scale']}`")
    if "failure_weight" in env:
        parts.append(f"failure weight {env['failure_weight']:g}")
    return ", ".join(parts)


def _label(r: dict) -> str:
    from .spec import LABELS

    return LABELS[r["learner"]]


def _objective(r: dict) -> str:
    """The learner's objective: its γ per control step, or the undiscounted return (ARS, CMA-ES)."""
    return "undiscounted" if r["learner"] in UNDISCOUNTED_LEARNERS else f"γ = {r['gamma']:.6g}"


def _optimal_cell(r: dict) -> str:
    """What the row's objective ranks first among sitting, falling at once and the scripted
    stand-up, with the three returns; marked in bold where it is not standing."""
    b = r.get("behaviours")
    if b is None:
        return "—"
    vals = ", ".join(f"{k} {b['behaviours'][k]['discounted']:.1f}" for k in ("stand", "sit", "fall"))
    best = b["best_discounted"]
    head = "standing" if best == "stand" else f"**{ {'sit': 'sitting', 'fall': 'falling'}[best] } is optimal**"
    return f"{head} ({vals})"


def in_short(s: dict) -> list[str]:
    """The page's bottom line, from the verdict: which controls stood where, and whose failure
    the GSBFN rows are."""
    v = s.get("verdict") or verdict(s)
    R = ordered_rows(s)
    lines = []
    if v["learnable"] == "yes":
        where = "; ".join(f"{_label(R[n])} under `{R[n]['reading']}` ({_seeds_stood(R[n])})" for n in v["stood"])
        lines.append(f"**The humanoid as modelled is learnable** under {_readings(R, v['stood'])}: a trained control "
                     f"policy stands it up from the sitting start ({where}), so where GSBFN does not under the same "
                     f"reading, the failure is the method's.{_main_caveat(R, v['stood'])}")
    else:
        close = ", ".join(f"{_label(R[n])} under `{R[n]['reading']}` ({h:.3f} m)"
                          for n, h in zip(v["closest"], v["closest_heights"]))
        learners = {n: r for n, r in R.items() if r["learner"] not in OPEN_LOOP}
        lines.append(f"**Not shown learnable**: no trained control policy stands the robot up under any reading here "
                     f"({_count(sum(len(r['stands']) for r in learners.values()), 'run')} of "
                     f"{_count(len(learners), '(learner, reading) row')}; the highest breast heights in training: "
                     f"{close or 'none'}).")
        if v.get("solvable") == "yes":
            where = ", ".join(f"`{R[n]['reading']}`" for n in v["searched"])
            lines.append(f"**The reward asks for a stand-up that a search finds**: the open-loop CMA-ES search of the "
                         f"reward alone stands the robot up ({where}), so the task is solvable as modelled, and the "
                         "learners that do not stand it up (GSBFN's rows included) fail on their own account.")
        elif v.get("solvable") == "no":
            lines.append("**Nor does the reward alone lead a search to a stand-up**: the open-loop CMA-ES search "
                         "does not stand the robot up either, although the scripted stand-up shows it physically "
                         "possible; under these readings the model of the task (its rewards as read, the 10-s trial, "
                         "the velocity commands) does not lead an optimizer there, and the GSBFN humanoid rows "
                         "cannot be put on the method.")
        else:
            lines.append("Until some learner, or an optimizer of the reward alone, stands it up, the GSBFN humanoid "
                         "rows cannot say whether the method or the model of the task fails.")
    falls = [n for n, r in R.items() if optimal(r) in ("sit", "fall")]
    if falls:
        lines.append("Rows whose objective ranks sitting or falling above the scripted stand-up (a control that "
                     "does not stand there does what its rewards ask): " +
                     ", ".join(f"{_label(R[n])} `{R[n]['reading']}`" for n in falls) + ".")
    return lines


def _seeds_stood(r: dict) -> str:
    k, n = sum(r["stands"]), len(r["stands"])
    return f"{k} of {_count(n, 'seed')}"


def _readings(R: dict, names: list[str]) -> str:
    return ", ".join(f"`{x}`" for x in dict.fromkeys(R[n]["reading"] for n in names))


def _main_caveat(R: dict, stood: list[str]) -> str:
    """What the controls did under `main`, the GSBFN main runs' reading, where none of them stood."""
    if any(R[n]["reading"] == "main" for n in stood):
        return ""
    at_main = [r for r in R.values() if r["reading"] == "main"]
    if not at_main:
        return " No control ran under `main`, the GSBFN main runs' reading."
    cells = ", ".join(f"{_label(r)} {sum(r['stands'])}/{len(r['stands'])}"
                      + (" (its objective ranks falling first)" if optimal(r) == "fall" else "") for r in at_main)
    return (f" Under `main`, the GSBFN main runs' reading, no control stands ({cells}): whose failure their 0/20 is "
            "there is not settled by the controls.")


def headline_row(summary_path: str | Path) -> str:
    """The main report's headline row "the humanoid as modelled is learnable", from the controls'
    verdict: not a claim of the paper, but what its humanoid rows rest on (whose failure a GSBFN
    0/20 is: the method's where a control stands, undetermined while none does)."""
    s = json.loads(Path(summary_path).read_text())
    v, R = s.get("verdict") or verdict(s), ordered_rows(s)
    cells = "; ".join(f"{_label(r)} `{r['reading']}` {sum(r['stands'])}/{len(r['stands'])}" for r in R.values())
    if v["learnable"] == "yes":
        where = ", ".join(f"{_label(R[n])} under `{R[n]['reading']}` ({_seeds_stood(R[n])})" for n in v["stood"])
        verdict_cell = (f"**yes, under {_readings(R, v['stood'])}**: a control stands it up ({where}), so a GSBFN "
                        f"failure under that reading is the method's.{_main_caveat(R, v['stood'])}")
    elif v.get("solvable") == "yes":
        where = ", ".join(f"`{R[n]['reading']}`" for n in v["searched"])
        verdict_cell = (f"**solvable, not shown learnable**: no learner stands it up, but a search of the reward "
                        f"alone does ({where}), so the learners' failure (GSBFN's too) is theirs")
    elif v.get("solvable") == "no":
        verdict_cell = ("**undetermined, leaning to the model**: neither a learner nor a search of the reward alone "
                        "stands it up, so the humanoid rows cannot be put on the method")
    else:
        verdict_cell = ("**undetermined**: no control stands it up, so whose failure the humanoid rows are (the "
                        "method's or the model's) is not settled")
    return (f"| humanoid: the humanoid as modelled is learnable (not a claim of the paper: what its humanoid rows "
            f"rest on; [positive_control.md](positive_control.md)) | the robot stood up | controls that stand (a "
            f"trained policy; the search: its best plan): {cells} | {verdict_cell} |")


def whose_failure(summary_path: str | Path, reading: str = "main") -> str:
    """Whose failure a GSBFN humanoid row that does not stand up is, under `reading` (the reading of
    its runs), by the controls run there: the method's where a trained control policy stands; the
    learners' (GSBFN among them) where only the search of the reward alone does; leaning to the
    model where neither a learner nor the search does; undetermined where no search ran."""
    s = json.loads(Path(summary_path).read_text())
    R = {n: r for n, r in ordered_rows(s).items() if r["reading"] == reading}
    cells = ", ".join(f"{_label(r)} {sum(r['stands'])}/{len(r['stands'])}" for r in R.values())
    learned = [r for r in R.values() if r["learner"] not in OPEN_LOOP and any(r["stands"])]
    searches = [r for r in R.values() if r["learner"] in OPEN_LOOP]
    if learned:
        return (f"whose failure: **the method's**, a control stands the robot up under the same reading `{reading}` "
                f"({cells})")
    if any(any(r["stands"]) for r in searches):
        return (f"whose failure: **the learners'**, GSBFN's among them: no learner stands the robot up under `{reading}`, "
                f"but a search of the reward alone does ({cells})")
    if searches:
        return (f"whose failure: **undetermined, leaning to the model**: under `{reading}` neither a learner nor a "
                f"search of the reward alone stands the robot up ({cells})")
    if R:
        return f"whose failure: **undetermined**: no control stands the robot up under `{reading}` ({cells})"
    return f"whose failure: **undetermined**: no control ran under `{reading}`"


def positive_control_section(summary_path: str | Path, gsbfn_summary: str | Path | None = None,
                             figure: str | None = None, level: str = "##", note: str | None = None,
                             gsbfn_map: dict | None = None, gsbfn_protocol: dict | None = None) -> str:
    """The positive control as a Markdown section (heading `level`): what was trained, the
    stand-up rate of the trained policies per (learner, reading) with 95 % Wilson intervals and
    what the reading makes optimal for the learner's objective, what training reached (episodes
    that stood, the highest breast height, the Fig. 10 stages), what it cost, beside the GSBFN
    main runs when their summary.json is given and exists; `figure`: a path (relative to the
    Markdown file) of figures/positive_control.png to show; `note`: a paragraph put first."""
    s = json.loads(Path(summary_path).read_text())
    R = ordered_rows(s)
    sub = level + "#"
    v = lambda pkg: ", ".join(s["versions"].get(pkg, [])) or "?"  # noqa: E731
    learners = sorted({r["learner"] for r in R.values()}, key=LEARNERS.index)
    names = ", ".join(_label({"learner": k}) for k in learners)
    libraries = [f"Stable-Baselines3 {v('stable-baselines3')} ({', '.join(_label({'learner': k}) for k in learners if k in ('ppo', 'sac'))})"
                 if {"ppo", "sac"} & set(learners) else "",
                 f"sb3-contrib {v('sb3-contrib')} (ARS)" if "ars" in learners else ""]
    libraries = " and ".join(x for x in libraries if x)
    libraries = f"{libraries}, torch {v('torch')}, CPU, one thread," if libraries else "The controls,"
    L = [f"{level} Positive control: {names} on the same environment", "",
         f"{libraries} trained on the GSBFN runs' own `HumanoidStandUpEnv`, built from the same "
         "validated humanoid section (`gsbfn.run.trial.task_env`), under the readings of "
         "`positive_control.readings`. The policies act in [-1, 1], rescaled to the env's ±u_max. PPO's and SAC's "
         "discount per control step is the reading's own γ of Eq. (2) unless the reading sets a number; ARS "
         "maximizes the undiscounted return of whole episodes. **Stands** means the trained policy's deterministic "
         "episode from the sitting start stands at t_total, the test of the GSBFN runs' `greedy_rollout` "
         "criterion. A control that stands shows the task learnable as modelled (so GSBFN's failure there is the "
         "learner's); a control that does not leaves the task itself in doubt under that reading. **What the "
         "objective ranks first**: the returns of the scripted stand-up, of sitting still and of falling at once "
         "(`gsbfn.tasks.humanoid.behaviours`), discounted from t = 0 with the row's own γ (ARS: undiscounted); "
         "where sitting or falling comes first, a control that does not stand does what its rewards ask.", ""]
    if "cma" in learners:
        L[-1:-1] = ["", f"The open-loop search ({_label({'learner': 'cma'})}, cma {v('cma')}) learns no policy: CMA-ES "
                    "searches a plan of joint-velocity commands (joint-angle keyframes from the sitting posture, "
                    "`positive_control.cma`) for the reading's undiscounted return from the sitting start, starting "
                    "from sitting still and told nothing of the scripted stand-up; its **stands** is the best "
                    "plan's trial, its training episodes the plans it tried."]
    if note:
        L += [note, ""]
    L += [f"{sub} In short", ""] + [f"- {line}" for line in in_short(s) + protocol_line(s, gsbfn_protocol)] + [""]
    if s.get("interim"):
        done = ", ".join(f"{_label(r)} `{r['reading']}` {', '.join(f'{x:,}' for x in r['env_steps'])} of "
                         f"{r['env_steps_budget']:,}" for r in R.values())
        L += [f"**Interim: the runs are still training.** These are their checkpoints (env steps per seed: {done}); "
              "the trained policy is the policy at the checkpoint, evaluated without exploration. "
              "`snakemake -j2 positive_control` resumes the runs and rewrites this.", ""]
    if figure:
        L += [f"![The controls on the humanoid: breast height in training and in the trained policy's episode]"
              f"({figure})", ""]
    L += [f"{sub} Stand-up rate and what training reached", "",
          "| learner | reading | objective | what the objective ranks first (returns of stand, sit, fall) | runs | "
          "stands (trained policy) [95 % Wilson] | fraction of training episodes that stood | highest breast "
          "height in training [m] | runs reaching stage i, ii, iii | env steps per run | wall time per run |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in R.items():
        n, k = len(r["seeds"]), sum(r["stands"])
        tr = r["training"]
        episodes = sum(t["episodes"] for t in tr)
        stood = f"{sum(t['episodes_stood'] for t in tr) / episodes:.4f}" if episodes else "—"
        heights = [t["max_height"] for t in tr if t["max_height"] is not None]
        reached = ", ".join(f"{sum(t['first_stage'][str(st)] is not None for t in tr)}/{n}" for st in STAGES)
        L.append(f"| {_label(r)} | `{r['reading']}` | {_objective(r)} | {_optimal_cell(r)} | {n} | "
                 f"{success_cell(k, n)} | {stood} | "
                 f"{f'{max(heights):.3f}' if heights else '—'} | {reached if heights else '—'} | "
                 f"{_mean(r['env_steps']) / 1e6:.2f} M | {_fmt_s(r['wall_time_s'])} |")
    grows, gnote = _gsbfn_rows(Path(gsbfn_summary) if gsbfn_summary is not None else None)
    mrows, mnote = _gsbfn_map_rows(gsbfn_map)
    prows, pnote = _gsbfn_protocol_rows(gsbfn_protocol)
    L += grows + prows + mrows + [""]
    gnote += pnote + mnote
    first = next(iter(R.values()))["env"]
    L += [f"Breast height upright l_stand = {first['l_stand']} m; stage ii needs {first['rise_height']} m "
          f"(`humanoid.env.rise_height`); standing needs |y − l_stand| ≤ {first['success_tol']} m at "
          f"t_total = {first['t_total']} s. {gnote}", ""]

    L += [f"{sub} Per run", "",
          "| learner | reading | seed | trained policy (the search: its best plan): stands, steps, return, highest and "
          "final breast height [m], stage | "
          "training episodes (stood) | highest breast height in training [m] (at env step) | first episode of "
          "stage i / ii / iii | episode length, last tenth (steps) | env steps | wall time | µs per env step |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in R.items():
        for seed, ev, t, steps, wall, us in zip(r["seeds"], r["evaluation"], r["training"], r["env_steps"],
                                               r["wall_time_s"], r["us_per_step"]):
            high = "—" if t["max_height"] is None else f"{t['max_height']:.3f} ({t['max_height_env_steps']:,})"
            last = "—" if t["mean_steps_last_tenth"] is None else f"{t['mean_steps_last_tenth']:.0f}"
            firsts = " / ".join("—" if t["first_stage"][str(k)] is None else f"{t['first_stage'][str(k)]['episode']:,}"
                                for k in STAGES)
            L.append(f"| {_label(r)} | `{r['reading']}` | {seed} | {'yes' if ev['success'] else 'no'}, {ev['steps']}, "
                     f"{ev['return']:.0f}, {ev['max_height']:.3f}, {ev['final_height']:.3f}, "
                     f"{STAGE_NAMES[int(ev['stage'])]} | {t['episodes']:,} "
                     f"({t['episodes_stood']:,}) | {high} | {firsts} | {last} | {steps:,} | "
                     f"{'—' if wall is None else f'{wall / 60:.1f} min'} | {'—' if us is None else f'{us:.0f}'} |")
    L.append("")

    L += [f"{sub} Readings and settings", ""]
    for name, r in R.items():
        changes = json.dumps(r["set"], sort_keys=True) if r["set"] else "nothing (config.yaml's humanoid section)"
        gamma = (r["gamma_from"] if r["learner"] in UNDISCOUNTED_LEARNERS else
                 f"γ = {r['gamma']:.6g} per control step, {r['gamma_from']}")
        L.append(f"- {_label(r)}, `{r['reading']}`: {r['about'] or '(no description)'}; changes {changes}; {gamma}; "
                 f"Eq. (17) read as {_reward_reading(r['env'])}; budget {r['env_steps_budget']:,} env steps per run; "
                 f"machine: {'; '.join(r['machines'])}.")
    L.append("")
    seen = set()
    for r in R.values():
        if r["learner"] in seen:
            continue
        seen.add(r["learner"])
        hyper = ", ".join(f"{k} {json.dumps(x)}" for k, x in r["hyper"].items())
        src = r["source"] or {"ppo": "SB3 2.9's defaults, except the two normalizations"}.get(r["learner"], "")
        L.append(f"- {_label(r)} (positive_control.{r['learner']} in config.yaml; {src}): {hyper}.")
    L += ["", f"Runs trained by {made_by([s])}.", ""]
    return "\n".join(L)


def write_report(summary_path: Path, curves_path: Path, out_md: Path, out_png: Path,
                 gsbfn_summary: Path | None = None, note: str | None = None, notice: str = "",
                 gsbfn_map: dict | None = None, gsbfn_protocol: dict | None = None) -> None:
    """paper_report/positive_control.md (the section on its own) and figures/positive_control.png."""
    fig_rel = os.path.relpath(Path(out_png), Path(out_md).parent)
    body = positive_control_section(summary_path, gsbfn_summary, figure=fig_rel, level="#", note=note,
                                    gsbfn_map=gsbfn_map, gsbfn_protocol=gsbfn_protocol)
    head, rest = body.split("\n", 1)
    summary = json.loads(Path(summary_path).read_text())
    made = ("Written while the runs trained, from their checkpoints (`gsbfn positive-control snapshot`, then "
            "`aggregate` and `report`); `snakemake -j2 positive_control` rewrites it when they are done"
            if summary.get("interim") else "Generated by `snakemake -j2 positive_control` from its runs")
    text = head + f"\n\n{made}; do not edit.\n" + rest + "\n"
    write_page(out_md, text, notice)
    plot(summary, curves_path, out_png)


def plot(summary: dict, curves_path: Path, out_png: Path) -> None:
    """Per reading: the highest breast height of each training episode against env steps (a
    running mean over 50 episodes per seed), and the trained policy's breast height over its
    evaluation episode per seed; l_stand, the stage-ii height and l_down drawn across."""
    from ..figures.common import moving_average, plt, save

    R = ordered_rows(summary)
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
        title = f"{_label(r)}, {r['reading']}"
        searched = r["learner"] in OPEN_LOOP
        row[0].set_title(f"{title}:\n{'plans tried' if searched else 'training episodes'} (dots; lines: mean of 50)",
                         fontsize=9)
        row[1].set_xlim(0, env["t_total"])
        row[1].set_xlabel("t [s]")
        row[1].set_ylabel("breast height [m]")
        row[1].set_title(f"{title}:\n{'the best plan' if searched else 'trained policy, no exploration'} (stands in "
                         f"{k}/{n})", fontsize=9)
        row[0].legend(fontsize=7, loc="lower right")
        row[1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    save(fig, out_png)
