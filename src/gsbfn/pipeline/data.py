"""Results as committed data (data/, docs/data.md): each finished run packed into the few compact
files that the aggregates, figures and tables read, so that every committed figure and report can be
rebuilt from data/ without training (`snakemake -j2 paper`), and a manifest of them all.

A run's packed folder, under the same relative path as its results folder:
  run.json          the run's record without the whole configuration: only the section the run read
                    (its sha256 beside it), plus, for a humanoid run, where its actor's centres lie
  trials.csv.xz     one row per trial (episodes.csv.xz for PPO) with the columns the pipeline reads,
                    integers exact and other numbers to 6 significant digits (a Gymnasium env's
                    without the trial's number: its row, in order)
  network.npz       the final networks, for the maze's main runs (Figs. 6 and 7 draw them)
  motions.npz       the recorded trials the figures can draw (the first success, the first of each
                    of Fig. 10's stages) and the noise-free rollout, for the humanoid's main runs
  evaluation.json, evaluation.npz   PPO's trained policy (as its run wrote them)
Every file's bytes depend only on the run (xz with fixed settings, JSON with sorted keys on one
line), so packing the same run again gives the same bytes.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import lzma
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..core import config as C
from ..core.files import atomic_write_bytes, atomic_write_json, compact_json_bytes, npz_bytes, read_trials_csv

# The columns of trials.csv the pipeline reads, per task (aggregate.py, humanoid_map.py, ladder/).
TRIAL_COLUMNS = ("trial", "steps", "return", "success", "n_actor", "n_critic", "alloc_actor", "elim_actor",
                 "elim_critic")
# A Gymnasium env's run has tens of thousands of short episodes where it fails (an episode per row,
# in order): its episode's number, the row's, would be a third of the file.
PACKED_TRIAL_COLUMNS = {"maze": TRIAL_COLUMNS, "humanoid": TRIAL_COLUMNS + ("final_height", "max_height", "stage"),
                        "gym": TRIAL_COLUMNS[1:]}
EPISODE_COLUMNS = {"humanoid": ("episode", "env_steps", "steps", "return", "success", "max_height", "stage"),
                   "gym": ("episode", "env_steps", "steps", "return")}
RUN_KEYS = ("task", "method", "seed", "trials", "summary", "success_criterion", "versions", "code_revision",
            "machine", "resumed_from_trial", "wall_time_s", "us_per_step", "wall_time_this_sitting_s", "timeline",
            "env", "env_steps", "calibration", "shape", "reward_gain", "u_max")
PPO_KEYS = ("algorithm", "seed", "env", "reading", "spec", "env_steps", "episodes", "evaluation", "training",
            "versions", "code_revision", "machine", "torch_threads", "resumed_from_env_step", "resume_state_deviation",
            "learn_time_s", "wall_time_s", "us_per_step", "wall_time_this_sitting_s", "timeline", "interim",
            "generations", "stop")  # (the last two: the open-loop search's)
SIGNIFICANT = 6
# xz, not gzip: a quarter smaller on these CSVs (measured on the committed data: 13.6 MB for gzip -9's
# 18.3 MB), read as fast as the pages need. A 4 MiB dictionary holds the largest run's rows (about
# 4 MB of text) and keeps the packer's memory near 50 MB, where preset 9's would take 674 MB.
XZ_FILTERS = [{"id": lzma.FILTER_LZMA2, "preset": 6, "dict_size": 1 << 22}]


def xz_bytes(raw: bytes) -> bytes:
    """raw compressed as the committed data's CSVs are: the same bytes for the same raw."""
    return lzma.compress(raw, format=lzma.FORMAT_XZ, check=lzma.CHECK_CRC64, filters=XZ_FILTERS)


def _number(v) -> str:
    return str(v) if isinstance(v, (int, np.integer)) else f"{float(v):.{SIGNIFICANT}g}"


