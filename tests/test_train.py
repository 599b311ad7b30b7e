"""A whole run: the CLI's files, determinism, and the Rerun recording read back."""

import json
import subprocess
from collections import Counter

import numpy as np
import pytest
import yaml

from conftest import gsbfn_cmd, subprocess_env
from gsbfn.core import config as C
from gsbfn.core.files import read_trials_csv
from gsbfn.run.spec import make_run_spec
from gsbfn.run.train import train
from gsbfn.run.trial import trial_columns

TRIALS = 12


@pytest.fixture(scope="module")
def cfg():
    return C.resolve({"maze": {"trials": TRIALS, "recording": {"path_every": 5}}})


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    cfg_file = out.parent / "cfg.yaml"
    cfg_file.write_text(yaml.safe_dump({"maze": {"trials": 50, "recording": {"path_every": 5}}}))
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "maze", "--method", "ae", "--seed", "4",
                                         "--out", str(out), "--config", str(cfg_file), "--trials", str(TRIALS)],
                          capture_output=True, text=True, env=subprocess_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_cli_writes_all_four_files(cli_run):
    out, proc = cli_run
    for name in ("trials.csv", "network.npz", "motions.npz", "recording.rrd", "run.json"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob("*.tmp"))
    t = read_trials_csv(out / "trials.csv")
    assert tuple(t) == trial_columns("maze")
    assert list(t["trial"]) == list(range(1, TRIALS + 1))  # --trials overrides the file's 50
    assert ((t["steps"] >= 1) & (t["steps"] <= 600)).all()
    assert set(np.unique(t["success"])) <= {0, 1}
    # Unit counts follow from the per-trial allocation and elimination counts.
    assert (np.cumsum(t["alloc_actor"] - t["elim_actor"]) == t["n_actor"]).all()
    assert (np.cumsum(t["alloc_critic"] - t["elim_critic"]) == t["n_critic"]).all()
    run = json.loads((out / "run.json").read_text())
    assert run["seed"] == 4 and run["method"] == "ae" and run["trials"] == TRIALS
    assert run["config"]["maze"]["network"]["kappa"] == 0.9  # the resolved config, defaults filled
    assert run["versions"]["numpy"] and run["wall_time_s"] > 0
    net = np.load(out / "network.npz")
    assert net["actor_centres"].shape == (t["n_actor"][-1], 2)
    assert net["actor_weights"].shape == (t["n_actor"][-1], 2)
    assert net["critic_weights"].shape == (t["n_critic"][-1], 1)
    assert "trial 12/12" in proc.stderr  # progress is visible


def test_same_seed_same_bytes_and_other_seed_differs(tmp_path, cfg):
    a = train(make_run_spec(cfg, "maze", "ae", 7), tmp_path / "a", progress=None, record=False)
    b = train(make_run_spec(cfg, "maze", "ae", 7), tmp_path / "b", progress=None, record=False)
    c = train(make_run_spec(cfg, "maze", "ae", 8), tmp_path / "c", progress=None, record=False)
    for name in ("trials.csv", "network.npz"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
        assert (tmp_path / "a" / name).read_bytes() != (tmp_path / "c" / name).read_bytes(), name
    assert a["summary"] == b["summary"]


def test_run_json_records_the_whole_resolved_configuration(tmp_path, cfg):
    """run.json's `config` is the configuration the spec was made from, whole (data/ packs its
    task's section and the sha256 of the whole: the same as when train took the dictionary)."""
    run = train(make_run_spec(cfg, "maze", "a", 3, trials=2), tmp_path, progress=None, record=False)
    written = json.loads((tmp_path / "run.json").read_text())["config"]
    assert written == cfg == run["config"] and C.canonical(written) == C.canonical(cfg)


def test_below_the_spec_no_function_takes_the_configuration():
    """One typed path: train, the trial loop and the recording take a run spec, never the
    configuration dictionary (the spec is made from it in run/spec.py, by make_run_spec)."""
    import ast
    import inspect

    from gsbfn.run import recording, train as T, trial
    from gsbfn.run.spec import RunSpec

    for module in (T, trial, recording):
        tree = ast.parse(inspect.getsource(module))
        names = {a.arg for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.Lambda)) for a in f.args.args}
        assert not names & {"cfg", "config", "task_cfg", "learner_cfg"}, module.__name__
    assert inspect.signature(T.train).parameters["spec"].annotation in (RunSpec, "RunSpec")


