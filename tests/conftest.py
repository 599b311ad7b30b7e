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


# Tests that read the small pipeline's run (or the one-node SLURM cluster, which compares with it).
SHARED = {"small_run", "cluster"}


def pytest_collection_modifyitems(config, items):
    """Which tests run together under pytest-xdist (`--dist loadgroup`, in pyproject's addopts): every
    test of the small run on one worker, so that the run is made once and no two Snakemake
    processes ever work in its directory at once (the profile runs without Snakemake's lock); every
    other test with the rest of its file, so that a module's fixture is made once."""
    for item in items:
        shared = SHARED & set(getattr(item, "fixturenames", ()))
        item.add_marker(pytest.mark.xdist_group("small_run" if shared else item.path.name))


@pytest.fixture(scope="session")
def small_run(root, tmp_path_factory):
    """`snakemake -j2 --configfile configs/small.yaml` with the local executor (shared by the
    pipeline's tests and the SLURM profile's, which compares its results with these)."""
    work = tmp_path_factory.mktemp("pipeline")
    proc = snakemake(root, work, "-j2", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work
