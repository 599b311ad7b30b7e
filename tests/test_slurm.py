"""The SLURM profile on a real one-node SLURM cluster (profiles/slurm/local-cluster.sh): the small
configuration through `--profile profiles/slurm` gives the local executor's figures and, but for
its timing columns, its report; every job fits the runtime and memory it asked for; a job killed at
its time limit (TIMEOUT) resumes from its checkpoint to the bytes of an uninterrupted run; the
script's `start` brings up a cluster whose daemons were killed, even while they die.

Needs root and Debian's slurm-wlm, slurmdbd, mariadb-server and munge (.ci/run installs them);
without them every test here is skipped, with the reason.
"""

import datetime
import json
import os
import re
import shutil
import signal
import subprocess
import time

import pytest
import yaml

from conftest import gsbfn_cmd, snakemake, subprocess_env

# The slow tier (pytest -m slow): a real cluster, its daemons and several small runs through it.
pytestmark = pytest.mark.slow

STATE = "/tmp/gsbfn-slurm-tests"
FIGS = ("fig3_maze", "fig4_reward", "fig5_steps", "fig6_bases_ae", "fig7_bases_a", "fig8_standup", "fig9_model",
        "fig10_stages", "fig11_bases", "baseline")
SAME = ("trials.csv", "network.npz", "motions.npz")


@pytest.fixture(scope="module")
def cluster(root):
    """The one-node cluster, started anew for these tests (whatever an earlier run left in its
    folder removed first: its database and the controller's saved jobs) and stopped after them; its
    environment."""
    script = root / "profiles" / "slurm" / "local-cluster.sh"
    env = {**subprocess_env(), "GSBFN_SLURM_DIR": STATE, "GSBFN_SLURM_WAIT": "60"}
    if os.geteuid() != 0:
        pytest.skip("the local SLURM cluster needs root (its daemons run as root and munge)")
    if not all(shutil.which(b, path=env["PATH"] + ":/usr/sbin") for b in ("slurmctld", "slurmd", "slurmdbd",
                                                                          "mariadbd", "munged")):
        pytest.skip("SLURM is not installed: apt-get install slurm-wlm slurmdbd mariadb-server munge "
                    "(bash profiles/slurm/local-cluster.sh install)")
    subprocess.run(["bash", str(script), "stop"], env=env, capture_output=True, text=True, timeout=300)
    shutil.rmtree(STATE, ignore_errors=True)
    up = subprocess.run(["bash", str(script), "start"], env=env, capture_output=True, text=True, timeout=600)
    if up.returncode != 0:
        pytest.fail(f"the local SLURM cluster did not start: {up.stderr[-2000:]}")
    env["SLURM_CONF"] = f"{STATE}/etc/slurm.conf"
    env["PATH"] += ":/usr/sbin"
    yield env
    subprocess.run(["bash", str(script), "stop"], env=env, capture_output=True, text=True, timeout=300)


def sacct_jobs(env, since: str, workdir) -> list[dict]:
    """Every job since `since` that ran in `workdir` (its batch step for the peak memory): rule,
    state, elapsed, limits. (sacct's window also holds any job still open in accounting then.)"""
    out = subprocess.run(["sacct", "-P", "-n", "-S", since, "-o",
                          "JobID,Comment,State,ElapsedRaw,TimelimitRaw,ReqMem,MaxRSS,WorkDir"],
                         env=env, capture_output=True, text=True, check=True).stdout
    jobs: dict = {}
    for line in out.splitlines():
        jid, comment, state, elapsed, limit, req, rss, where = line.split("|")
        base, _, step = jid.partition(".")
        j = jobs.setdefault(base, {"id": base, "rss_kb": 0})
        if not step:
            j.update(rule=comment.removeprefix("rule_").split("_wildcards_")[0], state=state.split()[0],
                     elapsed_s=int(elapsed or 0), limit_min=int(limit) if limit.isdigit() else None,
                     req_mb=_mb(req), workdir=where)
        elif rss:
            j["rss_kb"] = max(j["rss_kb"], _kb(rss))
    here = os.path.realpath(workdir)
    return [j for j in jobs.values() if j.get("workdir") and os.path.realpath(j["workdir"]) == here]


def _kb(text: str) -> int:
    n, unit = float(re.match(r"[\d.]+", text).group()), text[-1]
    return int(n * {"K": 1, "M": 1024, "G": 1024**2}.get(unit, 1 / 1024))


def _mb(text: str) -> float:
    return _kb(text.rstrip("n").rstrip("c")) / 1024 if text else 0.0


# The one-node cluster answers at once: poll every 5 s, not the plugin's 40 s (growing by 10 s to
# 180 s while nothing finishes), which made these tests wait most of their 25 minutes. The profile
# keeps the plugin's default for a real cluster's controller.
QUICK_POLL = ["--slurm-init-seconds-before-status-checks", "5"]


def _now(env) -> str:
    """Now, as sacct's --starttime reads it (local time)."""
    return datetime.datetime.now().strftime("%Y-%m-%dT%H:%M:%S")


