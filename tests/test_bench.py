"""The benchmark command runs and reports what it measured (never a time: only its shape)."""

import json

import pytest

from gsbfn import bench


def test_humanoid_step_cost_compares_the_loop_with_bare_dart_on_the_same_motions():
    res = bench.humanoid_step_cost(True, sizes=(12,), trials=1)
    (row,) = res["rows"]
    assert row["n_per_network"] == 12 and row["n_actor_end_numba"] >= 12  # A-GSBFN: N only grows
    for backend in ("numpy", "numba"):
        assert row[backend] > 0 and row[f"bare_{backend}"] > 0
        assert row[f"ratio_{backend}"] == pytest.approx(row[backend] / row[f"bare_{backend}"], rel=0.01)
    assert "| 12 |" in res["table"]


def test_humanoid_overhead_splits_the_loop_into_parts_that_add_up():
    res = bench.humanoid_overhead(True, sizes=(12,), trials=1)
    (row,) = res["rows"]
    parts = [k for k, _ in bench.OVERHEAD_PARTS]
    assert parts[0] == "physics" and parts[-1] == "loop"
    assert sum(row[k] for k in parts) == pytest.approx(row["timed_total"], abs=0.5)  # rounded to 0.1 each
    assert row["loop"] > 0 and 0 < row["kept"] <= row["n_actor_end"]
    assert all(row[k] > 0 for k in ("physics", "reset", "act", "learn"))  # timed: never free
    assert row["physics"] > row["act"]  # five DART steps cost more than one compiled act at N = 12
    assert row["ratio"] == pytest.approx(row["timed_total"] / row["physics"], rel=0.01)
    assert row["steps"] > 0 and row["n_actor_end"] >= 12
    assert res["table"].count("\n") == 2 and "| 12 |" in res["table"]


def test_only_keeps_the_other_sections(tmp_path, monkeypatch):
    old = {"machine_at_start": {"load_average_1_5_15": [9, 9, 9]}, "sections": {
        "growth": {"title": "kept", "rows": [], "table": "| kept |"},
        "training_run": {"title": "replaced", "rows": [], "table": "| old |"}}}
    (tmp_path / "results.json").write_text(json.dumps(old))
    def training_run(quick):
        return {"title": "new", "rows": [1], "table": "| new |"}

    monkeypatch.setattr(bench, "SECTIONS", (bench.maze_step_cost, bench.growth, training_run))
    assert bench.main(["--out", str(tmp_path), "--only", "training_run"]) == 0
    out = json.loads((tmp_path / "results.json").read_text())
    assert out["sections"]["growth"]["table"] == "| kept |"
    assert out["sections"]["training_run"]["rows"] == [1]
    md = (tmp_path / "results.md").read_text()
    assert md.index("| kept |") < md.index("| new |") and "earlier run" in md