def compact_csv(cols: dict[str, np.ndarray], names: tuple[str, ...]) -> bytes:
    """The named columns as an xz-compressed CSV (integers exact, other numbers to SIGNIFICANT digits)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in zip(*(cols[n].tolist() for n in names)):
        w.writerow([_number(v) for v in row])
    return xz_bytes(buf.getvalue().encode())


def config_sha256(cfg: dict) -> str:
    return hashlib.sha256(C.canonical(cfg).encode()).hexdigest()


def run_section(run: dict) -> dict:
    """The part of a run's configuration it read: its task's section (a Gymnasium env: the ladder's
    learner, its tuning grid and grid_max_dim)."""
    cfg = run["config"]
    if run["task"] == "gym":
        lad = cfg["ladder"]
        return {"ladder": {k: lad[k] for k in ("learner", "tuning", "grid_max_dim")}}
    return {run["task"]: cfg[run["task"]]}


def packed_record(run: dict, drop: tuple[str, ...] = ()) -> dict:
    """A GSBFN run's record as packed: its RUN_KEYS but `drop`, the section of the configuration it
    read and the whole's sha256."""
    out = {k: run[k] for k in RUN_KEYS if k in run and k not in drop}
    out.update(config=run_section(run), config_sha256=config_sha256(run["config"]))
    return out


def pack_run(run_dir: Path, out_dir: Path, network: bool = False, motions: bool = False) -> None:
    """A GSBFN run (any task) into out_dir: run.json, trials.csv.xz, and on request network.npz and
    motions.npz (see the module's docstring)."""
    run_dir, out_dir = Path(run_dir), Path(out_dir)
    run = json.loads((run_dir / "run.json").read_text())
    out = packed_record(run)
    if run["task"] == "humanoid":
        with np.load(run_dir / "network.npz") as z:
            c = z["actor_centres"]
        out["actor_centre_percentiles"] = np.percentile(c, [5, 50, 95], axis=0).tolist() if len(c) else []
    trials = read_trials_csv(run_dir / "trials.csv")
    atomic_write_bytes(out_dir / "trials.csv.xz", compact_csv(trials, PACKED_TRIAL_COLUMNS[run["task"]]))
    if network:
        atomic_write_bytes(out_dir / "network.npz", (run_dir / "network.npz").read_bytes())
    if motions:
        with np.load(run_dir / "motions.npz") as z:
            mot = {k: z[k] for k in z.files}
        keep = [int(t) for t, why in zip(mot["trials"], mot["reasons"])
                if "first success" in str(why) or "first stage" in str(why)]
        kept = {"trials": np.array(keep, dtype=np.int64),
                "reasons": np.array([r for t, r in zip(mot["trials"], mot["reasons"]) if int(t) in keep], dtype="U64"),
                "frame_stride": mot["frame_stride"], "greedy": mot["greedy"],
                **{f"trial{t}": mot[f"trial{t}"] for t in keep}}
        atomic_write_bytes(out_dir / "motions.npz", npz_bytes(kept))
    atomic_write_bytes(out_dir / "run.json", compact_json_bytes(out))


def pack_ppo_run(run_dir: Path, out_dir: Path) -> None:
    """A control run (the positive control's PPO, SAC, ARS or open-loop search, or a ladder rung's PPO) into
    out_dir: run.json, episodes.csv.xz, evaluation.json (and the humanoid's evaluation.npz, the search's plan.json)."""
    run_dir, out_dir = Path(run_dir), Path(out_dir)
    run = json.loads((run_dir / "run.json").read_text())
    kind = "gym" if "env" in run else "humanoid"
    episodes = read_trials_csv(run_dir / "episodes.csv")
    atomic_write_bytes(out_dir / "episodes.csv.xz", compact_csv(episodes, EPISODE_COLUMNS[kind])
                       if run["episodes"] else xz_bytes(",".join(EPISODE_COLUMNS[kind]).encode() + b"\n"))
    for name in ("evaluation.json", "evaluation.npz", "plan.json"):  # (plan.json: the open-loop search's)
        if (run_dir / name).exists():
            atomic_write_bytes(out_dir / name, (run_dir / name).read_bytes())
    atomic_write_bytes(out_dir / "run.json", compact_json_bytes({k: run[k] for k in PPO_KEYS if k in run}))


