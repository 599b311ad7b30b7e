"""The compiled paths give the same bytes whatever SIMD level numpy and numba use.

One machine plays another: numpy's dispatch is cut down with NPY_DISABLE_CPU_FEATURES, numba
compiles for another CPU with NUMBA_CPU_NAME / NUMBA_CPU_FEATURES, and numpy's OpenBLAS takes
other kernels with OPENBLAS_CORETYPE (on an AVX-512 machine: an AVX2-only one; on an AVX2 machine:
one with SSE4.2 only). Each run trains through the CLI in a fresh process, since numpy and OpenBLAS
read those variables when they load. Only the compiled backends are compared: the numpy
reference's last bits follow the CPU (the README's Determinism section). glibc's libm is left as
it is: it picks FMA versions of exp and tanh, which the compiled path calls, by the CPU, and
without FMA the bytes differ (measured with GLIBC_TUNABLES; Intel's and AMD's AVX2 CPUs have FMA).
"""

import json
import platform
import subprocess

import pytest
from numpy._core import _multiarray_umath as mu

from conftest import gsbfn_cmd, subprocess_env

OUTPUTS = ("trials.csv", "network.npz", "motions.npz")
RUNS = {"maze": ("ae", 150), "humanoid": ("a", 3)}  # method, trials
GYM_RUNS = {"Pendulum-v1": ("ae", 6000), "InvertedPendulum-v5": ("ae", 6000)}  # method, env steps (MuJoCo: its extra)

# An AVX2 machine without AVX-512 (the FMA that glibc's libm picks its variants by stays on).
AVX2 = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "NUMBA_CPU_NAME": "haswell",
        "NUMBA_CPU_FEATURES": "", "OPENBLAS_CORETYPE": "Haswell"}
# An x86-64 machine with SSE4.2 at most (numpy's baseline, numba's generic target).
GENERIC = {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR", "NUMBA_CPU_NAME": "generic",
           "NUMBA_CPU_FEATURES": "", "OPENBLAS_CORETYPE": "Nehalem"}
# Only a lesser machine than the host can be played (haswell's code would not run without AVX2).
PLAYED = AVX2 if mu.__cpu_features__.get("X86_V4") else GENERIC

pytestmark = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 only")


def _train(task: str, out, played: dict | None):
    env = subprocess_env()
    for key in AVX2:
        env.pop(key, None)  # the host as it is, unless played
    env.update(played or {})
    if task in RUNS:
        method, n = RUNS[task]
        what = ["--task", task, "--trials", str(n)]
    else:
        method, n = GYM_RUNS[task]
        what = ["--env", task, "--env-steps", str(n)]
    proc = subprocess.run(gsbfn_cmd() + ["train", *what, "--method", method, "--seed", "1", "--out", str(out),
                                         "--no-record", "--quiet"],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "run.json").read_text())


@pytest.mark.parametrize("task", sorted(RUNS))
def test_compiled_runs_do_not_depend_on_the_simd_level(task, tmp_path):
    host = _train(task, tmp_path / "host", None)
    other = _train(task, tmp_path / "played", PLAYED)
    assert host["config"][task]["backend"] == "numba"  # the default: the compiled path
    # The variables took effect (run.json says what numpy, OpenBLAS and numba ran at).
    simd, target = other["machine"]["numpy_simd"], other["machine"]["numba_target"]
    assert simd["NPY_DISABLE_CPU_FEATURES"] == PLAYED["NPY_DISABLE_CPU_FEATURES"]
    assert not set(simd["active"]) & set(PLAYED["NPY_DISABLE_CPU_FEATURES"].split())
    assert target["cpu_name"] == PLAYED["NUMBA_CPU_NAME"] and target["cpu_features"] == ""
    if other["machine"]["openblas"]["core"] is not None:  # numpy's wheel bundles OpenBLAS
        assert other["machine"]["openblas"]["core"] == PLAYED["OPENBLAS_CORETYPE"]
    assert host["machine"]["numpy_simd"]["active"] != simd["active"] or host["machine"]["numba_target"] != target
    assert host["summary"]["total_steps"] > RUNS[task][1]  # they ran
    for name in OUTPUTS:
        assert (tmp_path / "host" / name).read_bytes() == (tmp_path / "played" / name).read_bytes(), name



@pytest.mark.parametrize("env_id", sorted(GYM_RUNS))
def test_gymnasium_runs_do_not_depend_on_the_simd_level(env_id, tmp_path):
    """The ladder's path: the compiled learner around a Gymnasium env (Pendulum's numpy physics,
    MuJoCo's C) gives the same bytes (measured too on MountainCarContinuous-v0 and Swimmer-v5)."""
    if env_id.endswith("-v5"):
        pytest.importorskip("mujoco", reason="the MuJoCo rungs need the mujoco extra")
    host = _train(env_id, tmp_path / "host", None)
    other = _train(env_id, tmp_path / "played", PLAYED)
    assert other["machine"]["numpy_simd"]["NPY_DISABLE_CPU_FEATURES"] == PLAYED["NPY_DISABLE_CPU_FEATURES"]
    assert host["summary"]["total_steps"] == GYM_RUNS[env_id][1]
    for name in OUTPUTS:
        assert (tmp_path / "host" / name).read_bytes() == (tmp_path / "played" / name).read_bytes(), name
