"""The benchmark command runs and reports what it measured (never a time: only its shape)."""

import json

import pytest

import bench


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


def test_startup_reports_wall_times_and_the_heavy_imports(monkeypatch):
    monkeypatch.setattr(bench, "STARTUP_COMMANDS", bench.STARTUP_COMMANDS[:1] + bench.STARTUP_COMMANDS[2:])
    res = bench.startup(True, repeats=1)
    help_row, maze_row = res["rows"]
    assert help_row["argv"] == "gsbfn train --help" and "--no-record" in maze_row["argv"]
    for row in res["rows"]:
        assert 0 < row["min_s"] <= row["median_s"] and row["repeats"] == 1 and row["modules"] > 100
        assert set(row["heavy_imported"]) <= set(bench.HEAVY_MODULES)
        assert all(s >= 0 for s in row["heavy_imported"].values())
    assert "dartpy" not in maze_row["heavy_imported"] and "numba" in maze_row["heavy_imported"]
    assert res["table"].count("\n") == 3 and "`gsbfn train --help`" in res["table"]


def test_imported_modules_reads_an_importtime_log():
    log = ("import time: self [us] | cumulative | imported package\n"
           "import time:       120 |        120 |   numpy._core\n"
           "import time:      5000 |     250000 | numpy\n")
    assert bench.imported_modules(log) == {"numpy._core": 0.00012, "numpy": 0.25}


def test_workflow_start_reports_the_cpu_of_a_dry_run():
    small = bench.WORKFLOW_STARTS[1:]
    res = bench.workflow_start(True, starts=small)
    (row,) = res["rows"]
    assert row["repeats"] == 1 and row["args"] == "snakemake -n -j1 --configfile configs/small.yaml"
    assert 0 < row["min_cpu_s"] <= row["cpu_s"] and row["wall_s"] > 0
    assert res["table"].count("\n") == 2 and "`snakemake -n -j1 --configfile configs/small.yaml`" in res["table"]
