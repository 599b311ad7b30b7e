"""paper_report/README.md: the paper's numbers beside ours, the figures, the interpretation ledger.

Everything here is computed from the aggregates (summary.json) of a pipeline run; only the prose
around the numbers is fixed text.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..core import config as C
from ..core.paper import PAPER, PAPER_TRIAL
from ..core.provenance import describe
from ..core.stats import fisher_two_sided, mean_interval, verdict
from ..run.spec import humanoid_grid
from .baseline import baseline_section
from .kit import ae_minus_a, minutes, statistic_interval, success_cell, wilson_bracket, write_page
from .ledger import HUMANOID_LEDGER, LADDER_LEDGER, LEDGER
from .ladder.report import ladder_claim_row, learner_soundness_section
from .figures.maze import pick_run

# Ledger keys outside a task's section (read from the top level of the configuration).
ROOT_SECTIONS = ("baseline",)
SUCCESS_CRITERIA = ("greedy_rollout", "final_trial", "last_tenth")


def _cell(text: str) -> str:
    """Table-cell text: a '|' inside it would end the cell."""
    return str(text).replace("|", "\\|")


def _get(d: dict, dotted: str):
    for part in dotted.split("."):
        d = d[part]
    return d


def _fmt_value(v) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k}={_fmt_value(x)}" for k, x in v.items())
    if isinstance(v, list) and v and isinstance(v[0], list):
        return "; ".join("(" + ", ".join(f"{x:g}" for x in w) + ")" for w in v)
    return json.dumps(v) if not isinstance(v, str) else v


def _ms(x) -> str:
    x = np.asarray(x, dtype=float)
    return f"{x.mean():.1f} ± {x.std(ddof=1) if len(x) > 1 else 0.0:.1f}"


VERDICT_RULE = (
    "Verdicts, one rule for every row: a comparison of AE with A is **reproduced** when the paper's direction "
    "holds and the 95 % interval of the difference AE − A (bootstrap over runs; for success counts, Fisher's "
    "exact test at p < 0.05) excludes zero; **partly** when the direction holds but the interval "
    "includes 0 (p ≥ 0.05); **not reproduced** otherwise. A number that depends on a choice the paper leaves "
    "open (e.g. the arena's size for basis counts) is **not comparable**; a comparison on a task where neither "
    "method learns is **no evidence** (a difference between two failures supports no claim about learning). "
    "Success intervals are 95 % Wilson intervals; a Fisher p beside the paper's counts is ours, computed from "
    "them (the paper gives no test).")


def claims_table(m: dict, have: list, runs: dict, crit: str, what: str, diffs: list, paper_counts=None,
                 failed: str = "") -> list[str]:
    """The claims rows comparing AE with A: success counts with Wilson intervals and Fisher's
    test (when the paper compares them: paper_counts), then one row per (claim, paper, key,
    description, larger_is_better) difference; failed: why neither method learns the task (then
    every difference is **no evidence**, whichever way it points)."""
    L = ["| claim (paper) | paper | ours (95 % interval) | AE − A (95 % interval) or test | verdict |",
         "|---|---|---|---|---|"]
    if set(have) != {"a", "ae"}:
        return L
    k = {x: sum(m[x]["success"]) for x in have}
    p = fisher_two_sided(k["ae"], runs["ae"], k["a"], runs["a"])
    n = paper_counts["runs"] if paper_counts else 0
    paper = (f"AE {paper_counts['ae']}/{n}, A {paper_counts['a']}/{n} (our Fisher p from these counts: "
             f"{fisher_two_sided(paper_counts['ae'], n, paper_counts['a'], n):.4f})") if paper_counts else ""
    if k["ae"] / runs["ae"] > k["a"] / runs["a"]:
        v = "reproduced" if p < 0.05 else "partly"
    else:
        v = "not reproduced"
    if paper_counts:
        L.append(f"| AE-GSBFN: {what} more often than A-GSBFN (criterion `{crit}`) | {paper} | "
                 f"AE {success_cell(k['ae'], runs['ae'])}, "
                 f"A {success_cell(k['a'], runs['a'])} | Fisher p = {p:.4f} | **{v}** |")
    for claim, paper, key, desc, larger_better in diffs:
        d = ae_minus_a(m, key)
        v = f"**no evidence**: {failed}" if failed else f"**{verdict(larger_better, d)}**"
        L.append(f"| {claim} | {paper} | {desc}: AE {statistic_interval(m['ae'][key], key).fmt()}, "
                 f"A {statistic_interval(m['a'][key], key).fmt()} | {d.fmt()} | {v} |")
    return L


def success_readings(m: dict, have: list, runs: dict) -> list[str]:
    """Successes of each method by each reading of 'success' (the criterion choice)."""
    L = ["| method | greedy rollout after training | final training trial | ≥ half of last tenth | "
         "success rate over last tenth, mean |", "|---|---|---|---|---|"]
    for x in have:
        e = m[x]
        L.append(f"| {x.upper()}-GSBFN | {sum(e['success_greedy_rollout'])}/{runs[x]} | "
                 f"{sum(e['success_final_trial'])}/{runs[x]} | {sum(e['success_last_tenth'])}/{runs[x]} | "
                 f"{np.mean(e['success_rate_last_tenth']):.2f} |")
    return L


def figure_links(fig_rel: str, figures: tuple) -> list[str]:
    L = []
    for name, cap in figures:
        L += [f"![{cap}]({fig_rel}/{name}.png)", ""]
    return L


_wilson = wilson_bracket


def maze_section(cfg: dict, s: dict, fig_rel: str) -> list[str]:
    m = s["methods"]
    have = [k for k in ("ae", "a") if k in m]
    L = []
    runs = {k: len(m[k]["seeds"]) for k in have}
    crit = m[have[0]]["criterion"]
    L.append("## Maze (Sec. 4.1)")
    L.append("")
    L.append(f"{', '.join(f'{runs[k]} runs of {k.upper()}-GSBFN' for k in have)}, "
             f"{m[have[0]]['trials']} trials each, layout '{cfg['maze']['layout']['name']}' (Fig. 3 below).")
    L.append("")
    L.append("### Claims")
    L.append("")
    L.append(VERDICT_RULE)
    L.append("")
    L += claims_table(m, have, runs, crit, "G reached", [
        ("Fig. 4: AE-GSBFN obtains more reward", "AE curve above A", "mean_return_last_tenth",
         "reward per trial, mean over the last tenth of trials", True),
        ("Fig. 5: AE-GSBFN travels from S to G in fewer steps", "AE curve below A", "mean_steps_last_tenth",
         "steps per trial, mean over the last tenth", False),
        ("AE-GSBFN learns with fewer basis functions (Sec. 1, 5)", "Figs. 6-7: actor 243 vs 270", "n_actor",
         "actor units after the last trial", False),
    ], PAPER["maze_success"])
    L.append("")
    L.append("Success of every run by each reading of 'achieved G' (the headline uses "
             f"`maze.success.criterion: {crit}`):")
    L.append("")
    L += success_readings(m, have, runs)
    L.append("")
    L.append("### Basis functions")
    L.append("")
    L.append("| method | paper (Figs. 6-7, one successful run) actor / critic | ours, run of Figs. 6-7 | "
             "ours, all runs (mean ± s.d.) actor / critic | eliminations per run (actor / critic) |")
    L.append("|---|---|---|---|---|")
    for x in have:
        e = m[x]
        d, ok = pick_run(s, x)
        i = [str(Path(r)) for r in e["run_dirs"]].index(str(d))
        pa, pc = PAPER["maze_fig_counts"][x]
        shown = f"{e['n_actor'][i]} / {e['n_critic'][i]} (seed {e['seeds'][i]}{'' if ok else ', not successful'})"
        L.append(f"| {x.upper()}-GSBFN | {pa} / {pc} | {shown} | {_ms(e['n_actor'])} / {_ms(e['n_critic'])} | "
                 f"{_ms(e['eliminations_actor'])} / {_ms(e['eliminations_critic'])} |")
    L.append("")
    L.append("The arena's scale is our choice (the paper gives none), and the count of units grows with the area "
             "the agent visits, so these counts say more about that choice than about the method.")
    L.append("")
    L.append("### Figures")
    L.append("")
    L += figure_links(fig_rel, (("fig3_maze", "Fig. 3: the maze"), ("fig4_reward", "Fig. 4: reward per trial"),
                                ("fig5_steps", "Fig. 5: steps per trial"),
                                ("fig6_bases_ae", "Fig. 6: basis functions, AE-GSBFN"),
                                ("fig7_bases_a", "Fig. 7: basis functions, A-GSBFN")))
    L.append("### Every run")
    L.append("")
    L += runs_cost_lines(m, have, "step")
    L.append("| method | seed | success | greedy | final trial | success rate, last tenth | actor | critic | "
             "wall time (s) | µs/step |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for x in have:
        e = m[x]
        for i, seed in enumerate(e["seeds"]):
            L.append(f"| {x} | {seed} | {'yes' if e['success'][i] else 'no'} | "
                     f"{'yes' if e['success_greedy_rollout'][i] else 'no'} | "
                     f"{'yes' if e['success_final_trial'][i] else 'no'} | {e['success_rate_last_tenth'][i]:.2f} | "
                     f"{e['n_actor'][i]} | {e['n_critic'][i]} | {_timing(e, i)} |")
    L.append("")
    return L


def runs_cost_lines(m: dict, have: list, step: str) -> list[str]:
    """What the runs below cost, in one sentence (the docs link here rather than quote it): the
    range of wall times per run and of µs per step, and their sum."""
    walls = [w for x in have for w in m[x]["wall_time_s"] if w is not None]
    us = [u for x in have for w, u in zip(m[x]["wall_time_s"], m[x]["us_per_step"]) if w is not None]
    if not walls:
        return []
    n = sum(len(m[x]["wall_time_s"]) for x in have)
    return [f"Cost of these runs, as they measured it (wall time of every sitting, on the machines of the header, "
            f"beside other jobs): {minutes(min(walls))} to {minutes(max(walls))} per run, {sum(walls) / 3600:.1f} h "
            f"summed over {len(walls)} runs{'' if len(walls) == n else f' of {n} (the others resumed without it)'}; "
            f"{min(us):.0f} to {max(us):.0f} µs per {step}.", ""]


def _timing(e: dict, i: int) -> str:
    """Run i's wall time (every sitting of a resumed run) and µs per step; "—" where a run was
    resumed from a checkpoint that did not keep the earlier sittings' time."""
    w, us = e["wall_time_s"][i], e["us_per_step"][i]
    return "— | —" if w is None else f"{w:.1f} | {us:.1f}"


