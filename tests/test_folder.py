"""The run folder every trainer keeps (run/folder.py) and the control runs' typed spec
(pipeline/positive_control/spec.py's ControlSpec): what GSBFN's runs, the positive control's and
the ladder's PPO, SAC and ARS, and the open-loop search share instead of a copy each."""

import dataclasses
import json
import pickle
from pathlib import Path

import pytest

from gsbfn.core import config as C
from gsbfn.core.files import rows_csv_bytes
from gsbfn.pipeline.positive_control import spec as S
from gsbfn.run.folder import CHECKPOINT, RunFolder, Sittings, provenance

SRC = Path(__file__).resolve().parents[1] / "src" / "gsbfn"
TRAINERS = ("run/train.py", "pipeline/positive_control/train.py", "pipeline/positive_control/open_loop.py")


def test_a_folder_clears_the_old_outputs_and_keeps_the_checkpoint(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    for name in ("run.json", "episodes.csv", "notes.txt", CHECKPOINT):
        (out / name).write_bytes(b"old")
    RunFolder(out, ("run.json", "episodes.csv"))
    assert sorted(p.name for p in out.iterdir()) == sorted([CHECKPOINT, "notes.txt"])
    assert RunFolder(tmp_path / "new" / "deeper", ("run.json",)).path.is_dir()


def test_a_checkpoint_resumes_only_the_run_it_is_keyed_for(tmp_path):
    folder = RunFolder(tmp_path, ())
    assert folder.checkpoint(lambda s: True) is None  # none yet
    folder.save_checkpoint({"key": "a", "n": 3})
    assert folder.checkpoint(lambda s: s["key"] == "a") == {"key": "a", "n": 3}
    assert folder.checkpoint(lambda s: s["key"] == "b") is None
    assert folder.checkpoint(lambda s: s["missing"] == 1) is None  # a checkpoint of another format
    (tmp_path / CHECKPOINT).write_bytes(pickle.dumps([1, 2]))
    assert folder.checkpoint(lambda s: True) is None


def test_the_clock_sums_the_sittings():
    t = Sittings(earlier_s=100.0).timing(steps=1000, learn_s=50.0)
    assert t["learn_time_s"] == 50.0 and t["us_per_step"] == 50000.0
    assert 100.0 <= t["wall_time_s"] < 200.0 and 0.0 <= t["wall_time_this_sitting_s"] < 100.0
    first = Sittings().timing(steps=10)
    assert first["wall_time_s"] == first["wall_time_this_sitting_s"]  # one reading of the clock
    unknown = Sittings(earlier_s=None).timing(steps=10)  # a checkpoint from before the time was kept
    assert unknown["wall_time_s"] is None and unknown["us_per_step"] is None and "learn_time_s" not in unknown
    assert list(Sittings().timing(10)) == ["wall_time_s", "us_per_step", "wall_time_this_sitting_s"]


def test_provenance_adds_versions_and_names_the_machine():
    p = provenance({"cma": "9.9"}, lambda: "a CPU, 2 cores")
    assert p["versions"]["cma"] == "9.9" and p["versions"]["numpy"] and p["machine"] == "a CPU, 2 cores"
    assert set(p) == {"versions", "code_revision", "machine"}


def test_rows_are_written_exactly():
    data = rows_csv_bytes([{"a": 1, "b": 0.1 + 0.2}], ("a", "b"))
    assert data == b"a,b\n1,0.30000000000000004\n"


def test_a_control_spec_is_typed_read_only_and_keyed_by_its_record():
    cfg = C.resolve({})
    spec = S.run_spec(cfg, "main", 3, "sac")
    assert (spec.algorithm, spec.seed, spec.reading, spec.is_ladder) == ("sac", 3, "main", False)
    assert spec.env_steps == cfg["positive_control"]["env_steps"]["sac"] and spec.gamma == 0.9
    assert spec.label == "positive_control/sac/main"
    record = spec.as_dict()
    assert record["sac"] == S.hyper_parameters(cfg, "sac") and spec.params["net_arch"] == (64, 64)
    assert spec.key == S.learning_key(record) and json.loads(spec.key)["seed"] == 3
    assert S.ControlSpec.from_record(record).as_dict() == record
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.seed = 4
    with pytest.raises(TypeError):
        spec.params["batch_size"] = 1
    record["sac"]["batch_size"] = 1  # the record handed out is a copy
    assert spec.params["batch_size"] == cfg["positive_control"]["sac"]["batch_size"]
    rung = S.ladder_spec(cfg, "Pendulum-v1", 2)
    assert rung.is_ladder and rung.env_id == "Pendulum-v1" and rung.reading is None
    assert rung.label == "ladder/Pendulum-v1/ppo" and rung.evaluation["episodes"] == 10


def test_every_trainer_keeps_its_folder_through_the_shared_code():
    for rel in TRAINERS:
        text = (SRC / rel).read_text()
        assert "RunFolder(" in text, rel
        for copy in ("CHECKPOINT = ", ".unlink(missing_ok", "perf_counter", "csv.DictWriter", "git_revision()"):
            assert copy not in text, (rel, copy)
