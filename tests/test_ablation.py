"""The ablation (beyond the paper): its cells laid on the ladder's chosen cells, the factors' main
effects on hand-made runs, the configuration's checks, the DAG of `snakemake -n ablation`, and a
tiny `snakemake ablation` for real."""

import json

import numpy as np
import pytest
import yaml

from conftest import ROOT, snakemake
from gsbfn.core import config as C
from gsbfn.core.stats import mean_interval
from gsbfn.pipeline.ablation import spec as S
from gsbfn.pipeline.ablation.report import cost_lines, main_effects
from gsbfn.pipeline.kit import duration
from gsbfn.pipeline.ladder.report import _n


def _chosen():
    """A chosen cell as gsbfn ladder select writes it: the ladder's learner with a tuned cell over it."""
    cfg = C.resolve({})
    cell = C.ladder_cells(cfg, "ae")[-1]
    return cfg, C.ladder_cell_config(cfg, "ae", cell["name"])


def test_the_cells_are_trace_by_horizon_named_by_their_values():
    cfg = C.resolve({})
    assert [c["name"] for c in S.cells(cfg)] == [
        "trace-off-gamma-0-9-lambda-0-6", "trace-off-gamma-0-99-lambda-0-9",
        "trace-on-gamma-0-9-lambda-0-6", "trace-on-gamma-0-99-lambda-0-9"]
    named = C.resolve({"ablation": {"actor_lambda": 0.5, "horizons": [{"gamma": 0.95, "lambda": 0.7}]}})
    assert [c["name"] for c in S.cells(named)] == ["trace-off-gamma-0-95-lambda-0-7", "trace-on-la-0-5-gamma-0-95-lambda-0-7"]
    # the grid only where the state is small enough; the ladder's first seeds
    assert S.rung_methods(cfg, "InvertedPendulum-v5") == ["a", "ae", "grid"]
    assert S.rung_methods(cfg, "Swimmer-v5") == ["a", "ae"]
    assert S.rung_seeds(cfg, "InvertedPendulum-v5") == list(range(1, 11))
    assert S.rung_seeds(cfg, "Swimmer-v5") == [1, 2, 3, 4, 5]
    assert len(S.rung_runs(cfg)) == 4 * (3 * 10 + 2 * 5 + 2 * 5) and len(S.humanoid_runs(cfg)) == 2 * 2 * 10
    screen = C.resolve({"ablation": {"screen": True}})
    assert len(S.rung_runs(screen)) == 4 * (3 + 2 + 2) and S.humanoid_seeds(screen) == [1]


def test_a_cell_is_the_chosen_cell_with_the_factor_and_nothing_else():
    cfg, chosen = _chosen()
    for c in S.cells(cfg):
        out = S.cell_config(chosen, cfg, c["name"])
        agent, before = out["ladder"]["learner"]["agent"], chosen["ladder"]["learner"]["agent"]
        assert (agent["gamma"], agent["lambda"]) == (c["gamma"], c["lambda"])
        if c["on"]:
            assert agent["actor_trace"] is True and "actor_lambda" not in agent
        else:
            assert "actor_trace" not in agent and "actor_lambda" not in agent  # absent, not false
        # C, sigma, T_erase and every other key as the ladder chose them
        rest = {k: v for k, v in agent.items() if k not in ("gamma", "lambda", "actor_trace")}
        assert rest == {k: v for k, v in before.items() if k not in ("gamma", "lambda")}
        assert {k: v for k, v in out["ladder"]["learner"].items() if k != "agent"} == \
            {k: v for k, v in chosen["ladder"]["learner"].items() if k != "agent"}
    # an off cell removes a trace the chosen cell had; the humanoid's cells are the reading's
    traced = json.loads(json.dumps(chosen))
    traced["ladder"]["learner"]["agent"].update(actor_trace=True, actor_lambda=0.3)
    assert "actor_trace" not in S.cell_config(traced, cfg, S.cells(cfg)[0]["name"])["ladder"]["learner"]["agent"]
    on = S.humanoid_config(cfg, "trace-on")["humanoid"]["agent"]
    assert on["actor_trace"] is True and on["gamma_per"] == "second" and on["lambda_per"] == "second"
    assert "actor_trace" not in S.humanoid_config(cfg, "trace-off")["humanoid"]["agent"]
    assert S.humanoid_config(cfg, "trace-off")["humanoid"]["network"]["delta_max"] == 0.005


