"""The committed figures and reports are what the committed data and the current code make:
`snakemake -j2 paper` on a copy of the repository's tracked files, with figures/ and
paper_report/ deleted, gives them back byte for byte, without training. data/ fills up group by
group across sittings, so the repository is in one of three states, each checked:
- the default report's data are incomplete: the rebuild refuses, naming what data/ lacks, and the
  README says that data/ is being regenerated;
- they are complete, others not (no manifest yet): every page the rebuild makes is the committed
  one, and each committed page it cannot make yet is named in the README's Status as not rebuilt;
- data/ is complete (its manifest.json): every committed page is rebuilt, and the data match the
  manifest.
Never a repository that looks complete and is not."""

import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import snakemake, subprocess_env

# A training rule's row in Snakemake's job stats.
TRAINING_JOB = r"^(train|train_variant|positive_control_train|positive_control_open_loop|ladder_tune|ladder_train|ladder_ppo)\s+\d+$"


def _tracked(root) -> list[str]:
    out = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, check=True)
    return [f for f in out.stdout.decode().split("\0") if f and (root / f).is_file()]


def _copy(root, files, dest):
    for f in files:
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / f, dest / f)


def _status_block(readme: str) -> str:
    return readme[readme.index("<!-- status -->"):readme.index("<!-- /status -->")]


@pytest.mark.slow  # the whole rebuild from data/: minutes
def test_committed_figures_and_reports_are_rebuilt_from_committed_data(root, tmp_path):
    files = _tracked(root)
    copy = tmp_path / "clone"
    _copy(root, files, copy)
    has_manifest = "data/manifest.json" in files
    readme = (root / "README.md").read_text()
    status = _status_block(readme)
    committed = [f for f in files if f.startswith(("figures/", "paper_report/"))]
    for f in committed:
        (copy / f).unlink()
    start = time.monotonic()
    # The checkout's Snakefile and code (the copy's files, byte for byte) on the copy's data/ and
    # config.yaml: the code's numba cache is warm there, a copy's would compile every kernel again
    # (about 40 s of CPU in the fingerprints' runs) for nothing this test checks.
    proc = snakemake(root, copy, "-j2", "paper", timeout=900)
    elapsed = time.monotonic() - start
    log = proc.stdout + proc.stderr
    if proc.returncode != 0 and "snakemake paper rebuilds from data/, which lacks" in log:
        assert not has_manifest, "data/ has a manifest, yet the rebuild finds it incomplete"
        assert "`data/` is being regenerated" in readme
        print("the default report's data are incomplete: the rebuild refuses, the README says so")
        return
    assert proc.returncode == 0, log[-3000:]
    assert "Job stats" in log
    assert not re.findall(TRAINING_JOB, log, flags=re.M), "the rebuild trained"
    made = sorted(p.relative_to(copy).as_posix() for d in ("figures", "paper_report")
                  for p in (copy / d).rglob("*") if p.is_file())
    assert not set(made) - set(committed), f"rebuilt but not committed: {sorted(set(made) - set(committed))}"
    differ = [f for f in made if (copy / f).read_bytes() != (root / f).read_bytes()]
    assert not differ, differ
    not_rebuilt = [f for f in committed if f not in made]
    if has_manifest:
        assert not not_rebuilt, f"data/ is complete, yet these committed pages are not rebuilt: {not_rebuilt}"
        check = subprocess.run([sys.executable, "-m", "gsbfn", "data", "check", "--data", str(root / "data"),
                                "--manifest", str(root / "data" / "manifest.json")],
                               capture_output=True, text=True, env=subprocess_env())
        assert check.returncode == 0, check.stdout + check.stderr
    else:
        assert "`data/` is being regenerated" in readme
        unnamed = [f for f in not_rebuilt if f"`{f}`" not in status]
        assert not unnamed, f"committed pages not rebuilt from data/, which the README's Status does not name: {unnamed}"
    print(f"rebuilt {len(made)} of {len(committed)} committed files from data/ in {elapsed:.0f} s"
          + (f" ({json.loads((root / 'data' / 'manifest.json').read_text())['bytes'] / 1e6:.1f} MB of data)"
             if has_manifest else f"; not yet rebuilt: {len(not_rebuilt)}"))


# The budget of data/ (docs/data.md): at most 30 MB in all, the two example recordings 5 MB together.
DATA_BUDGET_BYTES, RECORDINGS_BUDGET_BYTES = 30_000_000, 5_000_000


def test_the_committed_data_keep_to_their_budget(root):
    sizes = {f: (root / f).stat().st_size for f in _tracked(root) if f.startswith("data/")}
    total = sum(sizes.values())
    recordings = sum(b for f, b in sizes.items() if f.startswith("data/recordings/"))
    print(f"data/: {len(sizes)} files, {total / 1e6:.1f} MB; recordings {recordings / 1e6:.1f} MB")
    assert total <= DATA_BUDGET_BYTES, f"data/ holds {total:,} bytes, over its budget of {DATA_BUDGET_BYTES:,}"
    assert recordings <= RECORDINGS_BUDGET_BYTES, f"the example recordings hold {recordings:,} bytes"