def test_a_gsbfn_never_eliminates_and_ae_does(tmp_path, cfg):
    train(make_run_spec(cfg, "maze", "a", 3), tmp_path / "a", progress=None, record=False)
    t = read_trials_csv(tmp_path / "a" / "trials.csv")
    assert t["elim_actor"].sum() == 0 and t["elim_critic"].sum() == 0
    assert t["n_actor"][-1] > 50  # the arena is explored and covered


def test_recording_holds_the_expected_entities(cli_run):
    from rerun.chunk import RrdReader

    out, _ = cli_run
    found = Counter()
    timelines = set()
    static = set()
    for chunk in RrdReader(str(out / "recording.rrd")).stream():
        found[chunk.entity_path] += chunk.to_record_batch().num_rows
        timelines.update(chunk.timeline_names)
        if chunk.is_static:
            static.add(chunk.entity_path)
    assert {"/maze/walls", "/maze/start", "/maze/goal"} <= static
    for entity in ("/maze/actor/units", "/maze/critic/units", "/events", "/maze/path", "/maze/greedy_path",
                   "/counts/actor", "/counts/critic", "/trial/return", "/trial/steps"):
        assert found[entity] > 0, entity
    assert {"trial", "step"} <= timelines and "log_time" not in timelines
    assert found["/counts/actor"] == TRIALS
    # Paths: trial 1, every 5th, the last, the first success -- as listed in motions.npz.
    kept = np.load(out / "motions.npz")["trials"]
    assert {1, 5, 10, 12} <= set(kept.tolist())
    assert found["/maze/path"] == len(kept)
    # The live units: once per trial in which the network changed (not at every event's step).
    import csv

    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    for net in ("actor", "critic"):
        changed = sum(1 for r in rows if int(r[f"alloc_{net}"]) + int(r[f"elim_{net}"]) > 0)
        assert changed > 0 and found[f"/maze/{net}/units"] == changed, net


def test_recording_is_reproducible(tmp_path, cfg):
    """Row ids in an .rrd embed the time of logging, so the bytes differ; the data must not."""
    import shutil

    train(make_run_spec(cfg, "maze", "a", 2), tmp_path / "a", progress=None)
    train(make_run_spec(cfg, "maze", "a", 2), tmp_path / "b", progress=None)
    train(make_run_spec(cfg, "maze", "a", 3), tmp_path / "c", progress=None)
    rerun = shutil.which("rerun", path=subprocess_env()["PATH"])
    same = subprocess.run([rerun, "rrd", "compare", str(tmp_path / "a" / "recording.rrd"),
                           str(tmp_path / "b" / "recording.rrd")], capture_output=True, text=True)
    assert same.returncode == 0, same.stderr
    other = subprocess.run([rerun, "rrd", "compare", str(tmp_path / "a" / "recording.rrd"),
                            str(tmp_path / "c" / "recording.rrd")], capture_output=True, text=True)
    assert other.returncode != 0


@pytest.fixture(scope="module")
def humanoid_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hum") / "run"
    cfg_file = out.parent / "cfg.yaml"
    cfg_file.write_text(yaml.safe_dump({"humanoid": {"env": {"t_total": 1.0}, "recording": {"path_every": 2}}}))
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "humanoid", "--method", "ae", "--seed", "2",
                                         "--out", str(out), "--config", str(cfg_file), "--trials", "3"],
                          capture_output=True, text=True, env=subprocess_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out


