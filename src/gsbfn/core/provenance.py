"""What produced a result: package versions, the code's git revision, and the machine: its CPU
and the SIMD level numpy's and numba's code runs at on it (the last bits of the numpy reference
depend on them; see the README's Determinism section)."""

from __future__ import annotations

import ctypes
import json
import os
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from numpy._core import _multiarray_umath

from . import VERSION as __version__

PACKAGES = ("numpy", "numba", "llvmlite", "scipy", "gymnasium", "dartpy", "rerun-sdk", "matplotlib", "pyyaml",
            "jsonschema", "snakemake")
"""The distributions whose versions run.json records (the learner's, the tasks', the outputs')."""

NUMPY_CPU_ENV = ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES")
NUMBA_CPU_ENV = ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")


def package_versions() -> dict:
    out = {"python": platform.python_version(), "gsbfn": __version__}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def cpu_model(cpuinfo: str = "/proc/cpuinfo") -> str:
    """The CPU's model name as the kernel reports it (Linux), else what platform knows."""
    try:
        with open(cpuinfo) as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name":
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def numpy_simd() -> dict:
    """The SIMD level of numpy's ufunc loops in this process: the baseline its build assumes, the
    dispatch targets it was built with, those this CPU runs (numpy picks the best of them per loop
    when it is imported, minus what NPY_DISABLE_CPU_FEATURES turns off), and those variables."""
    mu = _multiarray_umath
    found = mu.__cpu_features__
    return {"baseline": list(mu.__cpu_baseline__), "built": list(mu.__cpu_dispatch__),
            "active": [f for f in mu.__cpu_dispatch__ if found.get(f)],
            **{k: os.environ.get(k) for k in NUMPY_CPU_ENV}}


def openblas_core() -> dict:
    """The kernels of the OpenBLAS that numpy's wheel bundles (it picks them by CPU when it loads,
    unless OPENBLAS_CORETYPE names them): their name, or None where numpy has another BLAS."""
    core = None
    for lib in sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("libscipy_openblas*.so*")):
        try:
            dll = ctypes.CDLL(str(lib))  # already loaded by numpy: the same handle
        except OSError:
            continue
        for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename"):
            fn = getattr(dll, name, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                core = fn().decode()
                break
    return {"core": core, "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE")}


def numba_target() -> dict:
    """The CPU numba's code generator compiles for: its name and the features enabled for it
    (the host's, unless NUMBA_CPU_NAME / NUMBA_CPU_FEATURES say otherwise), and those variables."""
    import llvmlite.binding as ll  # (numba takes ~0.7 s to import: only when asked)
    from numba.core import config

    name = config.CPU_NAME if config.CPU_NAME is not None else ll.get_host_cpu_name()
    if config.CPU_FEATURES is not None:
        features = config.CPU_FEATURES
    else:
        try:
            host = ll.get_host_cpu_features()
        except RuntimeError:
            host = {}
        features = ",".join(f"+{k}" for k, on in sorted(host.items())
                            if on and (config.ENABLE_AVX or not k.startswith("avx")))
    return {"cpu_name": name, "cpu_features": features, **{k: os.environ.get(k) for k in NUMBA_CPU_ENV}}


def cpu_label() -> str:
    """The CPU model and core count, one line (the control runs' run.json `machine`)."""
    return f"{cpu_model()}, {os.cpu_count()} cores"


def machine() -> dict:
    """Where a run ran: the CPU and the SIMD levels of numpy, its OpenBLAS and numba."""
    return {"cpu": cpu_model(), "arch": platform.machine(), "numpy_simd": numpy_simd(),
            "openblas": openblas_core(), "numba_target": numba_target()}


def environment(run: dict) -> dict:
    """A run's versions and machine, from its run.json (None where an older run.json lacks them)."""
    return {"versions": run.get("versions"), "machine": run.get("machine")}


def distinct(envs: list[dict]) -> list[dict]:
    """The different environments among `envs`, each once, in a stable order."""
    return [json.loads(t) for t in sorted({json.dumps(e, sort_keys=True) for e in envs})]


def describe(env: dict) -> str:
    """One line of an environment(): the Python and package versions, the CPU, the SIMD levels."""
    versions, mach = env.get("versions"), env.get("machine")
    parts = []
    if versions:
        parts.append(", ".join([f"Python {versions.get('python')}"]
                               + [f"{k} {versions[k]}" for k in PACKAGES if versions.get(k)]))
    if mach:
        simd, nb = mach["numpy_simd"], mach["numba_target"]
        parts.append(f"CPU {mach['cpu']}, numpy's SIMD {' '.join(simd['active']) or 'baseline only'} "
                     f"(baseline {' '.join(simd['baseline'])}), OpenBLAS {mach['openblas']['core']}, "
                     f"numba's target {nb['cpu_name']}")
    return "; ".join(parts) or "not recorded (run.json older than that)"


# The folders the pipeline writes into the repository (its committed outputs): a change there is a
# result of the code, not a change of it, so it does not mark the revision of the runs made meanwhile.
OUTPUT_DIRS = ("data", "figures", "paper_report")


def git_revision(where: Path | str | None = None) -> str:
    """HEAD of the checkout holding this package (or `where`), marked when tracked files other than
    the pipeline's outputs (OUTPUT_DIRS) differ from it."""
    where = str(where or Path(__file__).parent)
    try:
        rev = subprocess.run(["git", "-C", where, "rev-parse", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", where, "status", "--porcelain", "--untracked-files=no", "--",
                                ":(top)", *[f":(top,exclude){d}" for d in OUTPUT_DIRS]],
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("+uncommitted" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