def test_main_effects_are_paired_differences_with_known_answers():
    cfg = C.resolve({"ablation": {"rungs": [{"env": "Pendulum-v1", "seeds": 2}]}})
    names = [c["name"] for c in S.cells(cfg)]  # off-short, off-long, on-short, on-long
    base = {"off-short": 0.0, "off-long": -10.0, "on-short": 5.0, "on-long": 20.0}
    shift = {"a": 0.0, "ae": 1.0, "grid": 3.0}
    rung = {"index": 0, "methods": {m: {n: {"seeds": [1, 2], "final_return": [v + shift[m] + s for s in (0.0, 2.0)],
                                            "n_actor": [1, 1]} for n, v in zip(names, base.values())}
                                    for m in ("a", "ae", "grid")}}
    effects = {e["contrast"]: e for e in main_effects(cfg, rung)}
    trace = effects["on − off"]
    # (5 - 0 and 20 + 10, for each learner and seed): mean 17.5 over 12 pairs
    assert trace["factor"] == "actor trace" and trace["pairs"] == 12 and trace["effect"].value == pytest.approx(17.5)
    # (the pairs in order: per learner, the short horizon's two seeds, then the long one's)
    assert trace["effect"] == mean_interval(np.array([5.0, 5.0, 30.0, 30.0] * 3), seed=0)
    assert effects["γ 0.99, λ 0.9 − γ 0.9, λ 0.6"]["effect"].value == pytest.approx((-10 + 15) / 2)
    assert effects["AE-GSBFN − A-GSBFN"]["effect"].value == pytest.approx(1.0)
    assert effects["fixed grid − A-GSBFN"]["effect"].value == pytest.approx(3.0)
    assert effects["AE-GSBFN − A-GSBFN"]["effect"].low == pytest.approx(1.0)  # no spread: a point


def _found(learns: dict, stood: dict, screen=False) -> dict:
    """An ablation summary of hand-made cells: learns[(env, method)] is the cells that learn (indices
    into S.cells), stood[(method, on)] the humanoid's stand-ups of 10."""
    cfg = C.resolve({})
    cells, rungs = S.cells(cfg), []
    for env, dim in (("Low-v0", 4), ("Big-v0", 9)):
        rungs.append({"env": env, "dim": dim, "effects": [
            {"factor": "actor trace", "contrast": "on − off", "pairs": 8, "effect": {"value": 12.5, "low": 1.25, "high": 30.0}},
            {"factor": "horizon", "contrast": "γ 0.99, λ 0.9 − γ 0.9, λ 0.6", "pairs": 8,
             "effect": {"value": -4.0, "low": -9.0, "high": 2.0}},
            {"factor": "learner", "contrast": "AE-GSBFN − A-GSBFN", "pairs": 4, "effect": {"value": 1.0, "low": 0.5, "high": 2.0}}],
            "cells": [{"method": m, "cell": c["name"], "actor_trace": c["on"], "gamma": c["gamma"], "lambda": c["lambda"],
                       "runs": 5, "learns": i in learns.get((env, m), ())} for m in ("a", "ae") for i, c in enumerate(cells)]})
    humanoid = [{"method": m, "actor_trace": on, "stood": stood.get((m, on), 0), "runs": 10} for m in ("a", "ae") for on in (False, True)]
    effects = [{"factor": "actor trace", "contrast": "on − off", "pairs": 20, "effect": {"value": 55.5, "low": 38.25, "high": 74.5}}]
    return {"screen": screen, "rungs": rungs, "humanoid": humanoid, "humanoid_effects": effects, "reading": "rate-gl-s-dmax"}


