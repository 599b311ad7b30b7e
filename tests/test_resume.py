"""Interruption and resume: a killed run, run again, ends with the files of an uninterrupted one."""

import json
import os
import random
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from conftest import gsbfn_cmd, subprocess_env
from gsbfn.core import config as C
from gsbfn.core.errors import NumericalFault
from gsbfn.run.spec import make_run_spec
from gsbfn.run.train import CHECKPOINT, train

SAME = ("trials.csv", "network.npz", "motions.npz")


def same_files(a, b):
    return all((a / f).read_bytes() == (b / f).read_bytes() for f in SAME)


@pytest.fixture(scope="module")
def cfg():
    return C.resolve({"maze": {"trials": 40, "checkpoint_every": 7, "recording": {"path_every": 10}}})


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cfg):
    out = tmp_path_factory.mktemp("ref")
    train(make_run_spec(cfg, "maze", "ae", 5), out, progress=None)
    return out


def test_extending_a_finished_run_equals_a_longer_run(tmp_path, cfg, reference):
    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 25}})
    train(make_run_spec(short, "maze", "ae", 5), tmp_path, progress=None)
    assert (tmp_path / CHECKPOINT).exists()
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    assert run["resumed_from_trial"] == 25
    assert same_files(tmp_path, reference)


def test_a_resumed_run_reports_the_time_of_all_its_sittings(tmp_path, cfg):
    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 25}})
    import pickle

    first = train(make_run_spec(short, "maze", "ae", 5), tmp_path, progress=None)
    assert first["wall_time_s"] == first["wall_time_this_sitting_s"]
    carried = pickle.loads((tmp_path / CHECKPOINT).read_bytes())["history"].wall_s
    assert 0 < carried <= first["wall_time_s"]  # the trials' time, without the outputs written after
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    # The first sitting's time up to its last checkpoint (trial 25) is carried over.
    assert run["wall_time_s"] == pytest.approx(run["wall_time_this_sitting_s"] + carried, abs=2e-3)
    steps = run["summary"]["total_steps"]
    # (both rounded: wall_time_s to 1 ms, us_per_step to 1e-3 µs)
    assert run["us_per_step"] == pytest.approx(1e6 * run["wall_time_s"] / steps, abs=1e6 * 5e-4 / steps + 1e-3)


def test_a_checkpoint_without_the_sittings_time_leaves_it_unknown(tmp_path, cfg):
    import pickle

    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 25}})
    train(make_run_spec(short, "maze", "ae", 5), tmp_path, progress=None)
    state = pickle.loads((tmp_path / CHECKPOINT).read_bytes())
    del state["history"].__dict__["wall_s"]  # as a checkpoint written before wall_s existed
    (tmp_path / CHECKPOINT).write_bytes(pickle.dumps(state))
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    assert run["resumed_from_trial"] == 25
    assert run["wall_time_s"] is None and run["us_per_step"] is None and run["wall_time_this_sitting_s"] > 0


def test_a_checkpoint_from_before_the_package_s_floors_resumes(tmp_path, cfg, reference, monkeypatch):
    """A checkpoint pickled when History lived in gsbfn.train (before run/) resumes, and the run
    gives the files of an uninterrupted one."""
    import pickle
    import sys
    import types

    from gsbfn.run import train as T

    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 25}})
    train(make_run_spec(short, "maze", "ae", 5), tmp_path, progress=None)
    state = pickle.loads((tmp_path / CHECKPOINT).read_bytes())
    old = types.ModuleType("gsbfn.train")  # the old module, only while the pickle is written
    monkeypatch.setitem(sys.modules, "gsbfn.train", old)
    monkeypatch.setattr(T.History, "__module__", "gsbfn.train")
    old.History = T.History
    blob = pickle.dumps(state)
    monkeypatch.undo()
    assert b"gsbfn.train" in blob and b"gsbfn.run.train" not in blob and "gsbfn.train" not in sys.modules
    (tmp_path / CHECKPOINT).write_bytes(blob)
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    assert run["resumed_from_trial"] == 25
    assert same_files(tmp_path, reference)


