"""The humanoid's positive control (PPO, SAC and ARS on the same env, and the open-loop CMA-ES search) for
real, at a tiny budget: the files' contents, determinism, resume after kill -9 of each learner, what a
reading makes optimal, the aggregate and report, bad input.

Needs the optional `control` extra (stable-baselines3, torch); skipped without it."""

import importlib.metadata
import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from conftest import gsbfn_cmd, subprocess_env

pytest.importorskip("stable_baselines3", reason="the positive control needs the 'control' extra: "
                    "pip install -e '.[control]'")
pytest.importorskip("torch", reason="the positive control needs the 'control' extra: pip install -e '.[control]'")

from gsbfn.core import config as C  # noqa: E402
from gsbfn.run import spec as RS  # noqa: E402
from gsbfn.core.files import read_trials_csv  # noqa: E402
from gsbfn.pipeline.positive_control import spec as S  # noqa: E402
from gsbfn.pipeline.positive_control import summary as PS  # noqa: E402
from gsbfn.tasks.humanoid.env import trial_stage  # noqa: E402

# The slow tier (pytest -m slow): PPO trainings, killed and resumed, beside each other.
pytestmark = pytest.mark.slow

OUTPUTS = ("episodes.csv", "evaluation.json", "evaluation.npz", "model.zip", "vecnormalize.pkl", "run.json")
COMPARED = ("episodes.csv", "evaluation.json", "evaluation.npz")
# Tiny budgets: 1024 env steps, checkpoints every 256; one env (exact resume) and two (the default's path).
ONE_ENV = {"positive_control": {"env_steps": 1024, "checkpoint_every": 256, "ppo": {"n_envs": 1, "n_steps": 256}}}
TWO_ENVS = {"positive_control": {"env_steps": 1024, "checkpoint_every": 256, "ppo": {"n_envs": 2, "n_steps": 128}}}


