import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def gsbfn_cmd() -> list[str]:
    """The CLI as a user runs it, from this checkout."""
    return [sys.executable, "-m", "gsbfn"]


def subprocess_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    # The venv's bin first, so that `snakemake` and `python` are this interpreter's.
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def snakemake(root, workdir, *args, timeout=900, env=None):
    """The workflow of this checkout, run in workdir."""
    import subprocess

    cmd = ["snakemake", "-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env or subprocess_env(), timeout=timeout)


@pytest.fixture(scope="session")
def small_run(root, tmp_path_factory):
    """`snakemake -j2 --configfile configs/small.yaml` with the local executor (shared by the
    pipeline's tests and the SLURM profile's, which compares its results with these)."""
    work = tmp_path_factory.mktemp("pipeline")
    proc = snakemake(root, work, "-j2", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work