def _flat_keys(d: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        out += _flat_keys(v, key + ".") if isinstance(v, dict) else [key]
    return out


def ledger_variants(cfg: dict, task: str, key: str) -> list[dict]:
    """The sensitivity variants of a task that change the ledger row's key (or keys within it)."""
    return [v for v in cfg["sensitivity"]["variants"] if v["task"] == task
            and any(k == key or k.startswith(key + ".") for k in _flat_keys(v["set"]))]


def _counts(m: dict) -> str:
    return ", ".join(f"{x.upper()} {sum(m[x]['success'])}/{len(m[x]['success'])}" for x in ("ae", "a") if x in m)


def _units(m: dict) -> str:
    return ", ".join(f"{x.upper()} {np.mean(m[x]['n_actor']):.0f}" for x in ("ae", "a") if x in m)


def ladder_tuned_effect(cfg: dict, key: str | None) -> str:
    """A ladder ledger row's measured effect: each rung's tuning table where ladder.tuning.grid tries more
    than one value of the row's key (ladder.learner.<key>), else 'not measured'."""
    tried = {k: len(values) for k, values in C.grid_axes(cfg["ladder"]["tuning"]["grid"])}
    if key is not None and tried.get(key.removeprefix("learner."), 0) > 1:
        return "each rung's tuning table: [ladder.md](ladder.md)"
    return "not measured"


def measured_effect(cfg: dict, task: str, key: str | None, main: dict | None, variants: dict) -> str:
    """The ledger's 'effect of the alternative (measured)' cell: each variant's successes and actor
    units beside the main runs' (from the variant's summary.json), or a link to sensitivity.md where
    the variant is not part of this pipeline run (the humanoid's), or the other success readings of
    the main runs; 'not measured' where nothing measures the alternative."""
    if key is None:
        return "not measured"
    if key == "success.criterion" and main is not None:
        cur = _get(cfg[task], key)
        return "; ".join(f"`{c}`: " + ", ".join(f"{x.upper()} {sum(main['methods'][x]['success_' + c])}/"
                                                  f"{len(main['methods'][x]['success_' + c])}"
                                                  for x in ("ae", "a") if x in main["methods"])
                         for c in SUCCESS_CRITERIA if c != cur) + " (the main runs, read otherwise)"
    found = ledger_variants(cfg, task, key) if key.split(".")[0] not in ROOT_SECTIONS else []
    cells = ledger_map_cells(cfg, key) if task == "humanoid" else []
    if not found and not cells:
        return "not measured"
    measured = [_map_link(cfg, cells)] if cells else []
    for v in found:
        path = variants.get(v["name"])
        if path is None or main is None:
            measured.append(f"`{v['name']}`: see [sensitivity.md](sensitivity.md) (`snakemake -j2 sensitivity`)")
            continue
        m = json.loads(Path(path).read_text())["methods"]
        measured.append(f"`{v['name']}` ({v.get('about', '')}): success {_counts(m)} (main: {_counts(main['methods'])}); "
                        f"actor units {_units(m)} (main: {_units(main['methods'])})")
    return "; ".join(measured)


def ledger_map_cells(cfg: dict, key: str) -> list[str]:
    """The humanoid map's cells that change the ledger row's key (or keys within it)."""
    return [c["name"] for c in cfg["humanoid_map"]["cells"]
            if any(k == key or k.startswith(key + ".") for k in _flat_keys(c["set"]))]


def _map_link(cfg: dict, cells: list[str]) -> str:
    """The link to the map's cells, and to the protocol re-test for those that are also run there."""
    link = (f"cells {', '.join(f'`{c}`' for c in cells)} of [humanoid_map.md](humanoid_map.md) "
            "(`snakemake -j2 humanoid_map`)")
    rerun = [c for c in cells if c in cfg["humanoid_map"]["protocol"]]
    if rerun:
        link += (f"; {', '.join(f'`{c}`' for c in rerun)} at the paper's protocol too: "
                 "[humanoid_protocol.md](humanoid_protocol.md) (`snakemake -j2 humanoid_protocol`)")
    return link


def ledger_section(cfg: dict, tasks, sums: dict | None = None, variants: dict | None = None,
                   ladder: bool = False) -> list[str]:
    """The interpretation ledger; sums: task -> main summary, variants: variant name -> its summary.json
    (the variants run by this pipeline) for the measured effect of each alternative; ladder: with
    the ladder's rule for tasks the paper never saw."""
    sums, variants = sums or {}, variants or {}
    L = ["## Interpretation ledger", "",
         "Where the paper is ambiguous, what we chose and where to change it (keys of config.yaml), and what the "
         "alternative did where a sensitivity variant measures it (same seeds; success by the headline criterion, "
         "actor units as the mean after the last trial).", ""]
    for task, rows in (("maze", LEDGER), ("humanoid", HUMANOID_LEDGER), ("ladder", LADDER_LEDGER)):
        if task not in tasks and not (task == "ladder" and ladder):
            continue
        L += [f"### {task}", "", "| ambiguity | the paper | our choice | config key | effect of the alternative (measured) |",
              "|---|---|---|---|---|"]
        for topic, paper, key, desc in rows:
            if key is None:
                choice, keytxt = desc, "(fixed)"
            else:
                root = key.split(".")[0] in ROOT_SECTIONS
                value = _get(cfg if root else cfg[task], key)
                if isinstance(desc, dict):
                    choice = f"`{_fmt_value(value)}`: {desc.get(value, '')}"
                else:
                    choice = f"`{_fmt_value(value)}`" + (f": {desc}" if desc else "")
                keytxt = f"`{key}`" if root else f"`{task}.{key}`"
            effect = (ladder_tuned_effect(cfg, key) if task == "ladder"
                      else measured_effect(cfg, task, key, sums.get(task), variants))
            L.append("| " + " | ".join(_cell(x) for x in (topic, paper, choice, keytxt, effect)) + " |")
        L.append("")
    return L


def _stage_cell(firsts: list) -> str:
    seen = [f for f in firsts if f is not None]
    if not seen:
        return "never"
    return f"{len(seen)}/{len(firsts)} runs; first at trial {min(seen)}, median {int(np.median(seen))}"


def _num(x: float) -> str:
    """A return for a table: whole numbers with thousands separators from 1,000 on, else 4 digits."""
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.4g}"