def test_the_finding_says_where_cells_learn_the_effects_and_the_stand_ups():
    from gsbfn.pipeline.ablation.report import finding

    none = finding(_found({}, {}))
    assert "Cells that learn by the ladder's test: Low-v0 (4-D), none; Big-v0 (9-D), none." in none
    assert ("The actor trace's main effect on the final return (on − off, mean [95 % interval]): Low-v0 12.5 "
            "[1.25, 30.0], Big-v0 12.5 [1.25, 30.0].") in none
    assert "The horizon's main effect on the final return (γ 0.99, λ 0.9 − γ 0.9, λ 0.6): Low-v0 -4.00 [-9.00, 2.00]" in none
    assert "learner" not in none  # (the allocation is said by which learners' cells learn)
    assert none.endswith("On the humanoid (reading `rate-gl-s-dmax`, the paper's protocol), A-GSBFN stood up in 0 of "
                         "10 runs with the trace and in 0 of 10 runs without it; AE-GSBFN stood up in 0 of 10 runs with "
                         "the trace and in 0 of 10 runs without it; the actor trace's main effect on its greedy return "
                         "(on − off) is 55.5 [38.2, 74.5].")
    assert "|" not in none and "\n" not in none and "a screen" not in none
    some = finding(_found({("Low-v0", "a"): (3,), ("Low-v0", "ae"): (1, 3)}, {("ae", True): 2}, screen=True))
    assert ("Cells that learn by the ladder's test: Low-v0 (4-D), A-GSBFN with the trace at γ 0.99, λ 0.9 and "
            "AE-GSBFN in 2 of its 4 cells; Big-v0 (9-D), none.") in some
    assert "A-GSBFN stood up in 0 of 10 runs with the trace and in 0 of 10 runs without it; AE-GSBFN stood up in 2 " \
           "of 10 runs with the trace and in 0 of 10 runs without it;" in some
    assert "([ablation.md](ablation.md), a screen: one seed per cell)" in some
    grid = _found({}, {})
    grid["rungs"][0]["cells"] += [dict(c, method="grid", learns=c["cell"] != S.cells(C.resolve({}))[0]["name"])
                                  for c in grid["rungs"][0]["cells"] if c["method"] == "a"]
    assert "Low-v0 (4-D), the fixed grid in 3 of its 4 cells; Big-v0 (9-D), none." in finding(grid)
    assert "the ablation (a screen: one seed per cell) laid" in finding(_found({}, {}, screen=True), link=False)
    assert "the ablation laid" in finding(_found({}, {}), link=False)


def test_the_finding_goes_beside_the_ladder_s_headline_row_and_leaves_its_verdict(tmp_path):
    from gsbfn.pipeline.ablation.report import finding
    from gsbfn.pipeline.ladder.report import ladder_claim_row

    found = _found({}, {})
    found["finding"] = finding(found)
    path = tmp_path / "ablation.json"
    path.write_text(json.dumps(found))
    ladder = tmp_path / "ladder.json"
    rung = {"env": "Big-v0", "dim": 9, "budget": 1000, "anchors": [{"algorithm": "TD3", "score": 100.0}],
            "random": {"returns": [0.0] * 100, "mean_return": 0.0},
            "methods": {m: {"final_return": [1.0, 2.0, 3.0], "seeds": [1, 2, 3]} for m in ("a", "ae")}}
    ladder.write_text(json.dumps({"rungs": [rung], "learns": {"margin": 0.1}}))
    without, with_ = ladder_claim_row(ladder), ladder_claim_row(ladder, path)
    assert with_ == without.replace(" | **no evidence** |", f". {found['finding']} | **no evidence** |")
    assert with_.count(" | ") == 3  # (still four cells, the verdict the ladder's alone)