@pytest.fixture(scope="module")
def both(root, cluster, request, tmp_path_factory):
    """The small configuration with the local executor (conftest's small run, its copy) and through SLURM.
    (The small run is asked for once the cluster is up, so that a machine without SLURM skips at once.)"""
    small_run_copy = request.getfixturevalue("small_run_copy")
    remote = tmp_path_factory.mktemp("slurm")
    since = _now(cluster)
    proc = snakemake(root, remote, "--profile", str(root / "profiles" / "slurm"), *QUICK_POLL, "--configfile",
                     str(root / "configs" / "small.yaml"), env=cluster, timeout=2400)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    return small_run_copy, remote, sacct_jobs(cluster, since, remote)


def test_every_training_job_ran_in_slurm_and_the_figures_are_the_local_ones(both):
    local, remote, jobs = both
    trained = [j for j in jobs if j["rule"] in ("train", "train_variant")]
    runs = list((remote / "results-small").glob("**/seed*/run.json"))
    assert trained and len(trained) == len([r for r in runs if "examples" not in str(r)])
    assert all(j["state"] == "COMPLETED" for j in trained)
    # The bookkeeping of data/ is local (rules/data.smk's localrules): every run packed, none through SLURM.
    assert not [j for j in jobs if j["rule"] in ("pack_run", "pack_file", "data_manifest")], jobs
    assert len(list((remote / "data-small").glob("**/seed*/run.json"))) == len(trained)
    for name in FIGS:
        assert (remote / "figures-small" / f"{name}.png").read_bytes() == \
            (local / "figures-small" / f"{name}.png").read_bytes(), name


def test_the_report_differs_only_in_its_timing_columns(both):
    local, remote, _ = both
    for md in ("README.md", "baseline.md"):
        a = (local / "paper_report-small" / md).read_text().splitlines()
        b = (remote / "paper_report-small" / md).read_text().splitlines()
        assert len(a) == len(b), md
        for x, y in zip(a, b):
            if x != y:  # a row of an "Every run" table: the wall time and µs per step
                assert x.split("|")[:-3] == y.split("|")[:-3], (x, y)


def test_every_job_fits_the_runtime_and_memory_it_asked_for(both):
    _, _, jobs = both
    heavy = [j for j in jobs if j["rule"] in ("train", "train_variant")]
    assert heavy and all(j["limit_min"] is not None for j in heavy)
    for j in jobs:
        if j.get("limit_min") is not None:
            assert j["elapsed_s"] <= 60 * j["limit_min"], j
        assert j["rss_kb"] > 0 or j["elapsed_s"] < 3, j  # the accounting gathered its memory
        assert j["rss_kb"] / 1024 <= j["req_mb"], j