def behaviours_table(rows: list[tuple[str, str, dict]]) -> list[str]:
    """The returns of sitting, falling at once and the scripted stand-up under each reading;
    rows: (name, what changes, the reading's behaviours.json)."""
    L = ["| reading | what changes | γ per step | sit: return (discounted) | fall at once: return (discounted), "
         "steps | scripted stand-up: return (discounted) | first by the discounted return | first over a whole "
         "trial | r of the first step of sitting |", "|---|---|---|---|---|---|---|---|---|"]
    for name, what, b in rows:
        d = b["behaviours"]
        whole = max(d, key=lambda k: d[k]["return"])
        L.append(f"| {name} | {what} | {b['gamma_per_step']:.5g} | {_num(d['sit']['return'])} ({_num(d['sit']['discounted'])}) | "
                 f"{_num(d['fall']['return'])} ({_num(d['fall']['discounted'])}), {d['fall']['steps']} | "
                 f"{_num(d['stand']['return'])} ({_num(d['stand']['discounted'])}) | **{b['best_discounted']}** | "
                 f"{whole} | {b['sit_first_reward']:.3g} |")
    return L


BEHAVIOUR_NAMES = {"sit": "sitting still", "fall": "falling at once", "stand": "standing up"}


def behaviours_verdict(b: dict) -> str:
    """What a reading's behaviours.json says a return-maximizing learner should do, in words:
    which behaviour the discounted return puts first (by how much, if standing), and whether
    over a whole trial standing up earns less than falling or sitting."""
    d = b["behaviours"]
    disc = {k: d[k]["discounted"] for k in d}
    whole = {k: d[k]["return"] for k in d}
    best = b["best_discounted"]
    if best != "stand":
        out = (f"By the discounted return, {BEHAVIOUR_NAMES[best]} ({_num(disc[best])}) beats standing up "
               f"({_num(disc['stand'])}): a learner of this objective has no reason to stand.")
    else:
        runner = max((k for k in disc if k != "stand"), key=disc.get)
        margin = (disc["stand"] - disc[runner]) / abs(disc[runner])
        out = f"By the discounted return, standing up is first, {margin:.1%} above {BEHAVIOUR_NAMES[runner]}."
    best_whole = max(whole, key=whole.get)
    if best_whole != "stand":
        out += (f" Over a whole trial (undiscounted), {BEHAVIOUR_NAMES[best_whole]} ({_num(whole[best_whole])}) earns "
                f"more than standing up ({_num(whole['stand'])})"
                + (": the behaviour the paper reports is worse than the one it calls a failure." if best_whole == "fall"
                   else "."))
    return out


