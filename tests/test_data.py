"""The committed results data (data/, docs/data.md): a packed run holds what the pipeline reads and
nothing that changes between two packings; the manifest sees any changed file; the committed data
rebuild every committed figure and report byte-identically (`snakemake -j2 paper`, no training)."""

import gzip
import json
import lzma
import shutil
import subprocess
import time

import numpy as np
import pytest

from conftest import snakemake, subprocess_env
from gsbfn.core import config as C
from gsbfn.core.files import read_trials_csv
from gsbfn.pipeline.data import check_manifest, made_by, manifest, notice, pack, xz_bytes
from gsbfn.run.spec import GYM, make_run_spec
from gsbfn.run.train import train


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A maze run, a humanoid run and a Gymnasium run, as `gsbfn train` leaves them."""
    root = tmp_path_factory.mktemp("results")
    cfg = C.resolve({"maze": {"trials": 12, "recording": {"path_every": 4}},
                     "humanoid": {"trials": 3, "env": {"t_total": 1.0}, "recording": {"path_every": 1}}})
    train(make_run_spec(cfg, "maze", "ae", 1), root / "maze" / "ae" / "seed1", progress=None, record=False)
    train(make_run_spec(cfg, "humanoid", "a", 1), root / "humanoid" / "a" / "seed1", progress=None, record=False)
    train(make_run_spec(cfg, GYM, "a", 1, env_id="Pendulum-v1", env_steps=600),
          root / "ladder" / "Pendulum-v1" / "a" / "seed1", progress=None, record=False)
    return root


def test_a_packed_run_holds_what_the_pipeline_reads(results, tmp_path):
    runs = [results / "maze" / "ae" / "seed1", results / "humanoid" / "a" / "seed1",
            results / "ladder" / "Pendulum-v1" / "a" / "seed1"]
    pack(results, tmp_path, runs[:1], network=True)
    pack(results, tmp_path, runs[1:2], motions=True)
    pack(results, tmp_path, [], runs_without_trials=runs[2:])
    full = read_trials_csv(runs[0] / "trials.csv")
    packed = read_trials_csv(tmp_path / "maze" / "ae" / "seed1" / "trials.csv")  # (read through its .xz)
    assert sorted(p.name for p in (tmp_path / "maze" / "ae" / "seed1").iterdir()) == ["network.npz", "run.json",
                                                                                    "trials.csv.xz"]
    assert list(packed) == ["trial", "steps", "return", "success", "n_actor", "n_critic", "alloc_actor", "elim_actor",
                            "elim_critic"]
    for col in ("trial", "steps", "success", "n_actor", "elim_actor"):
        assert packed[col].tolist() == full[col].tolist(), col  # integers exact
    np.testing.assert_allclose(packed["return"], full["return"], rtol=5e-6)  # 6 significant digits
    run = json.loads((tmp_path / "maze" / "ae" / "seed1" / "run.json").read_text())
    orig = json.loads((runs[0] / "run.json").read_text())
    assert run["summary"] == orig["summary"] and run["config"] == {"maze": orig["config"]["maze"]}
    assert run["config_sha256"] == __import__("hashlib").sha256(C.canonical(orig["config"]).encode()).hexdigest()
    assert (tmp_path / "maze" / "ae" / "seed1" / "network.npz").read_bytes() == (runs[0] / "network.npz").read_bytes()
    # The humanoid's: its centres' percentiles, and only the motions a figure can draw.
    hum = json.loads((tmp_path / "humanoid" / "a" / "seed1" / "run.json").read_text())
    with np.load(runs[1] / "network.npz") as z:
        want = np.percentile(z["actor_centres"], [5, 50, 95], axis=0)
    np.testing.assert_array_equal(np.array(hum["actor_centre_percentiles"]), want)
    with np.load(runs[1] / "motions.npz") as z, np.load(tmp_path / "humanoid" / "a" / "seed1" / "motions.npz") as p:
        kept = [int(t) for t, why in zip(z["trials"], z["reasons"]) if "first success" in why or "first stage" in why]
        assert p["trials"].tolist() == kept and len(kept) < len(z["trials"])
        assert (p["greedy"] == z["greedy"]).all() and all((p[f"trial{t}"] == z[f"trial{t}"]).all() for t in kept)
    assert set(read_trials_csv(tmp_path / "humanoid" / "a" / "seed1" / "trials.csv")) >= {"final_height", "max_height",
                                                                                          "stage"}
    # A tuning run: its record alone.
    assert sorted(p.name for p in (tmp_path / "ladder" / "Pendulum-v1" / "a" / "seed1").iterdir()) == ["run.json"]
    tuned = json.loads((tmp_path / "ladder" / "Pendulum-v1" / "a" / "seed1" / "run.json").read_text())
    assert "timeline" not in tuned and tuned["summary"] == json.loads((runs[2] / "run.json").read_text())["summary"]
    # An evaluation run of the ladder: its episodes without their numbers (the row is the episode).
    pack(results, tmp_path / "whole", runs[2:])
    gym = read_trials_csv(tmp_path / "whole" / "ladder" / "Pendulum-v1" / "a" / "seed1" / "trials.csv")
    full = read_trials_csv(runs[2] / "trials.csv")
    assert list(gym) == ["steps", "return", "success", "n_actor", "n_critic", "alloc_actor", "elim_actor", "elim_critic"]
    assert gym["steps"].tolist() == full["steps"].tolist() and len(full["trial"]) == 3  # (600 steps: 3 episodes)
    # Every packed record is one line of JSON (sorted keys), the run's own record is not.
    for d in (tmp_path / "maze" / "ae" / "seed1", tmp_path / "whole" / "ladder" / "Pendulum-v1" / "a" / "seed1"):
        text = (d / "run.json").read_text()
        assert text.count("\n") == 1 and text.endswith("}\n"), d
    assert (runs[0] / "run.json").read_text().count("\n") > 10


def test_packing_again_gives_the_same_bytes_and_the_manifest_sees_a_change(results, tmp_path):
    run = results / "maze" / "ae" / "seed1"
    pack(results, tmp_path / "one", [run], network=True)
    time.sleep(1.1)  # (a time stamp would show)
    pack(results, tmp_path / "two", [run], network=True)
    for f in ("trials.csv.xz", "run.json", "network.npz"):
        assert (tmp_path / "one" / "maze" / "ae" / "seed1" / f).read_bytes() == \
            (tmp_path / "two" / "maze" / "ae" / "seed1" / f).read_bytes(), f
    m = manifest(tmp_path / "one")
    (tmp_path / "one" / "manifest.json").write_text(json.dumps(m))
    assert m["runs"]["maze/ae/seed1"]["config_sha256"] and m["file_count"] == 3
    assert check_manifest(tmp_path / "one", tmp_path / "one" / "manifest.json") == []
    xz = tmp_path / "one" / "maze" / "ae" / "seed1" / "trials.csv.xz"
    xz.write_bytes(xz_bytes(lzma.decompress(xz.read_bytes()) + b"99,1,1,1,1,1,1,1,1\n"))
    (tmp_path / "one" / "extra.json").write_text("{}")
    assert check_manifest(tmp_path / "one", tmp_path / "one" / "manifest.json") == [
        "not in the manifest: extra.json", "changed: maze/ae/seed1/trials.csv.xz"]


def test_the_notice_names_the_data_s_revision_and_what_moved(tmp_path):
    def fp(name, rev, prints):
        p = tmp_path / name
        p.write_text(json.dumps({"kind": name.split("-")[0], "code_revision": rev, "fingerprints": prints}))
        return p

    made = {"maze": fp("maze-made", "abcdef1234567890", {"x": "1", "y": "2"}),
            "humanoid": fp("humanoid-made", "0123456789abcdef", {"z": "3"})}
    assert notice(made, {"maze": fp("maze-now", "new", {"x": "1", "y": "2"}),
                         "humanoid": fp("humanoid-now", "new", {"z": "3"})}) == ""
    text = notice(made, {"maze": fp("maze-now2", "new", {"x": "1", "y": "9"}),
                         "humanoid": fp("humanoid-now2", "new", {"z": "3"})})
    assert text.startswith("> **Stale results.**") and "maze (data made at `abcdef123456`): `y`" in text
    assert "humanoid" not in text and "new" not in text  # never the current revision


def test_a_page_names_each_revision_that_trained_its_runs_once():
    one = {"code_revisions": ["0123456789abcdef"]}
    assert made_by([one, one]) == "code revision `0123456789ab`"
    two = made_by([{"code_revisions": ["ffff000011112222"]}, one, {}])
    assert two == "code revisions `0123456789ab`, `ffff00001111`, `unknown`"


def test_runs_packed_at_another_revision_must_give_the_current_code_s_fingerprints(root, tmp_path):
    # The committed maze runs were made at an earlier revision: its code is checked out (git archive)
    # and fingerprinted; it gives the current code's fingerprints exactly when the learner and the
    # maze are unchanged since, and any other fingerprint makes the check name those runs.
    from gsbfn.pipeline.data import check_revisions
    from gsbfn.run.fingerprint import fingerprint

    runs = [root / "data" / "maze" / m / "seed1" for m in ("a", "ae")]
    made_at = {json.loads((d / "run.json").read_text())["code_revision"] for d in runs}
    assert len(made_at) == 1 and not next(iter(made_at)).endswith("+uncommitted")
    now = fingerprint("maze")
    committed = json.loads((root / "data" / "fingerprints" / "maze.json").read_text())["fingerprints"]
    wrong = check_revisions("maze", runs, "the current revision", now)
    assert (wrong == []) == (now == committed), wrong
    moved = {**now, "maze/a/seed1/40": "0" * 64}
    wrong = check_revisions("maze", runs, "the current revision", moved)
    assert len(wrong) == 1 and "2 runs (" in wrong[0] and "maze/a/seed1/40" in wrong[0] and "train them again" in wrong[0]
    assert check_revisions("maze", runs, next(iter(made_at)), moved) == []  # (made by the current revision)
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run.json").write_text(json.dumps({"code_revision": "abc+uncommitted"}))
    assert "cannot be checked out" in check_revisions("maze", [tmp_path / "run"], "x", now)[0]


def test_a_changed_data_file_stops_the_rebuild_in_one_line_that_names_it(root, tmp_path):
    """One byte flipped in a committed run, one file gone and one added: `snakemake -j2 paper` stops
    before any job, in one line naming the three files and how to restore them, and no page, figure
    or README is rewritten (the rebuild would otherwise fail inside an aggregate job on zlib's error)."""
    from conftest import snakemake

    if not (root / "data" / "manifest.json").exists():
        pytest.skip("data/ has no manifest yet (it is being filled)")
    tracked = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, check=True)
    copy = tmp_path / "clone"
    for f in tracked.stdout.decode().split("\0"):
        if f and (root / f).is_file():
            (copy / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / f, copy / f)
    flipped = copy / "data" / "maze" / "a" / "seed1" / "trials.csv.xz"
    raw = bytearray(flipped.read_bytes())
    raw[len(raw) // 2] ^= 0x01
    flipped.write_bytes(bytes(raw))
    (copy / "data" / "maze" / "ae" / "seed2" / "run.json").unlink()
    (copy / "data" / "maze" / "notes.txt").write_text("not committed\n")
    pages = [p for d in ("figures", "paper_report") for p in sorted((copy / d).rglob("*")) if p.is_file()]
    pages.append(copy / "README.md")
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in pages}
    proc = snakemake(copy, copy, "-j2", "paper", timeout=300)
    log = proc.stdout + proc.stderr
    assert proc.returncode != 0, log[-2000:]
    lines = [line.strip() for line in log.splitlines() if "differs from data/manifest.json" in line]
    assert len(lines) == 1, log[-3000:]
    line = lines[0]
    assert line.startswith("data/ differs from data/manifest.json, so no page was rebuilt: ")
    assert "changed: data/maze/a/seed1/trials.csv.xz" in line
    assert "missing: data/maze/ae/seed2/run.json" in line
    assert "not in the manifest: data/maze/notes.txt" in line
    assert "`git checkout -- data/` restores the committed files" in line
    assert "Job stats" not in log and "zlib" not in log and not (copy / "results" / "maze" / "summary.json").exists()
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in pages} == before