def test_a_checkpoint_of_another_configuration_is_not_resumed(tmp_path, cfg, reference):
    other = C.resolve({**cfg, "maze": {**cfg["maze"], "network": {"kappa": 0.5}}})
    train(make_run_spec(other, "maze", "ae", 5, trials=14), tmp_path, progress=None)
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    assert run["resumed_from_trial"] is None
    assert same_files(tmp_path, reference)


def test_kill_9_at_random_moments_then_resume(tmp_path):
    """The real thing: SIGKILL the CLI at a random moment, run the same command again."""
    cfg_file = tmp_path / "cfg.yaml"
    # The numpy reference backend: slow enough (seconds) for a kill to land mid-run; the
    # checkpoint mechanism is the same for every backend.
    cfg_file.write_text(yaml.safe_dump({"maze": {"trials": 120, "checkpoint_every": 5, "backend": "numpy"}}))
    base = gsbfn_cmd() + ["train", "--task", "maze", "--method", "ae", "--seed", "9", "--config", str(cfg_file),
                          "--quiet"]
    ref = tmp_path / "ref"
    subprocess.run(base + ["--out", str(ref)], check=True, env=subprocess_env(), timeout=300)
    rnd = random.Random(1234)
    resumed = 0
    for attempt in range(3):
        out = tmp_path / f"killed{attempt}"
        proc = subprocess.Popen(base + ["--out", str(out)], env=subprocess_env())
        # Wait for a first checkpoint, then kill at a random moment of the rest of the run.
        deadline = time.time() + 120
        while not (out / CHECKPOINT).exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        time.sleep(rnd.uniform(0.0, 1.5))
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            if proc.wait() == -signal.SIGKILL:  # else it finished just before the signal
                assert not (out / "run.json").exists()  # nothing passes as finished
                resumed += 1
        again = subprocess.run(base + ["--out", str(out)], env=subprocess_env(), timeout=300,
                               capture_output=True, text=True)
        assert again.returncode == 0, again.stderr
        assert same_files(out, ref), attempt
        assert not list(out.glob("*.tmp"))
    assert resumed >= 2  # the kills did land mid-run


def test_numerical_fault_names_trial_step_and_network(tmp_path):
    # A huge critic learning rate drives the values to infinity.
    bad = C.resolve({"maze": {"trials": 50, "agent": {"alpha": 1e6}}})
    with pytest.raises(NumericalFault, match=r"trial \d+(, step \d+)?: the critic"):
        train(make_run_spec(bad, "maze", "a", 1), tmp_path, progress=None)
    assert not any((tmp_path / f).exists() for f in ("run.json", "trials.csv", "network.npz"))


def test_unit_cap_stops_the_run(tmp_path):
    bad = C.resolve({"maze": {"trials": 5, "network": {"max_units": 10}}})
    with pytest.raises(NumericalFault, match=r"trial 1, step \d+: (actor|critic): more than max_units=10"):
        train(make_run_spec(bad, "maze", "a", 1), tmp_path, progress=None)
    assert not (tmp_path / "run.json").exists()


def test_cli_reports_a_fault_without_traceback(tmp_path):
    cfg_file = tmp_path / "cfg.yaml"
    cfg_file.write_text(yaml.safe_dump({"maze": {"trials": 5, "network": {"max_units": 10}}}))
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "maze", "--method", "a", "--seed", "1", "--out",
                                         str(tmp_path / "o"), "--config", str(cfg_file)],
                          capture_output=True, text=True, env=subprocess_env())
    assert proc.returncode == 3 and "max_units=10" in proc.stderr and "Traceback" not in proc.stderr


def test_humanoid_same_seed_same_bytes_and_resume(tmp_path):
    cfg = C.resolve({"humanoid": {"trials": 4, "checkpoint_every": 2, "env": {"t_total": 0.6}}})
    train(make_run_spec(cfg, "humanoid", "ae", 3), tmp_path / "a", progress=None, record=False)
    train(make_run_spec(cfg, "humanoid", "ae", 3), tmp_path / "b", progress=None, record=False)
    train(make_run_spec(cfg, "humanoid", "ae", 4), tmp_path / "c", progress=None, record=False)
    assert same_files(tmp_path / "a", tmp_path / "b")
    assert (tmp_path / "a" / "trials.csv").read_bytes() != (tmp_path / "c" / "trials.csv").read_bytes()
    train(make_run_spec(cfg, "humanoid", "ae", 3, trials=2), tmp_path / "d", progress=None, record=False)
    run = train(make_run_spec(cfg, "humanoid", "ae", 3), tmp_path / "d", progress=None, record=False)
    assert run["resumed_from_trial"] == 2
    assert same_files(tmp_path / "a", tmp_path / "d")