BEHAVIOURS_TEXT = (
    "What the reading makes optimal: the returns of three scripted behaviours from the sitting start "
    "(undiscounted, and discounted from t = 0 with the reading's γ per control step): sitting still for the whole "
    "trial; opening the hips at full speed, which throws the robot backward off the chair within a quarter of a "
    "second (falling at once); and the scripted open-loop stand-up of the tests (up by 1.9 s, then held: a "
    "success). A learner that maximizes the discounted return has no reason to stand where standing is not first.")


def humanoid_section(cfg: dict, s: dict, fig_rel: str, title: str = "Humanoid (Sec. 4.2)", level: int = 2,
                     figures: bool = True, behaviours: dict | None = None, reading: str = "main (config.yaml)") -> list[str]:
    """The humanoid's claims, stages and runs from a summary (the main runs, or a reading of the
    humanoid map at the paper's protocol: another title, a deeper heading level, no figures), and
    what the reading makes optimal (behaviours: its behaviours.json)."""
    m = s["methods"]
    have = [k for k in ("ae", "a") if k in m]
    runs = {k: len(m[k]["seeds"]) for k in have}
    trials = m[have[0]]["trials"]
    crit = m[have[0]]["criterion"]
    k_paper = PAPER_TRIAL["humanoid"]
    h, sub = "#" * level, "#" * (level + 1)
    L = [f"{h} {title}", "",
         f"{', '.join(f'{runs[k]} runs of {k.upper()}-GSBFN' for k in have)}, {trials} trials each "
         f"(the paper reports trial {k_paper}).", ""]
    if trials < k_paper:
        L += [f"**Scale:** these runs stop at trial {trials}, before the paper's trial {k_paper}; counts 'at trial "
              f"{k_paper}' below are at the last trial instead.", ""]
    L += [f"{sub} Claims", "", "The verdict rule is the one stated for the maze.", ""]
    k = {x: sum(m[x]["success"]) for x in have}
    failed = "" if any(k.values()) else f"neither method stands up (criterion `{crit}`)"
    L += claims_table(m, have, runs, crit, "stands up", [
        ("Fig. 11: AE-GSBFN needs fewer basis functions than A-GSBFN", "AE below A", "n_actor",
         "actor units after the last trial", False),
    ], failed=failed)
    both = all(k[x] > 0 for x in have)
    L.append(f"| Both methods learn to stand up (criterion `{crit}`) | both succeeded | "
             + ", ".join(f"{x.upper()} {k[x]}/{runs[x]} {_wilson(k[x], runs[x])}" for x in have) + " | | "
             + f"**{'reproduced' if both else ('not reproduced' + (f' within {trials} trials' if trials < k_paper else ''))}** |")

    def at_paper(x, net):
        vals = [v for v in (m[x].get(f"n_{net}_at_paper_trial") or []) if v is not None]
        return vals if vals else m[x][f"n_{net}"]

    L.append(paper_count_row(m, have, at_paper, trials, k_paper))
    L += ["", "Success by each reading:", ""] + success_readings(m, have, runs)
    if behaviours is not None:
        L += ["", BEHAVIOURS_TEXT, ""] + behaviours_table([(reading, "—", behaviours)])
        L += ["", behaviours_verdict(behaviours)]
    L += ["", "The stages of Fig. 10 in our training histories (first trial at which each appears):", "",
          "| method | i) falls backward | ii) stands up, falls forward | iii) stands and keeps balance |",
          "|---|---|---|---|"]
    for x in have:
        f = m[x].get("first_stage_trial", {})
        L.append(f"| {x.upper()}-GSBFN | " + " | ".join(_stage_cell(f.get(str(st), [])) for st in (1, 2, 3)) + " |")
    L += stage_iii_words(m, have, crit)
    if figures:
        L += ["", f"{sub} Figures", ""]
        L += figure_links(fig_rel, (("fig8_standup", "Fig. 8: learned motion"), ("fig9_model", "Fig. 9: the model"),
                                    ("fig10_stages", "Fig. 10: learning results"),
                                    ("fig11_bases", "Fig. 11: basis functions")))
    else:
        L.append("")
    L += [f"{sub} Every run", "", *runs_cost_lines(m, have, "control step"), "| method | seed | success | actor | critic | wall time (s) | µs/step |",
          "|---|---|---|---|---|---|---|"]
    for x in have:
        e = m[x]
        for i, seed in enumerate(e["seeds"]):
            L.append(f"| {x} | {seed} | {'yes' if e['success'][i] else 'no'} | {e['n_actor'][i]} | {e['n_critic'][i]} | "
                     f"{_timing(e, i)} |")
    L.append("")
    return L