def test_the_cost_is_estimated_from_the_runs_it_repeats(tmp_path):
    cfg = C.resolve({"ablation": {"rungs": [{"env": "Pendulum-v1", "seeds": 2}], "humanoid": {"seeds": 3, "methods": ["ae"]}}})
    for where, walls in (("ladder/Pendulum-v1/a", [10.0, 30.0]), ("ladder/Pendulum-v1/ae", [40.0]),
                         ("humanoid/ae", [100.0, 200.0])):
        for i, w in enumerate(walls):
            (tmp_path / where / f"seed{i + 1}").mkdir(parents=True)
            (tmp_path / where / f"seed{i + 1}" / "run.json").write_text(json.dumps({"wall_time_s": w}))
    est = S.cost_estimate(cfg, tmp_path / "ladder", tmp_path / "humanoid", tmp_path / "ablation")
    rows = {(r["where"], r["method"]): (r["runs"], r["done"], r["seconds"]) for r in est["rows"]}
    # 4 cells x 2 seeds on the rung; 2 trace levels x 3 seeds on the humanoid; no grid run in data: unmeasured
    assert rows == {("Pendulum-v1", "a"): (8, 0, 8 * 20.0), ("Pendulum-v1", "ae"): (8, 0, 8 * 40.0),
                    ("Pendulum-v1", "grid"): (8, 0, None), ("humanoid", "ae"): (6, 0, 6 * 150.0)}
    assert est["seconds"] == 160 + 320 + 900 and est["unmeasured"] == ["Pendulum-v1/grid"]
    # the ablation's own runs in data/: not counted again, and a missing run of their cell priced by them
    on, off = (t["name"] for t in sorted(S.trace_levels(cfg), key=lambda t: not t["on"]))
    for where, walls in ((f"ablation/humanoid/ae/{on}", [1000.0, 1200.0]), (f"ablation/humanoid/ae/{off}", [90.0]),
                         (f"ablation/Pendulum-v1/grid/{S.cells(cfg)[0]['name']}", [7.0, 9.0])):
        for i, w in enumerate(walls):
            (tmp_path / where / f"seed{i + 1}").mkdir(parents=True)
            (tmp_path / where / f"seed{i + 1}" / "run.json").write_text(json.dumps({"wall_time_s": w}))
    est = S.cost_estimate(cfg, tmp_path / "ladder", tmp_path / "humanoid", tmp_path / "ablation")
    rows = {(r["where"], r["method"]): (r["runs"], r["done"], r["seconds"]) for r in est["rows"]}
    # the trace-on cell: its third seed at 1100 s; the trace-off cell: its two others at 90 s
    assert rows[("humanoid", "ae")] == (6, 3, 1100.0 + 2 * 90.0)
    # the grid's first cell is done, but its three other cells have no run to price them by
    assert rows[("Pendulum-v1", "grid")] == (8, 2, None) and est["unmeasured"] == ["Pendulum-v1/grid"]
    lines = cost_lines(est)
    assert "humanoid AE-GSBFN: 3 of 6 runs in data/; the 3 left: 21 min (about 7 min a run, by the ablation's runs)" in lines
    assert lines[-1].startswith(f"left in all: {duration(160 + 320 + 1280)} of one core")


