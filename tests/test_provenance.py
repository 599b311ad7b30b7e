"""run.json and the aggregates say what made a run: versions, Python, CPU and SIMD levels."""

import json
import platform

import pytest

from gsbfn.core import config as C
from gsbfn.core import provenance as P
from gsbfn.pipeline.aggregate import aggregate
from gsbfn.run.spec import make_run_spec
from gsbfn.run.train import train


def test_cpu_model_reads_the_model_name(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13\nflags\t: fpu avx2\n")
    assert P.cpu_model(str(info)) == "AMD EPYC 7B13"
    assert P.cpu_model(str(tmp_path / "absent")) == (platform.processor() or platform.machine())


def test_the_simd_levels_are_this_process_s():
    simd = P.numpy_simd()
    assert set(simd["active"]) <= set(simd["built"]) and simd["baseline"]
    target = P.numba_target()
    assert target["cpu_name"] and set(target) == {"cpu_name", "cpu_features", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES"}
    assert P.openblas_core()["core"] is None or P.openblas_core()["core"].isalnum()


def test_run_json_and_the_summary_carry_versions_and_machine(tmp_path):
    cfg = C.resolve({})
    runs = [tmp_path / f"s{seed}" for seed in (1, 2)]
    for seed, out in zip((1, 2), runs):
        train(make_run_spec(cfg, "maze", "a", seed, trials=2), out, progress=None, record=False)
    run = json.loads((runs[0] / "run.json").read_text())
    assert run["versions"]["python"] == platform.python_version()
    for name in ("numpy", "numba", "llvmlite", "dartpy", "gymnasium"):
        assert run["versions"][name], name
    assert run["machine"]["cpu"] == P.cpu_model() and run["machine"]["numpy_simd"] == P.numpy_simd()
    summary = aggregate("maze", runs, tmp_path / "summary.json", tmp_path / "curves.npz")
    (env,) = summary["environments"]  # two runs on one machine: one environment
    assert env == P.environment(run)
    line = P.describe(env)
    assert f"numba {run['versions']['numba']}" in line and run["machine"]["cpu"] in line
    assert "numba's target " + run["machine"]["numba_target"]["cpu_name"] in line


@pytest.mark.parametrize("env", [{}, {"versions": None, "machine": None}])
def test_describe_says_when_a_run_recorded_nothing(env):
    assert P.describe(env).startswith("not recorded")


def test_the_revision_is_marked_uncommitted_by_a_change_of_the_code_not_of_the_pipeline_s_outputs(tmp_path):
    # A training run beside a rebuild (which rewrites figures/, paper_report/ and packs into data/)
    # is made by the committed code; an edit of anything else is not.
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    git("init", "-q")
    for f in ("src/m.py", "config.yaml", *(f"{d}/x" for d in P.OUTPUT_DIRS)):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("0")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    rev = P.git_revision(tmp_path / "src")
    assert len(rev) == 40 and not rev.endswith("+uncommitted")
    for d in P.OUTPUT_DIRS:
        (tmp_path / d / "x").write_text("1")
    (tmp_path / "data" / "new").write_text("untracked")
    assert P.git_revision(tmp_path / "src") == rev
    (tmp_path / "config.yaml").write_text("1")
    assert P.git_revision(tmp_path / "src") == rev + "+uncommitted"
    assert P.git_revision(tmp_path / "figures") == rev + "+uncommitted"