def paper_count_row(m: dict, have: list, at_paper, trials: int, k_paper: int) -> str:
    """The paper's one unit count of the humanoid ("72 in both actor and critic networks" at trial
    2922, in the story of Fig. 10): one row, since the paper names no method for it (nor the run)."""
    pa, pc = PAPER["humanoid_counts"]
    ours = "; ".join(f"{x.upper()} actor {mean_interval(at_paper(x, 'actor')).fmt()}, critic "
                     f"{mean_interval(at_paper(x, 'critic')).fmt()}" for x in have)
    return (f"| Basis functions at trial {k_paper} (the paper names no method) | actor {pa}, critic {pc} (one run, "
            f"method not named) | {ours} | | **not comparable**: {'the runs stop before that trial; ' if trials < k_paper else ''}"
            "the paper names neither the method nor the run, and the count follows the exploration noise, which the "
            "paper does not give |")


def stage_iii_words(m: dict, have: list, crit: str) -> list[str]:
    """Why a method can reach stage iii in training yet count no success: the stage is read off the
    training trials (with exploration noise), success off the criterion (`greedy_rollout`: the policy
    without noise, after training)."""
    out = []
    for x in have:
        reached = sum(f is not None for f in m[x].get("first_stage_trial", {}).get("3", []))
        stands = sum(m[x]["success"])
        if reached > stands:
            out.append(f"{x.upper()}-GSBFN reaches stage iii in a training trial in {reached} of its "
                       f"{len(m[x]['success'])} runs but succeeds in {stands}")
    if not out:
        return []
    return ["", "; ".join(out) + f": a stage is read off the training trials, with the exploration noise on, while "
            f"success (criterion `{crit}`) is read off the trained policy"
            + (" without noise, after training" if crit == "greedy_rollout" else "")
            + ". A training trial that stood once is not a policy that stands (the success table above reads "
            "success the other ways too)."]