def test_the_plan_counts_the_committed_runs_and_refuses_a_missing_data_folder(tmp_path, capsys):
    from gsbfn import cli

    assert cli.main(["ablation", "plan", "--data", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert f"--data {tmp_path / 'nowhere'}: no such folder" in err
    assert cli.main(["ablation", "plan", "--data", str(ROOT / "data")]) == 0
    lines = capsys.readouterr().out.splitlines()
    cfg = C.resolve({})
    held = {(env, m): sum((ROOT / "data" / "ablation" / env / m / c["name"] / f"seed{s}" / "run.json").exists()
                          for c in S.cells(cfg) for s in S.rung_seeds(cfg, env))
            for env in S.rung_envs(cfg) for m in S.rung_methods(cfg, env)}
    held.update({("humanoid", m): sum((ROOT / "data" / "ablation" / "humanoid" / m / t["name"] / f"seed{s}" / "run.json").exists()
                                      for t in S.trace_levels(cfg) for s in S.humanoid_seeds(cfg))
                 for m in S.humanoid_methods(cfg)})
    label = {"a": "A-GSBFN", "ae": "AE-GSBFN", "grid": "fixed grid"}
    for (where, m), k in held.items():
        n = (len(S.cells(cfg)) * len(S.rung_seeds(cfg, where)) if where != "humanoid"
             else len(S.trace_levels(cfg)) * len(S.humanoid_seeds(cfg)))
        said = f"{where} {label[m]}: {k} of {n} runs in data/; " + ("complete" if k == n else f"the {n - k} left: ")
        assert any(line.startswith(said) for line in lines), (where, m)
    assert lines[-1].startswith("left in all: ")


@pytest.mark.parametrize("raw,match", [
    ({"ablation": {"horizon": [{"gamma": 0.9, "lambda": 0.6}]}}, "ablation: Additional properties .*'horizon'"),
    ({"ablation": {"horizons": [{"gamma": 1.0, "lambda": 0.6}]}}, r"ablation.horizons.0.gamma: 1.0 is not allowed"),
    ({"ablation": {"actor_trace": [True, True]}}, "ablation.actor_trace"),
    ({"ablation": {"rungs": [{"env": "InvertedPendulum-v5"}]}}, "'seeds' is a required property"),
    ({"ablation": {"humanoid": {"methods": ["grid"]}}}, "ablation.humanoid.methods.0: 'grid' is not allowed"),
])
def test_a_bad_ablation_key_is_refused_by_the_schema(raw, match):
    with pytest.raises(C.ConfigError, match=match):
        C.resolve(raw)


@pytest.mark.parametrize("raw,match", [
    ({"ablation": {"rungs": [{"env": "Hopper-v5", "seeds": 1}]}}, r"ablation.rungs\[0\].env: 'Hopper-v5' is not a rung"),
    ({"ablation": {"rungs": [{"env": "Swimmer-v5", "seeds": 11}]}},
     r"ablation.rungs\[0\].seeds: 11, but the ladder has 10 evaluation seeds on Swimmer-v5"),
    ({"ablation": {"rungs": [{"env": "Swimmer-v5", "seeds": 1}, {"env": "Swimmer-v5", "seeds": 2}]}}, "a rung already"),
    ({"ablation": {"humanoid": {"reading": "no-such"}}}, "reading 'no-such' is not in positive_control.readings"),
])
def test_what_the_schema_cannot_say_is_refused_by_the_check(raw, match):
    with pytest.raises(C.ConfigError, match=match):
        S.check(C.resolve(raw))


def test_the_workflow_stops_on_a_bad_ablation_rung(root, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"ablation": {"rungs": [{"env": "Hopper-v5", "seeds": 1}]}}))
    proc = snakemake(root, tmp_path, "-n", "ablation", "--configfile", str(bad))
    assert proc.returncode != 0 and "ablation.rungs[0].env: 'Hopper-v5' is not a rung" in proc.stdout + proc.stderr


def _job_counts(out: str) -> dict:
    table = out[out.index("Job stats:"):].splitlines()[3:]
    return {line.split()[0]: int(line.split()[1]) for line in table if len(line.split()) == 2 and line.split()[1].isdigit()}


@pytest.mark.parametrize("configfile,runs", [("configs/small.yaml", (4 * (3 + 3), 2 * 2)),
                                             ("configs/ablation-screen.yaml", (4 * (3 + 2 + 2), 2 * 2))])
def test_the_ablation_plans_one_job_per_run(root, tmp_path, configfile, runs):
    proc = snakemake(root, tmp_path, "-n", "ablation", "--configfile", str(root / configfile))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-2000:]
    counts = _job_counts(out)
    assert (counts["ablation_train"], counts["ablation_humanoid_train"]) == runs
    assert counts["ablation_report"] == 1 and counts["ablation"] == 1
    # each run is packed into data/ablation as it finishes
    assert "data-small/ablation/" in out if "small" in configfile else "data/ablation/" in out