def test_a_run_job_runs_in_snakemake_s_own_process(root, tmp_path):
    """A `run:` job (here pack_file, packing a configuration into data/) runs in a thread of the
    workflow's process (profiles/default: force-use-threads), not as a new Snakemake process that
    reads the whole workflow again; without the profile Snakemake spawns one."""
    spawned = {}
    for profile in ([], ["--workflow-profile", "none"]):
        work = tmp_path / ("default" if not profile else "none")
        work.mkdir()
        proc = snakemake(root, work, "-j1", "--verbose", *profile, "--configfile", str(root / "configs" / "small.yaml"),
                         "--", "data-small/maze/config.yaml")
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert (work / "data-small" / "maze" / "config.yaml").read_bytes() == \
            (work / "results-small" / "maze" / "config.yaml").read_bytes()
        spawned[bool(profile)] = (proc.stdout + proc.stderr).count("spawned job")
    assert spawned == {False: 0, True: 1}


def test_a_compressed_csv_reads_as_its_text_whichever_the_compression(tmp_path):
    """The committed data's CSVs are .csv.xz (a .csv.gz of older data still reads): the same columns."""
    text = b"trial,steps,return\n1,10,0.5\n2,12,-1.25\n"
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "trials.csv.xz").write_bytes(xz_bytes(text))
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "trials.csv.gz").write_bytes(gzip.compress(text, mtime=0))
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "trials.csv").write_bytes(text)
    cols = [read_trials_csv(tmp_path / d / "trials.csv") for d in "abc"]
    for c in cols:
        assert c["trial"].tolist() == [1, 2] and c["steps"].tolist() == [10, 12] and c["return"].tolist() == [0.5, -1.25]
    assert xz_bytes(text) == xz_bytes(text) and lzma.decompress(xz_bytes(text)) == text