HEADLINE = "## The claims at a glance"


def claim_rows(lines: list[str]) -> list[list[str]]:
    """The rows of a section's claims table (claim, paper, ours, AE − A, verdict), as cells."""
    start = lines.index("| claim (paper) | paper | ours (95 % interval) | AE − A (95 % interval) or test | verdict |")
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def headline(sections: list[tuple[str, list[str]]], ladder: Path | None, control: Path | None = None,
             ablation: Path | None = None) -> list[str]:
    """Every claim of the paper with its verdict, one table (the README shows the same table):
    the rows of each task's claims table, the ladder's claim about the state's dimension (with the
    ablation's finding, its summary.json), and whether the humanoid as modelled is learnable (the
    positive control's summary)."""
    L = [HEADLINE, "", "| claim of the paper | the paper | ours | verdict |", "|---|---|---|---|"]
    whose = None
    if control is not None:  # a humanoid row whose learners do not stand up says whose failure that is
        from .positive_control.summary import headline_row, whose_failure

        whose = whose_failure(control, reading="main")
    for task, lines in sections:
        for claim, paper, ours, diff, v in claim_rows(lines):
            ours = f"{ours}; AE − A {diff}" if diff and not diff.startswith("Fisher") else (f"{ours}; {diff}" if diff else ours)
            if task == "humanoid" and whose and ("not reproduced" in v or "neither method stands up" in v):
                v = f"{v}; {whose}"
            L.append(f"| {task}: {claim} | {paper} | {ours} | {v} |")
    if ladder is not None:
        L.append(ladder_claim_row(ladder, ablation))
    if control is not None:
        L.append(headline_row(control))
    return L + [""]