def test_the_default_pipeline_does_not_plan_the_ablation_without_its_data(root, tmp_path):
    proc = snakemake(root, tmp_path, "-n", "--configfile", str(root / "configs" / "small.yaml"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-2000:]
    assert "ablation.md" not in out and "rule ablation" not in out and "results-small/ablation/" not in out
    assert "rule report:" in out  # (the dry run did plan the default pipeline)


# ---------------------------------------------------------------------- the pipeline, for real
TINY = {
    "seeds": 1, "tasks": ["humanoid"], "humanoid": {"trials": 2},
    "ladder": {"seeds": 1, "ppo_seeds": 0, "tuning": {"seeds": [1001], "grid": [{"key": "shape_scale", "values": [1.0]}]},
               "rungs": [{"env": "Pendulum-v1", "dim": 3, "budget": 400, "threshold": -400,
                          "anchors": [{"algorithm": "TD3", "score": -152, "steps": 20000}]}]},
    "ablation": {"rungs": [{"env": "Pendulum-v1", "seeds": 1}], "humanoid": {"seeds": 1}},
}


@pytest.fixture(scope="module")
def tiny(root, tmp_path_factory):
    """`snakemake -j2 ablation` on a tiny configuration: Pendulum-v1 at 400 env steps, one seed, and
    the humanoid at 2 trials."""
    work = tmp_path_factory.mktemp("ablation")
    small = yaml.safe_load((root / "configs" / "small.yaml").read_text())
    for key, val in TINY.items():
        small[key] = {**small.get(key, {}), **val} if isinstance(val, dict) else val
    cfg = work / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(small, sort_keys=False))
    proc = snakemake(root, work, "-j2", "ablation", "--configfile", str(cfg), timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work, C.load(cfg)


@pytest.mark.slow  # a tiny ladder, 12 ablation runs and 4 humanoid runs
def test_a_tiny_ablation_writes_its_page_from_its_packed_runs(tiny):
    work, cfg = tiny
    md = (work / "paper_report-small" / "ablation.md").read_text()
    assert (work / "figures-small" / "ablation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "](../figures-small/ablation.png)" in md and "*Beyond the paper*" in md
    res = work / "results-small"
    for m in ("a", "ae", "grid"):
        chosen = C.load_raw(res / "ladder" / "Pendulum-v1" / m / "config.yaml")["ladder"]["learner"]
        for c in S.cells(cfg):
            run = json.loads((work / "data-small" / "ablation" / "Pendulum-v1" / m / c["name"] / "seed1" / "run.json").read_text())
            learner = run["config"]["ladder"]["learner"]
            assert run["summary"]["total_steps"] == 400 and run["seed"] == 1
            # the factor on top of the rung's chosen cell, the rest unchanged
            assert learner["agent"].get("actor_trace") is (True if c["on"] else None)
            assert (learner["agent"]["gamma"], learner["agent"]["lambda"]) == (c["gamma"], c["lambda"])
            assert learner["shape_scale"] == chosen["shape_scale"]
            assert learner["agent"]["noise"] == chosen["agent"]["noise"]
            assert learner["network"]["T_erase"] == chosen["network"]["T_erase"]
            f = run["summary"]["eval_return"]
            row = f"| {dict(a='A-GSBFN', ae='AE-GSBFN', grid='fixed grid')[m]} | {'on' if c['on'] else 'off'} " \
                  f"| {c['gamma']:g} | {c['lambda']:g} | {_n(f)} [{_n(f)}, {_n(f)}] (1) |"
            assert row in md, row
    rows = [line for line in md.splitlines() if line.startswith("| ")]
    assert len([r for r in rows if r.endswith(("| no |", "| **yes** |"))]) == 3 * 4
    effects = [r.split(" | ")[:2] for r in rows if " − " in r]
    assert effects == [["| actor trace", "on − off"], ["| horizon", "γ 0.99, λ 0.9 − γ 0.9, λ 0.6"],
                       ["| learner", "AE-GSBFN − A-GSBFN"], ["| learner", "fixed grid − A-GSBFN"],
                       ["| actor trace", "on − off"]]  # (the last: the humanoid's)
    # pairs: 3 learners x 2 levels of the other factor x 1 seed; AE − A: 4 cells x 1 seed; the humanoid: 2 x 1
    assert [r.rsplit(" | ", 1)[1] for r in rows if " − " in r] == ["6 |", "6 |", "4 |", "4 |", "2 |"]
    humanoid = [r for r in rows if "/1 [" in r]
    assert len(humanoid) == 2 * 2
    greedy = {}
    for m in ("a", "ae"):
        for t in ("trace-off", "trace-on"):
            run = json.loads((work / "data-small" / "ablation" / "humanoid" / m / t / "seed1" / "run.json").read_text())
            assert run["config"]["humanoid"]["agent"].get("actor_trace") is (True if t == "trace-on" else None)
            assert run["config"]["humanoid"]["trials"] == cfg["humanoid"]["trials"] and run["seed"] == 1
            greedy[m, t] = run["summary"]["greedy_return"]
    effect = np.mean([greedy[m, "trace-on"] - greedy[m, "trace-off"] for m in ("a", "ae")])
    assert [r for r in rows if " − " in r][-1].startswith(f"| actor trace | on − off | {_n(effect)} [")
    # what it found, for the headline and ladder.md: the page's numbers, in one sentence, which the page opens with
    found = json.loads((res / "ablation" / "summary.json").read_text())
    assert f"**In short.** {found['finding'].replace(' ([ablation.md](ablation.md))', '')}\n" in md
    assert [c["learns"] for c in found["rungs"][0]["cells"]] == [r.endswith("| **yes** |") for r in rows
                                                                 if r.endswith(("| no |", "| **yes** |"))]
    assert f"The actor trace's main effect on the final return (on − off, mean [95 % interval]): Pendulum-v1 " \
           f"{effects_cell(rows, 0)}" in found["finding"]
    for m, label in (("a", "A-GSBFN"), ("ae", "AE-GSBFN")):
        on, off = (found_stood(found, t, m) for t in (True, False))
        assert f"{label} stood up in {on} of 1 runs with the trace and in {off} of 1 runs without it" in found["finding"]
    assert found["finding"].endswith(f"the actor trace's main effect on its greedy return (on − off) is "
                                     f"{effects_cell(rows, 4)}.")


def effects_cell(rows: list[str], i: int) -> str:
    """The i-th main effect's interval as the page's effects table gives it."""
    return [r for r in rows if " − " in r][i].split(" | ")[2]


def found_stood(found: dict, on: bool, method: str) -> int:
    return next(h["stood"] for h in found["humanoid"] if h["actor_trace"] is on and h["method"] == method)


@pytest.mark.slow  # (the tiny ablation's runs, then its page again from data/ alone)
def test_a_fresh_clone_rebuilds_the_page_from_data_byte_identically_without_training(tiny, tmp_path):
    import shutil

    work, _ = tiny
    clone = tmp_path / "clone"
    shutil.copytree(work, clone, ignore=shutil.ignore_patterns("results-small", "paper_report-small", "figures-small",
                                                                ".snakemake"))
    targets = ["paper_report-small/ablation.md", "figures-small/ablation.png"]
    proc = snakemake(ROOT, clone, "-j2", *targets, "paper_report-small/ladder.md", "--configfile", str(clone / "tiny.yaml"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert "ablation_train" not in out and "ablation_humanoid_train" not in out and "rule train" not in out
    for t in targets:
        assert (clone / t).read_bytes() == (work / t).read_bytes(), t
    # with the ablation's data in data/, ladder.md says what it found, in the words of its summary
    found = json.loads((clone / "results-small" / "ablation" / "summary.json").read_text())["finding"]
    assert f"\n- {found}\n" in (clone / "paper_report-small" / "ladder.md").read_text()
    assert found.startswith("Beyond the paper, the ablation ([ablation.md](ablation.md)) laid")  # (not a screen)
    assert "Pendulum-v1 (3-D)" in found and "stood up in " in found