def copy_file(src: Path, dst: Path) -> None:
    """A small result beside the runs (random.json, tuning.json, behaviours.json, the task's
    config.yaml) as it is (a JSON file on one line, its keys sorted)."""
    if Path(src).suffix == ".json":
        atomic_write_bytes(dst, compact_json_bytes(json.loads(Path(src).read_text())))
    else:
        atomic_write_bytes(dst, Path(src).read_bytes())


# ---------------------------------------------------------------------- the manifest
def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def manifest(data_dir: Path) -> dict:
    """Every file under data_dir (but the manifest) with its sha256 and size, and per run folder the
    code revision and configuration hash that made it; sizes in all."""
    data_dir = Path(data_dir)
    files, runs = {}, {}
    for p in sorted(data_dir.rglob("*")):
        if not p.is_file() or p.name in ("manifest.json", ".snakemake_timestamp"):
            continue
        rel = p.relative_to(data_dir).as_posix()
        files[rel] = {"sha256": sha256_file(p), "bytes": p.stat().st_size}
        if p.name == "run.json":
            run = json.loads(p.read_text())
            runs[p.parent.relative_to(data_dir).as_posix()] = {
                "code_revision": run.get("code_revision"), "config_sha256": run.get("config_sha256")}
    revisions = sorted({r["code_revision"] for r in runs.values() if r["code_revision"]})
    return {"files": files, "runs": runs, "code_revisions": revisions,
            "bytes": sum(f["bytes"] for f in files.values()), "file_count": len(files)}


def write_manifest(data_dir: Path, out: Path) -> dict:
    m = manifest(data_dir)
    atomic_write_json(out, m)
    return m


def check_manifest(data_dir: Path, manifest_path: Path) -> list[str]:
    """What differs between data_dir and its manifest: files missing, added or changed."""
    want = json.loads(Path(manifest_path).read_text())["files"]
    have = manifest(data_dir)["files"]
    out = [f"missing: {f}" for f in sorted(set(want) - set(have))]
    out += [f"not in the manifest: {f}" for f in sorted(set(have) - set(want))]
    out += [f"changed: {f}" for f in sorted(set(want) & set(have)) if want[f]["sha256"] != have[f]["sha256"]]
    return out


def pack(results_root: Path, data_root: Path, runs: list[Path], runs_without_trials: list[Path] = (),
         network: bool = False, motions: bool = False, files: list[Path] = ()) -> list[Path]:
    """Pack runs (folders under results_root) into the same relative folders under data_root: PPO
    runs (an episodes.csv) by pack_ppo_run, GSBFN runs by pack_run, those of runs_without_trials
    without their trials and timeline (the tuning runs: their tables read the rest of run.json
    alone); copy the small results beside them. Returns the folders and files written."""
    results_root, data_root = Path(results_root), Path(data_root)

    def target(p: Path) -> Path:
        try:
            return data_root / Path(p).resolve().relative_to(results_root.resolve())
        except ValueError:
            raise ValueError(f"{p} is not under {results_root}") from None

    out = []
    for d in runs:
        dst = target(d)
        if (Path(d) / "episodes.csv").exists():
            pack_ppo_run(d, dst)
        else:
            pack_run(d, dst, network=network, motions=motions)
        out.append(dst)
    for d in runs_without_trials:
        dst = target(d)
        run = json.loads((Path(d) / "run.json").read_text())
        atomic_write_bytes(dst / "run.json", compact_json_bytes(packed_record(run, drop=("timeline",))))
        out.append(dst)
    for f in files:
        copy_file(f, target(f))
        out.append(target(f))
    return out


# ---------------------------------------------------------------------- fingerprints
def read_fingerprints(path: Path) -> dict:
    return json.loads(Path(path).read_text())


