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
    """The workflow of this checkout, run in workdir (started there too: an executor's own files,
    such as the SLURM plugin's job logs and its jobs' working directory, follow where it started)."""
    import subprocess

    cmd = ["snakemake", "-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=env or subprocess_env(),
                          timeout=timeout)


AE_FAST = {"eps_max": 1.5, "T_erase": 20, "T_add": 10}  # eliminations within a trial, several per step


def maze_learner(method="ae", wall="stop", rule="most_active", seed=1, reset_eps=True, max_steps=600, agent=None, **net):
    """A maze task, its agent (arrays of 8 rows growing by 8 unless net says otherwise) and its noise,
    for the tests that drive the learner step by step; agent: more keys of maze.agent."""
    import numpy as np

    from gsbfn.core import config as C
    from gsbfn.run.spec import run_spec
    from gsbfn.run.trial import NoiseSource, make_agent, make_task

    net = {"elimination_rule": rule, "initial_capacity": 8, "growth_block": 8, **net}
    if method == "ae":
        net = {**AE_FAST, **net}
    cfg = C.resolve({"maze": {"env": {"wall_contact": wall, "max_steps": max_steps}, "network": net,
                              "agent": {"reset_activation_trace": reset_eps, **(agent or {})}}})
    spec = run_spec(cfg, "maze", method, seed)
    tk = make_task(spec)
    learner = make_agent(spec, 2)
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, learner.k, np.random.default_rng(seed))
    return tk, learner, noise


def discrete(events):
    """An event without its centre: (step, network, kind, unit id, detail)."""
    return [(t, net, kind, uid, detail) for t, net, kind, uid, _, detail in events]


# pytest-xdist's groups (`--dist loadgroup`, pyproject's addopts), in the order they are handed out:
# the longest first (CI's --durations), so that the last ones, which a worker takes as it finishes,
# are short; then every other file in its order; last the tests that read the small run's copy (in
# the fast tier, a worker that took them early would wait for the small run instead of working).
FIRST = ("small_run", "slurm", "test_ablation.py", "test_committed_data.py", "test_positive_control.py",
         "test_pipeline.py", "test_ladder.py")
LAST = ("small_run_copy",)


def _group(item) -> str:
    names = set(getattr(item, "fixturenames", ()))
    if "small_run" in names:
        return "small_run"
    if "cluster" in names:
        return "slurm"
    if "small_run_copy" in names:
        return "small_run_copy"
    return item.path.name


def pytest_collection_modifyitems(config, items):
    """Which tests run together under pytest-xdist: every test that works in the small run's own
    directory (`small_run`) on one worker, so that no two Snakemake processes ever run there at
    once (the profile runs without Snakemake's lock); the tests of the one-node SLURM cluster on
    one worker (it is started once, for the module); the tests that read the small run's copy
    together; every other test with the rest of its file, so that a module's fixture is made once.
    The groups are handed out in FIRST's order, then the other files in theirs
    (`--no-loadscope-reorder`), then LAST's, one group ahead of a worker's need
    (one_group_ahead_scheduling)."""
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))
    order = {g: i for i, g in enumerate(FIRST)} | {g: len(FIRST) + 1 + i for i, g in enumerate(LAST)}
    items.sort(key=lambda item: order.get(_group(item), len(FIRST)))


def one_group_ahead_scheduling():
    """pytest-xdist's loadgroup scheduling, but a worker is handed its next group only once it holds
    one test still to run (a worker needs the test after the one it runs), not while it holds two:
    with xdist's two, a worker that ran one test of minutes and held another took a third group
    too, which the other worker, done sooner, then waited for."""
    from xdist.scheduler import LoadGroupScheduling

    class OneGroupAhead(LoadGroupScheduling):
        def _reschedule(self, node) -> None:
            if (not node.shutting_down and node in self.registered_collections and self.workqueue
                    and self._pending_of(self.assigned_work[node]) > 1):
                return
            super()._reschedule(node)

    return OneGroupAhead


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue("dist") == "loadgroup":
        return one_group_ahead_scheduling()(config, log)
    return None