def test_humanoid_cli_run_writes_its_columns_and_motions(humanoid_run):
    t = read_trials_csv(humanoid_run / "trials.csv")
    assert tuple(t) == trial_columns("humanoid")
    assert ((t["steps"] >= 1) & (t["steps"] <= 100)).all()  # t_total = 1 s at dt = 0.01 s
    assert ((t["max_height"] >= t["final_height"] - 1e-12)).all()
    assert set(t["stage"].tolist()) <= {0, 1, 2, 3}
    mot = np.load(humanoid_run / "motions.npz")
    assert mot["trials"].tolist()[:2] == [1, 2]
    first = mot["trial1"]
    assert first.shape[1] == 12 + 20  # trunk pose rows + 20 joint angles
    stride = int(mot["frame_stride"])
    assert len(first) == (t["steps"][0] + 1 + stride - 1) // stride
    net = np.load(humanoid_run / "network.npz")
    assert net["actor_centres"].shape[1] == 8 and net["actor_weights"].shape[1] == 3


def test_humanoid_recording_has_the_robot(humanoid_run):
    from rerun.chunk import RrdReader

    found = Counter()
    for chunk in RrdReader(str(humanoid_run / "recording.rrd")).stream():
        found[chunk.entity_path] += chunk.to_record_batch().num_rows
    for entity in ("/world/robot/trunk", "/world/robot/l_shank", "/world/scene/chair", "/units/actor",
                   "/units/critic", "/motion/height/trial", "/motion/reward/trial", "/motion/height/greedy", "/counts/actor", "/events"):
        assert found[entity] > 0, (entity, sorted(found))


def test_on_a_terminal_gsbfn_train_draws_a_bar_and_in_a_log_prints_lines(tmp_path, cli_run):
    """On a terminal (a pseudo-terminal here) the progress is one bar redrawn in place, with the
    progress line's figures beside it; the run's files are those of a run without it."""
    import os
    import pty

    _, logged = cli_run
    assert "trial 12/12" in logged.stderr and "\r" not in logged.stderr  # a log: plain lines
    primary, secondary = pty.openpty()
    proc = subprocess.Popen(gsbfn_cmd() + ["train", "--task", "maze", "--method", "ae", "--seed", "4",
                                           "--out", str(tmp_path / "tty"), "--config", str(cli_run[0].parent / "cfg.yaml"),
                                           "--trials", str(TRIALS), "--no-record"],
                            stderr=secondary, stdout=subprocess.DEVNULL, env=subprocess_env())
    os.close(secondary)
    seen = b""
    while True:
        try:
            chunk = os.read(primary, 4096)
        except OSError:  # (EIO: the child closed its end)
            break
        if not chunk:
            break
        seen += chunk
    os.close(primary)
    assert proc.wait(timeout=300) == 0
    text = seen.decode()
    assert f"\r[maze/ae/seed4] [{'#' * 30}] {TRIALS}/{TRIALS} trials, return (last " in text
    assert "units actor" in text and f"trial {TRIALS}/{TRIALS}," not in text  # the bar, not the lines
    assert (tmp_path / "tty" / "trials.csv").read_bytes() == (cli_run[0] / "trials.csv").read_bytes()


def test_the_text_bar_of_a_resumed_run_starts_where_it_left_off():
    import io

    from gsbfn.run.progress import TextBar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    out = Terminal()
    bar = TextBar(40, "trial", out, initial=30, desc="[maze/a/seed1]")
    bar.update(2)
    bar.set_postfix_str("units actor 7 critic 9")
    bar.close()
    last = out.getvalue().split("\r")[-1]
    assert last == f"[maze/a/seed1] [{'#' * 24}{'.' * 6}] 32/40 trials, units actor 7 critic 9\033[K\n"
    log = io.StringIO()
    bar = TextBar(40, "trial", log, initial=30)
    for _ in range(10):
        bar.update(1)
    assert log.getvalue().splitlines() == ["31/40 trials (77 %)", "32/40 trials (80 %)", "36/40 trials (90 %)",
                                           "40/40 trials (100 %)"]