def _write(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


# SAC past its warm-up (uniform actions) and ARS over several iterations, checkpoints inside both.
OTHERS = {"positive_control": {"env_steps": {"ppo": 1024, "sac": 1500, "ars": 6000}, "checkpoint_every": 400,
                               "sac": {"learning_starts": 300, "batch_size": 64},
                               "ars": {"n_delta": 2, "n_top": 1}}}


def _train_cmd(cfg_path, out, seed=1, reading="main", learner="ppo"):
    return gsbfn_cmd() + ["positive-control", "train", "--learner", learner, "--reading", reading, "--seed", str(seed),
                          "--out", str(out), "--config", str(cfg_path)]


def _kill_after_checkpoint_and_resume(cmd, out):
    """Run cmd, kill -9 it once out/checkpoint.pkl is there, then run it again to the end."""
    proc = subprocess.Popen(cmd, env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and not (out / "checkpoint.pkl").exists():
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "run.json").exists()
    resumed = subprocess.run(cmd, env=subprocess_env(), capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-3000:]


def _train_all(jobs):
    """Run (cfg_path, out, seed) trainings two at a time (2 cores); each must succeed."""
    procs = []
    for cfg_path, out, seed in jobs:
        procs.append(subprocess.Popen(_train_cmd(cfg_path, out, seed), env=subprocess_env(), stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
        if len(procs) % 2 == 0:
            procs[-2].wait()
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-3000:]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Seed 1 with one env, and again killed after a checkpoint and resumed; seed 2 twice and seed 3
    once with two envs."""
    d = tmp_path_factory.mktemp("pc")
    one, two = _write(d / "one.yaml", ONE_ENV), _write(d / "two.yaml", TWO_ENVS)
    _train_all([(one, d / "a", 1), (two, d / "c", 2), (two, d / "e", 2), (two, d / "f", 3)])
    # kill -9 once the first checkpoint is there, then the same command again
    _kill_after_checkpoint_and_resume(_train_cmd(one, d / "k", 1), d / "k")
    return d


@pytest.fixture(scope="module")
def others(tmp_path_factory):
    """SAC and ARS, seed 1: each uninterrupted, and killed after a checkpoint and resumed."""
    pytest.importorskip("sb3_contrib", reason="ARS needs the 'control' extra: pip install -e '.[control]'")
    d = tmp_path_factory.mktemp("pc_others")
    cfg = _write(d / "others.yaml", OTHERS)
    for learner in ("sac", "ars"):
        proc = subprocess.run(_train_cmd(cfg, d / learner, learner=learner), env=subprocess_env(),
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-3000:]
        _kill_after_checkpoint_and_resume(_train_cmd(cfg, d / f"{learner}-k", learner=learner), d / f"{learner}-k")
    return d


@pytest.mark.parametrize("learner", ["sac", "ars"])
def test_sac_and_ars_runs_resume_to_the_same_files(others, learner):
    run = json.loads((others / learner / "run.json").read_text())
    assert run["algorithm"] == learner and run["spec"][learner] == S.hyper_parameters(C.resolve(OTHERS), learner)
    assert run["spec"]["gamma"] == (1.0 if learner == "ars" else 0.9)
    assert run["env_steps"] >= S.env_steps(C.resolve(OTHERS), learner)
    ev = json.loads((others / learner / "evaluation.json").read_text())
    assert ev == run["evaluation"] and run["episodes"] >= 1
    resumed = json.loads((others / f"{learner}-k" / "run.json").read_text())
    assert resumed["resumed_from_env_step"] is not None and resumed["resume_state_deviation"] == 0.0
    for name in COMPARED:
        assert (others / f"{learner}-k" / name).read_bytes() == (others / learner / name).read_bytes(), name


def test_run_files_hold_the_episodes_and_the_evaluation(runs):
    d = runs / "a"
    for name in OUTPUTS:
        assert (d / name).exists(), name
    run = json.loads((d / "run.json").read_text())
    cfg = C.resolve(ONE_ENV)
    env = cfg["humanoid"]["env"]
    assert run["spec"]["gamma"] == RS.step_discount(cfg["humanoid"]) == 0.9  # the reading's own discount
    assert run["spec"]["humanoid"]["env"] == env and run["spec"]["reading"] == "main" and run["seed"] == 1
    assert run["env_steps"] == 1024 and run["torch_threads"] == 1 and run["resumed_from_env_step"] is None
    assert run["versions"]["torch"] and run["versions"]["stable-baselines3"] and run["wall_time_s"] > 0

    header = (d / "episodes.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == PS.EPISODE_COLUMNS
    ep = read_trials_csv(d / "episodes.csv")
    n = len(ep["episode"])
    assert n == run["episodes"] >= 1 and list(ep["episode"]) == list(range(1, n + 1))
    assert np.all(np.diff(ep["env_steps"]) == ep["steps"][1:]) and ep["env_steps"][0] == ep["steps"][0]  # one env
    assert ep["env_steps"][-1] <= 1024 and np.all((ep["steps"] >= 1) & (ep["steps"] <= 1000))
    for i in range(n):
        fell, success = bool(ep["fell"][i]), bool(ep["success"][i])
        assert (fell or ep["steps"][i] == 1000) and (not fell or not success)  # a fall or the 10 s limit ends it
        assert ep["max_height"][i] >= ep["final_height"][i]
        assert ep["stage"][i] == trial_stage(fell, ep["final_pitch"][i], ep["max_height"][i], success,
                                             env["rise_height"])
        assert ep["return"][i] < 0  # penalty reading: no step earns more than 0, standing still costs a little
    rows = [{k: ep[k][i].item() for k in PS.EPISODE_COLUMNS} for i in range(n)]
    assert run["training"] == PS.training_summary(rows)

    ev = json.loads((d / "evaluation.json").read_text())
    assert ev == run["evaluation"]
    with np.load(d / "evaluation.npz") as z:
        y, reward, action = z["y"], z["reward"], z["action"]
    assert ev["steps"] == len(y) == len(reward) == len(action)
    assert ev["max_height"] == y.max() and ev["final_height"] == y[-1]
    assert math.isclose(ev["return"], math.fsum(reward), rel_tol=1e-9)
    assert np.all(np.abs(action) <= env["u_max"]) and np.any(action != 0)
    assert (ev["fell"] or ev["steps"] == 1000) and ev["stage"] == trial_stage(
        ev["fell"], ev["final_pitch"], ev["max_height"], ev["success"], env["rise_height"])


def test_saved_policy_is_the_evaluated_one(runs):
    """model.zip and vecnormalize.pkl, loaded afresh, act as in evaluation.npz."""
    import pickle

    from stable_baselines3 import PPO

    from gsbfn.pipeline.positive_control.train import Tally, make_env

    d = runs / "a"
    run = json.loads((d / "run.json").read_text())
    model = PPO.load(d / "model.zip", device="cpu")
    norm = pickle.loads((d / "vecnormalize.pkl").read_bytes())
    env, log = make_env(S.ControlSpec.from_record(run["spec"]), Tally())  # (the run.json record, typed again)
    obs, _ = env.reset()
    with np.load(d / "evaluation.npz") as z:
        want = z["action"]
    for k in range(min(50, len(want))):
        a, _ = model.predict(norm.normalize_obs(obs), deterministic=True)
        obs, *_ = env.step(a)
        assert np.array_equal(log.actions[-1], want[k]), k


def test_same_seed_same_files_other_seed_other_files(runs):
    for name in COMPARED:  # (one env: test_killed_run_resumes_to_the_same_files)
        assert (runs / "c" / name).read_bytes() == (runs / "e" / name).read_bytes(), name
    assert (runs / "a" / "episodes.csv").read_bytes() != (runs / "c" / "episodes.csv").read_bytes()
    other = read_trials_csv(runs / "c" / "episodes.csv")
    assert json.loads((runs / "c" / "run.json").read_text())["spec"]["ppo"]["n_envs"] == 2
    assert other["env_steps"][-1] <= 1024 and np.all(np.diff(other["env_steps"]) > 0)


def test_killed_run_resumes_to_the_same_files(runs):
    run = json.loads((runs / "k" / "run.json").read_text())
    assert run["resumed_from_env_step"] in (256, 512, 768, 1024) and run["resume_state_deviation"] == 0.0
    for name in COMPARED:
        assert (runs / "k" / name).read_bytes() == (runs / "a" / name).read_bytes(), name


def test_aggregate_and_report(runs, tmp_path):
    summary, curves = tmp_path / "summary.json", tmp_path / "curves.npz"
    def aggregate(*dirs):
        return subprocess.run(gsbfn_cmd() + ["positive-control", "aggregate", "--runs", *(str(runs / x) for x in dirs),
                                             "--out-summary", str(summary), "--out-curves", str(curves)],
                              env=subprocess_env(), capture_output=True, text=True)

    proc = aggregate("a", "c")  # one env and two: not the same settings
    assert proc.returncode == 2 and "other ppo" in proc.stderr and not summary.exists()
    proc = aggregate("c", "e")
    assert proc.returncode == 2 and "seeds trained twice" in proc.stderr
    proc = aggregate("f", "c")
    assert proc.returncode == 0, proc.stderr
    s = json.loads(summary.read_text())
    r = s["rows"]["ppo/main"]
    runs_json = [json.loads((runs / x / "run.json").read_text()) for x in ("c", "f")]
    assert r["seeds"] == [2, 3] and r["env_steps"] == [1024, 1024] and r["gamma"] == 0.9
    assert r["stands"] == [j["evaluation"]["success"] for j in runs_json]
    assert r["training"] == [j["training"] for j in runs_json]
    with np.load(curves) as z:
        assert np.array_equal(z["ppo/main__seed2__max_height"],
                              read_trials_csv(runs / "c" / "episodes.csv")["max_height"])
        with np.load(runs / "f" / "evaluation.npz") as ev:
            assert np.array_equal(z["ppo/main__seed3__eval_y"], ev["y"])

    # beside a (made-up) GSBFN summary in the aggregate's format, and without one
    gsbfn = tmp_path / "humanoid" / "summary.json"
    gsbfn.parent.mkdir()
    gsbfn.write_text(json.dumps({"task": "humanoid", "methods": {m: {
        "seeds": [1, 2, 3], "trials": 3000, "criterion": "greedy_rollout", "success": [False, True, False],
        "total_steps": [600000, 610000, 620000], "wall_time_s": [300.0, 360.0, 420.0],
        "first_stage_trial": {"1": [3, 4, None], "2": [None, 10, None], "3": [None, 2000, None]}} for m in ("a", "ae")}}))
    md, png = tmp_path / "report" / "positive_control.md", tmp_path / "figs" / "positive_control.png"
    for extra in ([], ["--gsbfn-summary", str(gsbfn), "--gsbfn-map", "rate-gl-s-dmax", "rate-gl-s-dmax", str(gsbfn)]):
        proc = subprocess.run(gsbfn_cmd() + ["positive-control", "report", "--summary", str(summary), "--curves",
                                             str(curves), "--out-md", str(md), "--out-figure", str(png), *extra],
                              env=subprocess_env(), capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    text = md.read_text()
    k = sum(r["stands"])
    assert text.startswith("# Positive control: PPO on the same environment")
    from gsbfn.core.stats import success_interval

    e = success_interval(k, 2)
    assert f"| PPO | `main` | γ = 0.9 | — | 2 | {k}/2 [{e.low:.2f}, {e.high:.2f}] |" in text
    assert "| A-GSBFN (main runs, 3000 trials) | `main` | Eq. (2)'s, humanoid.agent | — | 3 | 1/3 [" in text
    assert "| 2/3, 1/3, 1/3 | 0.61 M | 5–7 min |" in text
    # the map's cell under a control's reading, as a row of its own (the same made-up summary here)
    assert ("| AE-GSBFN (map cell `rate-gl-s-dmax`, a screen, 3000 trials) | `rate-gl-s-dmax` | Eq. (2)'s, "
            "humanoid.agent | — | 3 | 1/3 [") in text and "the humanoid map's cells with the same env" in text
    assert "](../figs/positive_control.png)" in text
    assert f"Runs trained by code revision `{runs_json[0]['code_revision'][:12]}`." in text
    t = r["training"][1]
    assert f"| PPO | `main` | 3 | {'yes' if r['stands'][1] else 'no'}, {r['evaluation'][1]['steps']}," in text
    assert f"| {t['episodes']:,} ({t['episodes_stood']:,}) |" in text
    first = png.read_bytes()
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    section = PS.positive_control_section(summary)
    assert section.startswith("## Positive control") and "was not there" in section
    PS.plot(s, curves, png)
    assert png.read_bytes() == first  # byte-identical when redrawn


def test_bad_reading_and_bad_keys_are_named(runs, tmp_path):
    cfg_path = _write(tmp_path / "c.yaml", ONE_ENV)
    proc = subprocess.run(_train_cmd(cfg_path, tmp_path / "x", reading="nope"), env=subprocess_env(),
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "'nope'" in proc.stderr and "allowed: main" in proc.stderr
    bad = _write(tmp_path / "bad.yaml", {"positive_control": {"ppo": {"n_step": 8}}})
    proc = subprocess.run(_train_cmd(bad, tmp_path / "x"), env=subprocess_env(), capture_output=True, text=True)
    assert proc.returncode == 2 and "positive_control.ppo" in proc.stderr and "'n_step'" in proc.stderr
    assert not (tmp_path / "x" / "run.json").exists()
    cfg = C.resolve({"positive_control": {"readings": [{"name": "main", "set": {}},
                                                       {"name": "fast", "set": {"env": {"u_max": -1.0}}}]}})
    with pytest.raises(C.ConfigError, match=r"(?s)positive_control.readings\[fast\].*humanoid.env.u_max"):
        S.check_readings(cfg)
    cfg = C.resolve({"positive_control": {"readings": [{"name": "main", "set": {}}, {"name": "main", "set": {}}]}})
    with pytest.raises(C.ConfigError, match="names must be unique"):
        S.check_readings(cfg)
    with pytest.raises(C.ConfigError, match="positive_control.gamma"):
        C.resolve({"positive_control": {"gamma": 1.5}})
    with pytest.raises(C.ConfigError, match=r"positive_control.runs.0.seeds"):
        C.resolve({"positive_control": {"runs": [{"learner": "ppo", "reading": "main", "seeds": 0}]}})
    with pytest.raises(C.ConfigError, match=r"positive_control.runs.0.learner"):
        C.resolve({"positive_control": {"runs": [{"learner": "td3", "reading": "main"}]}})
    cfg = C.resolve({"positive_control": {"runs": [{"learner": "sac", "reading": "nope"}]}})
    with pytest.raises(C.ConfigError, match=r"positive_control.runs: reading 'nope' .*allowed: main"):
        S.check_readings(cfg)
    cfg = C.resolve({"positive_control": {"readings": [{"name": "g", "set": {}, "gamma": 0.99}],
                                          "runs": [{"learner": "ars", "reading": "g"}]}})
    with pytest.raises(C.ConfigError, match="ARS has none"):
        S.check_readings(cfg)
    proc = subprocess.run(gsbfn_cmd() + ["positive-control", "aggregate", "--runs", str(tmp_path), "--out-summary",
                                         str(tmp_path / "s.json"), "--out-curves", str(tmp_path / "c.npz")],
                          env=subprocess_env(), capture_output=True, text=True)
    assert proc.returncode == 2 and "no run.json" in proc.stderr


def test_missing_extra_names_the_install_command(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    with pytest.raises(S.ControlExtraMissing, match=r"torch.*pip install -e '\.\[control\]'"):
        S.require_control_extra()


def test_map_cells_match_a_control_reading_only_on_the_same_task():
    cfg = C.resolve({})
    assert S.map_cells(cfg) == {"rate-gl-s-dmax": "rate-gl-s-dmax"}  # main: the main runs; a gamma of its own: not
    cells = [c for c in cfg["humanoid_map"]["cells"] if c["name"] != "rate-gl-s-dmax"]
    moved = C.resolve({"humanoid_map": {"cells": cells + [{"name": "other", "set": {
        "env": {"reward_scale": "rate"}, "agent": {"gamma_per": "second", "lambda_per": "second"},
        "network": {"delta_max": 0.005}}}, {"name": "near", "set": {"env": {"reward_scale": "rate"}}}]}})
    assert S.map_cells(moved) == {"rate-gl-s-dmax": "other"}  # found by what it sets, not by its name


def test_readings_and_discount():
    cfg = C.resolve({"positive_control": {"readings": [
        {"name": "main", "set": {}},
        {"name": "per-second", "set": {"agent": {"gamma_per": "second"}}},
        {"name": "ppo-default-gamma", "set": {}, "gamma": 0.99}]}})
    assert S.discount(cfg, "main")[0] == 0.9
    assert S.discount(cfg, "per-second")[0] == pytest.approx(0.9 ** 0.01)
    assert S.discount(cfg, "ppo-default-gamma") == (0.99, "positive_control.readings[ppo-default-gamma].gamma")
    assert S.discount(cfg, "ppo-default-gamma", "sac")[0] == 0.99 and S.discount(cfg, "per-second", "ars") == (
        1.0, S.UNDISCOUNTED)  # ARS: the undiscounted return, whatever the reading
    assert S.run_spec(cfg, "main", 1, "ars").params == S.hyper_parameters(cfg, "ars")
    spec = S.run_spec(cfg, "per-second", 4)
    assert spec.seed == 4 and spec.humanoid["agent"] == {"gamma": 0.9, "gamma_per": "second"}
    assert spec.gamma == pytest.approx(0.9 ** 0.01) and spec.as_dict()["humanoid"] == {
        "env": cfg["humanoid"]["env"], "agent": {"gamma": 0.9, "gamma_per": "second"}}
    # a reading's runs depend on its own entry only, not on the seed count or the other readings
    rc = S.run_config(cfg, "per-second")
    assert [r["name"] for r in rc["positive_control"]["readings"]] == ["per-second"]
    assert "seeds" not in rc["positive_control"]
    assert S.run_spec(C.resolve(rc), "per-second", 4).as_dict() == spec.as_dict()
    # PPO's discount set as a number for every reading
    cfg2 = C.resolve({"positive_control": {"gamma": 0.99}})
    assert S.discount(cfg2, "main") == (0.99, "positive_control.gamma")


def test_workflow_target_plans_one_job_per_seed_and_stays_out_of_rule_all(root, tmp_path):
    one_row = {"positive_control": {**ONE_ENV["positive_control"], "runs": [{"learner": "ppo", "reading": "main",
                                                                             "seeds": 3}]}}
    cfg_path = _write(tmp_path / "c.yaml", one_row)
    base = ["snakemake", "-s", str(root / "Snakefile"), "-d", str(tmp_path), "-n"]
    conf = ["--configfile", str(cfg_path)]  # (last: it takes every argument after it)
    proc = subprocess.run(base + ["positive_control"] + conf, env=subprocess_env(), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    assert out.count("rule positive_control_train:") == 3
    for seed in (1, 2, 3):
        assert f"results/positive_control/ppo/main/seed{seed}/run.json" in out
    assert "rule positive_control_report:" in out and "rule train:" not in out
    # as in a fresh clone: the report and figure committed, no results/
    for f in ("paper_report/positive_control.md", "figures/positive_control.png"):
        (tmp_path / f).parent.mkdir(exist_ok=True)
        (tmp_path / f).write_text("committed")
    proc = subprocess.run(base + ["positive_control"] + conf, env=subprocess_env(), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and proc.stdout.count("rule positive_control_train:") == 3, proc.stderr[-2000:]
    proc = subprocess.run(base + conf, env=subprocess_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "rule train:" in proc.stdout and "positive_control" not in proc.stdout


def test_snapshot_of_a_finished_run_is_the_run(runs, tmp_path):
    """A snapshot (the interim report of runs under way) of a finished run's last checkpoint gives
    its episodes and evaluation, marked interim, and leaves the run alone."""
    cfg_path = _write(tmp_path / "c.yaml", ONE_ENV)
    before = {n: (runs / "a" / n).read_bytes() for n in OUTPUTS}
    proc = subprocess.run(gsbfn_cmd() + ["positive-control", "snapshot", "--reading", "main", "--seed", "1", "--run",
                                         str(runs / "a"), "--out", str(tmp_path / "s"), "--config", str(cfg_path)],
                          env=subprocess_env(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for name in COMPARED:
        assert (tmp_path / "s" / name).read_bytes() == before[name], name
    run = json.loads((tmp_path / "s" / "run.json").read_text())
    assert run["interim"] is True and run["env_steps"] == 1024
    assert {n: (runs / "a" / n).read_bytes() for n in OUTPUTS} == before
    PS.aggregate([tmp_path / "s"], tmp_path / "summary.json", tmp_path / "curves.npz")
    text = PS.positive_control_section(tmp_path / "summary.json")
    assert "**Interim: the runs are still training.**" in text and "PPO `main` 1,024 of 1,024" in text
    sb3 = importlib.metadata.version("stable-baselines3")
    assert text.count(f"Stable-Baselines3 {sb3} (PPO), torch") == 1 and "sb3-contrib" not in text  # PPO's alone
    proc = subprocess.run(gsbfn_cmd() + ["positive-control", "snapshot", "--reading", "main", "--seed", "2", "--run",
                                         str(runs / "a"), "--out", str(tmp_path / "t"), "--config", str(cfg_path)],
                          env=subprocess_env(), capture_output=True, text=True)
    assert proc.returncode == 2 and "no checkpoint.pkl of this run's specification" in proc.stderr


def test_a_row_whose_objective_ranks_falling_first_is_marked(runs, tmp_path):
    """What a reading makes optimal, simulated: under `main`, ARS's undiscounted objective ranks
    falling at once above the scripted stand-up (the 10-s trial's running penalty); the row says
    so, and the page's bottom line names it, while a row without behaviours shows none."""
    cfg = C.resolve({})
    table = PS.behaviours_table(cfg, "main", "ars")
    b = table["behaviours"]
    assert table["gamma_per_step"] == 1.0 and b["stand"]["success"] and b["fall"]["fell"]
    assert all(v["discounted"] == v["return"] for v in b.values())  # undiscounted
    assert table["best_discounted"] == max(b, key=lambda k: b[k]["return"]) == "fall"
    group = tmp_path / "ars" / "main"
    (group / "seed3").mkdir(parents=True)
    for name in OUTPUTS:  # a PPO run's files stand in for the row's (the page reads only their results)
        (group / "seed3" / name).write_bytes((runs / "f" / name).read_bytes())
    run = json.loads((runs / "f" / "run.json").read_text())
    run["algorithm"] = run["spec"]["algorithm"] = "ars"
    run["spec"]["ars"] = cfg["positive_control"]["ars"]  # the hyper-parameters an ARS run's spec holds
    (group / "seed3" / "run.json").write_text(json.dumps(run))
    PS.write_behaviours(cfg, "main", "ars", group / PS.BEHAVIOURS)
    PS.aggregate([group / "seed3", runs / "c"], tmp_path / "summary.json", tmp_path / "curves.npz")
    text = PS.positive_control_section(tmp_path / "summary.json")
    fall, stand = b["fall"]["return"], b["stand"]["return"]
    assert f"| ARS | `main` | undiscounted | **falling is optimal** (stand {stand:.1f}, sit " in text
    assert f"fall {fall:.1f}) |" in text
    assert "| PPO | `main` | γ = 0.9 | — |" in text
    assert "Rows whose objective ranks sitting or falling above the scripted stand-up" in text and "ARS `main`" in text
    s = json.loads((tmp_path / "summary.json").read_text())
    assert list(PS.ordered_rows(s)) == ["ppo/main", "ars/main"]  # learners in their order
    assert s["verdict"]["learnable"] == ("yes" if any(r["stands"][0] for r in s["rows"].values()) else "undetermined")
    # the main report's headline row: undetermined while no control stands, yes (and where) once one does
    for stands in (False, True):
        for r in s["rows"].values():
            r["stands"] = [stands] * len(r["stands"])
        s["verdict"] = PS.verdict(s)
        (tmp_path / "s2.json").write_text(json.dumps(s))
        row = PS.headline_row(tmp_path / "s2.json")
        assert row.startswith("| humanoid: the humanoid as modelled is learnable (not a claim of the paper")
        assert "controls that stand (a trained policy; the search: its best plan): PPO `main` " in row
        assert f"ARS `main` {int(stands)}/1" in row
        assert ("**yes, under `main`**: a control stands it up (PPO under `main` (1 of 1 seed), ARS under `main` (1 of "
                "1 seed)), so a GSBFN failure under that reading is the method's." in row) == stands
        assert ("**undetermined**" in row) == (not stands)


# The open-loop search at a tiny budget: 4 plans of 2 keyframes per generation, a checkpoint in each.
OPEN_LOOP = {"positive_control": {"env_steps": {"ppo": 1024, "sac": 1500, "ars": 6000, "cma": 6000},
                                  "checkpoint_every": 1000,
                                  "cma": {"keyframes": 2, "horizon_s": 1.0, "popsize": 4, "sigma0": 0.5},
                                  "runs": [{"learner": "cma", "reading": "main"}]}}


@pytest.fixture(scope="module")
def open_loop(tmp_path_factory):
    """The CMA-ES search, seed 1: uninterrupted, and killed after a checkpoint and resumed."""
    pytest.importorskip("cma", reason="the open-loop search needs the 'control' extra: pip install -e '.[control]'")
    d = tmp_path_factory.mktemp("pc_open_loop")
    cfg = _write(d / "open_loop.yaml", OPEN_LOOP)
    proc = subprocess.run(_train_cmd(cfg, d / "cma", learner="cma"), env=subprocess_env(), capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    _kill_after_checkpoint_and_resume(_train_cmd(cfg, d / "cma-k", learner="cma"), d / "cma-k")
    return d


def test_open_loop_search_keeps_its_best_plan_and_resumes_to_the_same_files(open_loop):
    run = json.loads((open_loop / "cma" / "run.json").read_text())
    cfg = C.resolve(OPEN_LOOP)
    assert run["algorithm"] == "cma" and run["spec"]["cma"] == S.hyper_parameters(cfg, "cma")
    assert run["spec"]["gamma"] == 1.0 and run["spec"]["gamma_from"] == S.UNDISCOUNTED
    assert run["env_steps"] >= 6000 and run["generations"] >= 2
    rows = read_trials_csv(open_loop / "cma" / "episodes.csv")
    assert run["episodes"] == len(rows["episode"]) == 4 * run["generations"]  # every plan tried is an episode
    assert int(rows["env_steps"][-1]) == run["env_steps"]
    ev = json.loads((open_loop / "cma" / "evaluation.json").read_text())
    # the best plan's trial, simulated again, is the best trial of the search (the env is deterministic)
    assert ev == run["evaluation"] and ev["return"] == float(np.max(rows["return"]))
    plan = json.loads((open_loop / "cma" / "plan.json").read_text())
    assert plan["times_s"] == [0.5, 1.0] and np.array(plan["offsets_rad"]).shape == (2, 3)
    resumed = json.loads((open_loop / "cma-k" / "run.json").read_text())
    assert resumed["resumed_from_env_step"] is not None and resumed["generations"] == run["generations"]
    for name in COMPARED + ("plan.json",):
        assert (open_loop / "cma-k" / name).read_bytes() == (open_loop / "cma" / name).read_bytes(), name


def test_open_loop_plan_is_the_keyframe_path_held_after_the_horizon():
    from gsbfn.pipeline.positive_control.open_loop import plan_actions

    p = RS.humanoid_params(C.resolve({})["humanoid"])
    hyper = {"keyframes": 2, "horizon_s": 1.0}
    assert not plan_actions(np.zeros(6), p, hyper).any()  # all offsets 0: sitting still
    x = np.array([0.1, -0.2, 0.05, 0.3, -0.4, 0.0])
    u = plan_actions(x, p, hyper)
    assert u.shape == (int(round(p.t_total / p.dt)), 3)
    np.testing.assert_allclose(u[:50].sum(axis=0), x[:3], atol=1e-12)  # the first keyframe at 0.5 s
    np.testing.assert_allclose(u.sum(axis=0), x[3:], atol=1e-12)  # the last at 1 s, then held
    assert not u[100:].any()
    big = plan_actions(np.array([0, 0, 0, 30.0, 0, 0]), p, hyper)  # 0.6 rad per control step: clipped to u_max
    assert np.abs(big).max() == p.u_max and big[:, 0].sum() < 30.0


def test_open_loop_row_says_whether_the_reward_alone_stands_it_up(open_loop, runs, tmp_path):
    """A search that stands makes the task solvable (the learners' failure theirs); one that does
    not, with no learner standing, leans the verdict to the model."""
    group = tmp_path / "cma" / "main"
    group.mkdir(parents=True)
    (group / "seed1").symlink_to(open_loop / "cma")
    PS.aggregate([group / "seed1", runs / "c"], tmp_path / "summary.json", tmp_path / "curves.npz")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert list(PS.ordered_rows(s)) == ["ppo/main", "cma/main"]
    text = PS.positive_control_section(tmp_path / "summary.json")
    assert "| CMA-ES open loop | `main` | undiscounted |" in text and "The open-loop search (CMA-ES open loop" in text
    for cma_stands in (False, True):
        for name, r in s["rows"].items():
            r["stands"] = [cma_stands if name == "cma/main" else False] * len(r["stands"])
        s["verdict"] = PS.verdict(s)
        assert s["verdict"]["learnable"] == "undetermined"  # the search is no learner
        assert s["verdict"]["solvable"] == ("yes" if cma_stands else "no")
        (tmp_path / "s2.json").write_text(json.dumps(s))
        row = PS.headline_row(tmp_path / "s2.json")
        assert ("**solvable, not shown learnable**" in row) == cma_stands
        assert ("**undetermined, leaning to the model**" in row) == (not cma_stands)
        short = " ".join(PS.in_short(s))
        assert ("the task is solvable as modelled" in short) == cma_stands


def test_learnable_under_one_reading_says_what_the_controls_did_under_main(tmp_path):
    """A control that stands under another reading settles that reading, not the GSBFN main runs'."""
    def row(learner, reading, stands):
        return {"learner": learner, "algorithm": learner, "reading": reading, "stands": stands, "behaviours": None,
                "training": [{"max_height": 0.3}] * len(stands)}

    s = {"rows": {"ars/rate": row("ars", "rate", [True, False]), "ppo/main": row("ppo", "main", [False] * 3)}}
    s["verdict"] = PS.verdict(s)
    (tmp_path / "s.json").write_text(json.dumps(s))
    cell = PS.headline_row(tmp_path / "s.json")
    assert "**yes, under `rate`**: a control stands it up (ARS under `rate` (1 of 2 seeds))" in cell
    assert "Under `main`, the GSBFN main runs' reading, no control stands (PPO 0/3)" in cell
    assert "Under `main`" in PS.in_short(s)[0]
    s["rows"]["ppo/main"]["stands"] = [True, False, False]
    s["verdict"] = PS.verdict(s)
    assert "Under `main`" not in PS.in_short(s)[0]  # a control stood there too