def test_the_example_recordings_replay(root):
    """`rerun data/recordings/…` on a fresh clone: each example loads, and holds the allocation
    history (the units' counts and the allocation/elimination events)."""
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert rerun, "the rerun-sdk's `rerun` command is missing"
    for name in ("maze-ae-seed1.rrd", "humanoid-ae-seed1.rrd"):
        rrd = root / "data" / "recordings" / name
        assert rrd.is_file() and rrd.stat().st_size < 5e6, rrd
        verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
        assert verify.returncode == 0, verify.stderr[-2000:]
        stats = subprocess.run([rerun, "rrd", "stats", str(rrd)], capture_output=True, text=True)
        assert stats.returncode == 0, stats.stderr[-2000:]
        for entity in ("/counts/actor", "/counts/critic", "/events"):
            assert f"{entity}:" in stats.stdout, (name, entity)


def _planned_jobs(log: str) -> dict[str, int]:
    """Snakemake's job stats (the rule and its count) from a dry run's output; none when it plans none."""
    if "Nothing to be done" in log:
        return {}
    stats = log[log.index("Job stats"):]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", stats, flags=re.M) if m[1] != "total"}


def test_a_data_group_fills_run_by_run_and_only_the_missing_runs_train(root, tmp_path):
    # Two of the maze's packed main runs taken away: the maze's aggregate (it reads data/) plans those
    # two runs' training and packing and nothing else; the others, in data/ without results/, stay.
    files = [f for f in _tracked(root) if not f.startswith(("data/maze/a/seed3/", "data/maze/ae/seed7/"))]
    assert len(files) < len(_tracked(root)), "data/maze lacks the runs this test takes away"
    copy = tmp_path / "clone"
    _copy(root, files, copy)
    proc = snakemake(copy, copy, "-n", "results/maze/summary.json", timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    jobs = _planned_jobs(proc.stdout + proc.stderr)
    # (the task's config.yaml, written when the Snakefile is read, is packed again: the same bytes)
    assert jobs == {"pack_file": 1, "train": 2, "pack_run": 2, "aggregate": 1}, jobs
    log = proc.stdout + proc.stderr
    assert "results/maze/a/seed3/run.json" in log and "results/maze/ae/seed7/run.json" in log


def test_writing_the_manifest_trains_none_of_the_runs_a_partly_filled_group_lacks(root, tmp_path):
    # A group outside the default pipeline fills across sittings (the ablation's): with one of its
    # packed runs taken away, the manifest (a target of `snakemake -j2`) records what data/ holds of
    # it and plans no training; one of the default pipeline's runs taken away is trained and packed.
    gone = ("data/ablation/humanoid/a/trace-off/seed3/", "data/maze/a/seed3/")
    files = [f for f in _tracked(root) if not f.startswith(gone)]
    assert len(files) < len(_tracked(root)) - 1, "data/ lacks the runs this test takes away"
    copy = tmp_path / "clone"
    _copy(root, files, copy)
    proc = snakemake(copy, copy, "-n", "data/manifest.json", timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    jobs = _planned_jobs(proc.stdout + proc.stderr)
    assert "ablation_humanoid_train" not in jobs and "ablation_train" not in jobs, jobs
    assert jobs.get("train") == 1 and jobs.get("data_manifest") == 1, jobs


@pytest.mark.slow  # three workflow runs on a copy of data/: most of a minute
def test_an_edit_of_the_code_replans_the_costs_page(root, tmp_path):
    """The pages that open with the stale-data notice are rebuilt when the code changes, through
    it; costs.md has none, so its rule takes the sources' hash: an edit of the code that writes it
    plans it again, where it used to stay as the old code wrote it."""
    copy = tmp_path / "clone"
    _copy(root, _tracked(root), copy)
    made = snakemake(copy, copy, "-j1", "--forcerun", "costs", "--", "paper_report/costs.md", timeout=300)
    assert made.returncode == 0, (made.stdout + made.stderr)[-3000:]
    assert (copy / "paper_report" / "costs.md").read_bytes() == (root / "paper_report" / "costs.md").read_bytes()
    again = snakemake(copy, copy, "-n", "paper_report/costs.md", timeout=300)
    assert "costs" not in _planned_jobs(again.stdout + again.stderr), again.stdout[-3000:]
    with open(copy / "src" / "gsbfn" / "pipeline" / "costs.py", "a") as f:
        f.write("# an edit\n")
    edited = snakemake(copy, copy, "-n", "paper_report/costs.md", timeout=300)
    assert _planned_jobs(edited.stdout + edited.stderr).get("costs") == 1, edited.stdout[-3000:]