def _shared_dir(tmp_path_factory) -> Path:
    """A directory every worker of this session sees: the parent of the workers' own base
    directories under pytest-xdist, pytest's base directory without it."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _small_run_key(root) -> str:
    """What the small run's outputs depend on: every file of the checkout that git would see
    (tracked or new, as they are on disk) but the test modules other than this one (which makes the
    run), the interpreter, the installed versions of the locked run-time packages and the CPU (its
    results are bit for bit the same on one machine only)."""
    import hashlib
    import platform
    import subprocess
    from importlib.metadata import PackageNotFoundError, version

    h = hashlib.sha256()
    files = subprocess.run(["git", "-C", str(root), "ls-files", "-co", "--exclude-standard", "-z"],
                           capture_output=True, check=True).stdout.decode().split("\0")
    for f in sorted(f for f in files if f and (root / f).is_file() and not f.startswith("tests/test_")):
        h.update(f.encode() + b"\0" + (root / f).read_bytes() + b"\0")
    h.update(sys.version.encode() + platform.machine().encode())
    for line in (root / "requirements" / "run.txt").read_text().splitlines():
        if "==" in line and not line.startswith(" "):
            name = line.split("==")[0]
            try:
                h.update(f"{name}=={version(name)}".encode())
            except PackageNotFoundError:
                h.update(f"{name} absent".encode())
    cpu = Path("/proc/cpuinfo")
    if cpu.exists():
        h.update("".join(l for l in cpu.read_text().splitlines(True)[:30]
                         if l.startswith(("model name", "flags"))).encode())
    return h.hexdigest()[:20]


def _cached_small_run(config, root) -> Path | None:
    """Where a finished small run's copy is kept between test sessions (pytest's cache folder),
    under the key of what it was made from: the slow tier (`pytest -m slow`, which only reads the
    copy) finds the one the fast tier made from the same checkout on the same machine. None without
    pytest's cache (`-p no:cacheprovider`)."""
    cache = getattr(config, "cache", None)
    return cache.mkdir("small-run") / _small_run_key(root) if cache is not None else None


@pytest.fixture(scope="session")
def _small_run_made(root, tmp_path_factory, pytestconfig):
    """`snakemake -j2 --configfile configs/small.yaml` with the local executor, made once per test
    session whichever worker asks first (the others wait on a lock), and a copy of what it made
    (without .snakemake/), taken before any test ran Snakemake in the run's directory again; the
    copy is also kept in pytest's cache (_cached_small_run)."""
    import fcntl
    import shutil

    shared = _shared_dir(tmp_path_factory)
    work, copy, failed = shared / "small-run", shared / "small-run-copy", shared / "small-run.failed"
    with open(shared / "small-run.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # (released when the file is closed)
        assert not failed.exists(), failed.read_text()
        if not work.exists():
            work.mkdir()
            try:
                # (about 2 minutes on 2 idle cores; the time-out leaves room for a machine loaded many times over)
                proc = snakemake(root, work, "-j2", "--configfile", str(root / "configs" / "small.yaml"),
                                 timeout=1800)
            except BaseException as e:  # (a timeout: the other worker is not to start it again)
                failed.write_text(f"the small run failed (in another worker): {e!r}")
                raise
            if proc.returncode != 0:
                failed.write_text(f"the small run failed (in another worker): {proc.stderr[-3000:]}")
            assert proc.returncode == 0, proc.stderr[-3000:]
            if not copy.exists():  # (else the cache's, of the same checkout: the same bytes)
                partial = shared / "small-run-copy.partial"
                shutil.copytree(work, partial, ignore=shutil.ignore_patterns(".snakemake"))
                partial.rename(copy)
                _keep(pytestconfig, root, copy)
    return work, copy


def _keep(config, root, copy: Path) -> None:
    """The copy into pytest's cache under its key, replacing any other key's (written whole, then renamed)."""
    import shutil

    kept = _cached_small_run(config, root)
    if kept is None:
        return
    for old in kept.parent.iterdir():
        shutil.rmtree(old, ignore_errors=True)
    partial = kept.parent / (kept.name + ".partial")
    shutil.copytree(copy, partial)
    partial.rename(kept)


@pytest.fixture(scope="session")
def small_run(_small_run_made):
    """The small run's own directory, for the tests that run Snakemake in it again (a no-op rerun,
    more targets): they share one xdist worker (pytest_collection_modifyitems above)."""
    return _small_run_made[0]


@pytest.fixture(scope="session")
def small_run_copy(root, tmp_path_factory, pytestconfig, request):
    """The copy of the small run's outputs, for the tests that only read them (the rebuilds from its
    data, SLURM's comparison, the killed workflow's): they may run on any worker, beside the tests
    that rerun Snakemake in the run's own directory. A session that needs only the copy (the slow
    tier) takes the one pytest's cache holds for this very checkout and machine, if any, instead of
    running the small pipeline again."""
    import fcntl
    import shutil

    shared = _shared_dir(tmp_path_factory)
    with open(shared / "small-run.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        copy, kept = shared / "small-run-copy", _cached_small_run(pytestconfig, root)
        if not copy.exists() and kept is not None and kept.is_dir():
            shutil.copytree(kept, shared / "small-run-copy.partial")
            (shared / "small-run-copy.partial").rename(copy)
        if copy.exists():
            return copy
    return request.getfixturevalue("_small_run_made")[1]