BOTTOM_LINE = "## Bottom line"
VERDICTS = ("reproduced", "partly", "not reproduced", "not comparable", "no evidence")


def verdict_tally(headline_lines: list[str]) -> dict[str, int]:
    """How many rows of the headline table carry each verdict (its last cell's bold word)."""
    tally = dict.fromkeys(VERDICTS, 0)
    for line in headline_lines:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[-1].startswith("**"):
            word = cells[-1][2:].split("**", 1)[0]
            if word in tally:  # (a row that tests no claim of the paper, e.g. the positive control's, is not one)
                tally[word] += 1
    return tally


def bottom_line(headline_lines: list[str], sums: dict, grid: dict | None) -> list[str]:
    """Three sentences (the README opens with the same): the tally of the headline's verdicts, the
    sharpest finding (the fixed grid against both learners on the maze, when it does at least as well
    as both), and what to run and read first."""
    tally = verdict_tally(headline_lines)
    n = sum(tally.values())
    first = (f"Of the paper's {n} claims tested here, " + ", ".join(f"{v} {k}" for k, v in tally.items() if v)
             + " ([the verdicts' rule](#claims), [the terms](../docs/glossary.md)).")
    second = ""
    if grid is not None and "maze" in sums and set(sums["maze"]["methods"]) >= {"a", "ae"}:
        m = sums["maze"]["methods"]
        kg, ng = sum(grid["success"]), len(grid["success"])
        k = {x: sum(m[x]["success"]) for x in ("a", "ae")}
        nn = {x: len(m[x]["success"]) for x in ("a", "ae")}
        if all(kg / ng >= k[x] / nn[x] for x in k):
            second = (f"The sharpest finding: on the maze the fixed grid the paper argues against reaches G in {kg}/{ng} "
                      f"runs, A-GSBFN in {k['a']}/{nn['a']} and AE-GSBFN, the paper's method, in {k['ae']}/{nn['ae']} "
                      f"(Fisher p = {fisher_two_sided(kg, ng, k['ae'], nn['ae']):.3f} for the grid against AE-GSBFN). ")
    third = ("To check any of it, `snakemake -j2 paper` rebuilds every page and figure from the committed `data/` "
             "without training; then read the report's [In short](#in-short).")
    return [BOTTOM_LINE, "", first + " " + second + third, ""]


def _seed_span(seeds: list[int]) -> str:
    return f"{seeds[0]}-{seeds[-1]} ({len(seeds)})" if len(seeds) > 1 else f"{seeds[0]} (1)"


def in_short(sums: dict, control: Path | None = None) -> list[str]:
    """The headline numbers in a sentence each, computed like the tables below, and the positive
    control's bottom line (whose failure the humanoid rows are) where its summary is given."""
    L = ["## In short", ""]
    for task, what, paper in (("maze", "reached G", "the paper: AE 18/20, A 9/20"),
                              ("humanoid", "stood up", "the paper: both methods succeeded")):
        if task not in sums or set(sums[task]["methods"]) != {"a", "ae"}:
            continue
        m = sums[task]["methods"]
        k = {x: sum(m[x]["success"]) for x in m}
        n = {x: len(m[x]["success"]) for x in m}
        p = fisher_two_sided(k["ae"], n["ae"], k["a"], n["a"])
        units = {x: float(np.mean(m[x]["n_actor"])) for x in m}
        L.append(f"- **{task}** ({m['ae']['trials']} trials per run): AE-GSBFN {what} in {k['ae']}/{n['ae']} runs, "
                 f"A-GSBFN in {k['a']}/{n['a']} (Fisher p = {p:.3f}; {paper}); the actor ends with "
                 f"{units['ae']:.0f} units under AE-GSBFN and {units['a']:.0f} under A-GSBFN.")
        if task == "humanoid" and control is not None and not any(k.values()):
            from .positive_control.summary import whose_failure

            L[-1] = f"{L[-1][:-1]}; {whose_failure(control, reading='main')}."
    if control is not None:
        from .positive_control import summary as PS

        s = json.loads(Path(control).read_text())
        L.append("- **positive control** ([positive_control.md](positive_control.md)): "
                 + " ".join(PS.in_short(s)))
    L.append("")
    return L


def _grid_count(cfg: dict) -> int:
    return humanoid_grid(cfg).count