def test_a_diverging_simulation_is_a_fault():
    from gsbfn.run.spec import run_spec
    from gsbfn.run.trial import make_task

    tk = make_task(run_spec(C.resolve({}), "humanoid", "a", 1))
    obs, _ = tk.env.reset()
    pose = tk.env.pose()
    tk.check(obs, pose, 1, 0)  # the real state passes
    with pytest.raises(NumericalFault, match="trial 7, step 3: the humanoid returned a non-finite state"):
        tk.check(np.full(8, np.nan), pose, 7, 3)
    thrown = pose.copy()
    thrown[11] = 40.0  # the trunk 40 m up
    with pytest.raises(NumericalFault, match="trial 7, step 3: the simulation diverged"):
        tk.check(obs, thrown, 7, 3)


def test_a_finished_300_trial_humanoid_style_run_extends_under_other_recording_settings(tmp_path, cfg):
    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 20, "recording": {"path_every": 5}}})
    train(make_run_spec(short, "maze", "a", 2), tmp_path, progress=None, record=False)
    longer = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 30, "recording": {"path_every": 50}}})
    run = train(make_run_spec(longer, "maze", "a", 2), tmp_path, progress=None, record=False)
    assert run["resumed_from_trial"] == 20
    kept = np.load(tmp_path / "motions.npz")["trials"].tolist()
    assert {5, 10, 15, 20, 30} <= set(kept)  # the earlier trials kept by the earlier settings


def test_the_resume_key_is_the_spec_s_learning_values_calibration_included():
    import dataclasses

    from gsbfn.run.spec import GYM
    from gsbfn.run.train import _learning_part, resume_key

    spec = make_run_spec(C.resolve({"ladder": {"learner": {"calibration": {"episodes": 2}}}}), GYM, "ae", 1,
                         env_id="Pendulum-v1", env_steps=30)
    key = json.loads(resume_key(spec))["spec"]
    assert key["calibration"]["spread"] == list(spec.calibration.spread)  # what the env showed, not its settings
    assert key["network"]["shape"] == list(spec.network.shape) and key["env"] == {"env_id": "Pendulum-v1"}
    assert "configuration" not in key  # (its other sections do not change this run)
    other_env = dataclasses.replace(spec.calibration, spread=tuple(2 * v for v in spec.calibration.spread))
    moved = dataclasses.replace(spec, calibration=other_env)
    assert _learning_part(resume_key(moved)) != _learning_part(resume_key(spec))
    budget = dataclasses.replace(spec, env_steps=90, checkpoint_every=5, eval_seed=3, configuration="{}")
    assert _learning_part(resume_key(budget)) == _learning_part(resume_key(spec))


def test_a_checkpoint_keyed_on_the_raw_section_starts_over(tmp_path, cfg, reference):
    """A checkpoint of the key's first format (the raw section) is not resumed: the run starts
    over and gives the files of an uninterrupted one."""
    import pickle

    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 25}})
    train(make_run_spec(short, "maze", "ae", 5), tmp_path, progress=None)
    state = pickle.loads((tmp_path / CHECKPOINT).read_bytes())
    section = {k: v for k, v in cfg["maze"].items() if k not in ("trials", "progress_every")}
    state["key"] = C.canonical({"task": "maze", "method": "ae", "seed": 5, "cfg": section})
    (tmp_path / CHECKPOINT).write_bytes(pickle.dumps(state))
    run = train(make_run_spec(cfg, "maze", "ae", 5), tmp_path, progress=None)
    assert run["resumed_from_trial"] is None
    assert same_files(tmp_path, reference)