@functools.lru_cache(maxsize=None)
def fingerprint_at(revision: str, kind: str) -> dict[str, str]:
    """The fingerprints of a kind at another revision of this repository: its sources (git archive)
    run in a scratch folder by this interpreter."""
    top = subprocess.run(["git", "-C", str(Path(__file__).parent), "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True)
    if top.returncode:
        raise ValueError(f"revision {revision}: this package is not in a git checkout to take it from")
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "-C", top.stdout.strip(), "archive", revision, "src"], capture_output=True)
        if archive.returncode:
            raise ValueError(f"revision {revision}: git archive failed ({archive.stderr.decode().strip()})")
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        out = Path(tmp) / "fingerprint.json"
        env = {**os.environ, "PYTHONPATH": str(Path(tmp) / "src")}
        proc = subprocess.run([sys.executable, "-m", "gsbfn", "data", "fingerprint", "--kind", kind, "--out", str(out)],
                              capture_output=True, text=True, env=env, cwd=tmp)
        if proc.returncode:
            raise ValueError(f"revision {revision}: its fingerprint failed: {proc.stderr.strip()[-500:]}")
        return read_fingerprints(out)["fingerprints"]


def check_revisions(kind: str, runs: list[Path], current: str, fingerprints: dict[str, str]) -> list[str]:
    """Runs packed across sittings may come from several revisions: each revision but the current one
    must give the current code's fingerprints, else its runs are not what this code makes. Returns
    what is wrong (nothing when every revision agrees)."""
    by_rev: dict[str, list[str]] = {}
    for d in runs:
        rev = json.loads((Path(d) / "run.json").read_text()).get("code_revision", "unknown")
        by_rev.setdefault(rev, []).append(str(d))
    wrong = []
    for rev, dirs in sorted(by_rev.items()):
        if rev == current:
            continue
        named = f"{len(dirs)} runs ({dirs[0]}, ...)" if len(dirs) > 1 else dirs[0]
        if rev == "unknown" or rev.endswith("+uncommitted"):
            wrong.append(f"{named}: made by code of revision {rev!r}, which cannot be checked out to compare")
            continue
        try:
            theirs = fingerprint_at(rev, kind)
        except ValueError as exc:
            wrong.append(f"{named}: {exc}")
            continue
        if dict(theirs) != fingerprints:
            moved = sorted(k for k in set(theirs) | set(fingerprints) if theirs.get(k) != fingerprints.get(k))
            wrong.append(f"{named}: made at {rev[:12]}, whose {kind} fingerprints ({', '.join(moved)}) differ from "
                         "the current code's: train them again")
    return wrong


def notice(data_fps: dict[str, Path], now_fps: dict[str, Path]) -> str:
    """'' when each kind's fingerprints in the data equal the current code's; else a Markdown
    paragraph naming the revision that made the data and the runs whose fingerprint moved (it never
    names the current revision: a committed report could not hold its own commit)."""
    moved = []
    for kind in sorted(data_fps):
        made, now = read_fingerprints(data_fps[kind]), read_fingerprints(now_fps[kind])
        diff = sorted(k for k in set(made["fingerprints"]) | set(now["fingerprints"])
                      if made["fingerprints"].get(k) != now["fingerprints"].get(k))
        if diff:
            moved.append(f"{kind} (data made at `{made['code_revision'][:12]}`): " + ", ".join(f"`{k}`" for k in diff))
    if not moved:
        return ""
    return ("> **Stale results.** The code that rebuilt this page no longer gives the results of the code that "
            "made its data: the fingerprints (short runs of each task and method, data/fingerprints/) of "
            + "; ".join(moved) + " moved. The numbers below are those of the data's revision; "
            "`snakemake -j2` regenerates the data at the current code (docs/data.md).\n\n")


def made_by(summaries) -> str:
    """'code revision(s) `…`': the revisions that trained the runs behind a page, from their
    summaries' `code_revisions` (a page names them: the fingerprints say whether the current code
    still gives their numbers, the revisions say which code did)."""
    revs = sorted({r for s in summaries for r in s.get("code_revisions", ["unknown"])})
    return f"code revision{'s' if len(revs) > 1 else ''} " + ", ".join(f"`{r[:12]}`" for r in revs)