def test_a_job_killed_at_its_time_limit_resumes_from_its_checkpoint(root, cluster, tmp_path):
    """A run asking for one minute is killed by SLURM (TIMEOUT); the same command with its own
    runtime resubmits it, and it resumes to the files of an uninterrupted run."""
    cfg = tmp_path / "long.yaml"
    # The numpy reference: over a minute on this machine, checkpointed every 20 trials.
    cfg.write_text(yaml.safe_dump({"tasks": ["maze"], "seeds": 1, "methods": ["ae"], "results_dir": "r",
                                   "data_dir": "d", "figures_dir": "f", "report_dir": "p",
                                   "maze": {"trials": 3000, "backend": "numpy", "checkpoint_every": 20}}))
    target = "r/maze/ae/seed1/run.json"
    profile = ["--profile", str(root / "profiles" / "slurm"), *QUICK_POLL]
    # The uninterrupted run, with the configuration the workflow writes (a local rule), beside the
    # killed and the resumed job from the start (the cluster's job takes one core of the two).
    made = snakemake(root, tmp_path, "r/maze/config.yaml", "-j1", "--configfile", str(cfg))
    assert made.returncode == 0, (made.stdout + made.stderr)[-3000:]
    ref = tmp_path / "uninterrupted"
    uninterrupted = subprocess.Popen(gsbfn_cmd() + ["train", "--task", "maze", "--method", "ae", "--seed", "1",
                                                    "--config", str(tmp_path / "r" / "maze" / "config.yaml"),
                                                    "--out", str(ref), "--quiet", "--no-record"],
                                     env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        since = _now(cluster)
        proc = snakemake(root, tmp_path, target, *profile, "--set-resources", "train:runtime=1", "--configfile",
                         str(cfg), env=cluster, timeout=2400)
        assert proc.returncode != 0
        killed = [j for j in sacct_jobs(cluster, since, tmp_path) if j["rule"] == "train"]
        assert [j["state"] for j in killed] == ["TIMEOUT"], killed
        assert (tmp_path / "r" / "maze" / "ae" / "seed1" / "checkpoint.pkl").exists()
        assert not (tmp_path / target).exists()
        proc = snakemake(root, tmp_path, target, *profile, "--configfile", str(cfg), env=cluster, timeout=2400)
        _, err = uninterrupted.communicate(timeout=1200)
        assert uninterrupted.returncode == 0, err[-3000:]
        assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    finally:  # (a failed check leaves no run behind)
        if uninterrupted.poll() is None:
            uninterrupted.kill()
    run = json.loads((tmp_path / target).read_text())
    assert run["resumed_from_trial"] and run["resumed_from_trial"] % 20 == 0
    for f in SAME:
        assert (tmp_path / "r" / "maze" / "ae" / "seed1" / f).read_bytes() == (ref / f).read_bytes(), f


def test_no_daemon_listens_beyond_the_loopback_address(cluster):
    out = subprocess.run(["ss", "-H", "-ltnp"], capture_output=True, text=True, check=True).stdout
    mine = [line for line in out.splitlines() if re.search(r"slurm|mariadb|munge", line)]
    assert len(mine) >= 4, out
    for line in mine:
        local = line.split()[3]
        assert local.startswith("127.0.0.1:"), line


def _start(root, cluster) -> subprocess.Popen:
    """`local-cluster.sh start` on the tests' cluster, under way (communicate() for its end)."""
    return subprocess.Popen(["bash", str(root / "profiles" / "slurm" / "local-cluster.sh"), "start"],
                            env={**cluster, "GSBFN_SLURM_DIR": STATE}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_a_cluster_started_after_a_crash_runs_none_of_the_old_jobs(root, cluster, tmp_path):
    """Daemons killed with a job running and one waiting (a machine that stops mid-run): `start`
    brings up a cluster that neither resumes nor requeues them, and accounting shows them closed."""
    def sbatch(*args):
        out = subprocess.run(["sbatch", "--parsable", "-t", "5", "-o", "/dev/null", *args, "--wrap", "sleep 120"],
                             env=cluster, cwd=tmp_path, capture_output=True, text=True, check=True).stdout
        return out.strip().split(";")[0]

    def queue() -> str:
        return subprocess.run(["squeue", "-h", "-o", "%i %T"], env=cluster, capture_output=True, text=True,
                              check=True).stdout

    running, waiting = sbatch(), sbatch("--begin", "now+60")
    deadline = time.monotonic() + 30
    while f"{running} RUNNING" not in queue() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert f"{running} RUNNING" in queue() and f"{waiting} PENDING" in queue(), queue()
    for daemon in ("slurmctld", "slurmd"):
        os.kill(int(open(f"{STATE}/run/{daemon}.pid").read()), signal.SIGKILL)
    subprocess.run(["pkill", "-9", "-x", "slurmstepd"])
    subprocess.run(["pkill", "-9", "-f", "^sleep 120$"])
    up = _start(root, cluster)
    _, err = up.communicate(timeout=600)
    assert up.returncode == 0, err[:300] + "\n...\n" + err[-1000:]
    assert queue().strip() == "", queue()
    acct = subprocess.run(["sacct", "-P", "-n", "-X", "-j", f"{running},{waiting}", "-o", "JobID,State"],
                          env=cluster, capture_output=True, text=True, check=True).stdout
    states = dict(line.split("|") for line in acct.splitlines())  # (the waiting one had not reached accounting)
    assert running in states and not {s.split()[0] for s in states.values()} & {"RUNNING", "PENDING", "REQUEUED"}, acct


def _node_state(cluster) -> str:
    return subprocess.run(["sinfo", "-h", "-N", "-o", "%T"], env=cluster, capture_output=True, text=True).stdout.strip()


def test_start_brings_up_a_controller_and_node_that_die_after_it_looked(root, cluster):
    """A crashed machine's daemons may still be dying when `start` first looks (alive to it, answering
    nobody): here they are stopped (SIGSTOP) when it starts and killed 3 s later, and it starts both
    anew once they are gone, where it used to wait for them until it gave up."""
    pids = [int(open(f"{STATE}/run/{d}.pid").read()) for d in ("slurmctld", "slurmd")]
    for pid in pids:
        os.kill(pid, signal.SIGSTOP)
    up = _start(root, cluster)
    time.sleep(3)
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    _, err = up.communicate(timeout=600)
    assert up.returncode == 0, err[-2000:]
    assert _node_state(cluster) == "idle"
    assert all(int(open(f"{STATE}/run/{d}.pid").read()) not in pids for d in ("slurmctld", "slurmd"))


def test_start_brings_up_a_node_whose_pid_file_names_another_process(root, cluster):
    """The node's daemon killed and its freed pid taken by another process (pids wrap): `start` does
    not count that process as the node, and leaves it alone."""
    pid_file = f"{STATE}/run/slurmd.pid"
    os.kill(int(open(pid_file).read()), signal.SIGKILL)
    other = subprocess.Popen(["sleep", "300"])
    try:
        open(pid_file, "w").write(f"{other.pid}\n")
        up = _start(root, cluster)
        _, err = up.communicate(timeout=600)
        assert up.returncode == 0, err[-2000:]
        # (the controller still counts the killed node idle, for SlurmdTimeout: a job must run on it)
        job = subprocess.run(["srun", "-t", "1", "echo", "ran"], env=cluster, capture_output=True, text=True,
                             timeout=120)
        assert job.stdout.strip() == "ran", job.stderr
        assert other.poll() is None and int(open(pid_file).read()) != other.pid
    finally:
        other.kill()