def write_report(cfg: dict, summaries: list[Path], figures_dir: Path, out: Path, cfg_name: str = "config.yaml",
                 baseline: Path | None = None, variants: dict | None = None, behaviours: Path | None = None,
                 ladder: Path | None = None, notice: str = "", control: Path | None = None,
                 ablation: Path | None = None):
    """paper_report/README.md. baseline: the grid runs' summary.json (the baseline section);
    variants: sensitivity variant name -> summary.json, for the ledger's measured effects;
    behaviours: the humanoid's behaviours.json (what the main reading makes optimal); ladder: the
    ladder's summary.json (the section "Is the learner sound?"); control: the positive control's
    summary.json (the headline's learnability row); ablation: the ablation's summary.json (its
    finding beside the ladder's headline row; read only with the ladder's); notice: the stale-results notice
    (pipeline/data.py), put first."""
    out = Path(out)
    fig_rel = os.path.relpath(Path(figures_dir), out.parent)
    sums = {json.loads(Path(p).read_text())["task"]: json.loads(Path(p).read_text()) for p in summaries}
    cfg_text = C.canonical(cfg)
    revs = "; ".join(f"{task}: " + ", ".join(f"`{r}`" for r in s.get("code_revisions", ["unknown"]))
                     for task, s in sorted(sums.items()))
    L = ["# Replication report: AE-GSBFN vs A-GSBFN (Iida et al.)", "",
         "Generated by the pipeline (`snakemake -j2`) from the runs it trained; do not edit by hand.", "",
         f"- Code revision that trained the runs: {revs}",
         "- Environment of the runs: " + "; ".join(f"{task}: " + " / ".join(
             describe(e) for e in s.get("environments", [{}])) for task, s in sorted(sums.items())),
         "- Runs: " + "; ".join(f"{t}: " + ", ".join(f"{m} seeds {_seed_span(e['seeds'])}" for m, e in
                                                     sorted(s["methods"].items())) for t, s in sorted(sums.items())),
         f"- Configuration: `{cfg_name}` (sha256 of the resolved task configuration "
         f"`{hashlib.sha256(cfg_text.encode()).hexdigest()[:16]}`); its values are in the ledger below", ""]
    sections = []
    if "maze" in sums:
        sections.append(("maze", maze_section(cfg, sums["maze"], fig_rel)))
    if "humanoid" in sums:
        sections.append(("humanoid", humanoid_section(cfg, sums["humanoid"], fig_rel,
                                                      behaviours=None if behaviours is None else
                                                      json.loads(Path(behaviours).read_text()))))
    table = headline(sections, ladder, control, ablation)
    grid = json.loads(Path(baseline).read_text())["methods"]["grid"] if baseline is not None else None
    L += bottom_line(table, sums, grid)
    L += table
    L += in_short(sums, control)
    if baseline is not None and "maze" in sums:
        g = grid
        L[-1:-1] = [f"- **fixed grid** (maze, the grid allocation the paper argues against): G reached in "
                    f"{sum(g['success'])}/{len(g['success'])} runs with {int(np.mean(g['n_actor']))} units per network, "
                    "placed before training; the humanoid's 8-D state would need "
                    f"{_grid_count(cfg):,} at the same resolution (baseline section)."]
    for task, lines in sections:
        L += lines
        if task == "maze" and baseline is not None:
            L += baseline_section(cfg, sums["maze"], json.loads(Path(baseline).read_text()), fig_rel)
    if ladder is not None:
        L += learner_soundness_section(ladder)
    L += ["## Sensitivity", "",
          "How each verdict depends on the readings in the ledger below: [sensitivity.md](sensitivity.md), written by "
          "`snakemake -j2 sensitivity` (every alternative trained on the same seeds); where in the elimination "
          "parameters AE-GSBFN could beat A-GSBFN: [claim_map.md](claim_map.md) (`snakemake -j2 claim_map`). "
          "The humanoid under other readings of Sec. 4.2 (the unit of γ, the reward's time unit, the failure term's "
          "weight, the noise, u_max's unit, the allocation test, M's pitch pair, the torque limits), what each "
          "reading makes optimal and where the units go: [humanoid_map.md](humanoid_map.md) (`snakemake -j2 "
          "humanoid_map`); the claims re-tested at the paper's protocol under the map's chosen readings: "
          "[humanoid_protocol.md](humanoid_protocol.md) (`snakemake -j2 humanoid_protocol`); a deep-RL agent (PPO) on the same "
          "environment, the positive control: [positive_control.md](positive_control.md) "
          "(`snakemake -j2 positive_control`).", ""]
    L += ledger_section(cfg, sums, sums, variants, ladder=ladder is not None)
    write_page(out, "\n".join(L) + "\n", notice)
