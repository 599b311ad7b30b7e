"""The Snakemake workflow, for real, on the small configuration."""

import json
import shutil
import subprocess

import pytest
import yaml

from conftest import snakemake, subprocess_env  # (the small run, small_run and its copy small_run_copy, is conftest's)
from gsbfn.core import config as C

FIGS = ("fig3_maze", "fig4_reward", "fig5_steps", "fig6_bases_ae", "fig7_bases_a",
        "fig8_standup", "fig9_model", "fig10_stages", "fig11_bases")


def _runs_in(folder):
    """The finished runs under a folder (a variant's holds its config.yaml, written when the
    Snakefile is read, whether or not it is trained)."""
    return list(folder.rglob("run.json"))


def test_small_pipeline_produces_every_figure_and_the_report(small_run):
    for name in FIGS:
        png = small_run / "figures-small" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    report = (small_run / "paper_report-small" / "README.md").read_text()
    assert "18/20" in report and "243 / 247" in report and "Interpretation ledger" in report
    assert "## Humanoid (Sec. 4.2)" in report and "trial 2922" in report
    for name in FIGS:
        assert f"../figures-small/{name}.png" in report
    summary = json.loads((small_run / "results-small" / "maze" / "summary.json").read_text())
    assert summary["methods"]["a"]["seeds"] == [1, 2] and summary["methods"]["ae"]["seeds"] == [1, 2]
    for task in ("maze", "humanoid"):
        for m in ("a", "ae"):
            for s in (1, 2):
                d = small_run / "results-small" / task / m / f"seed{s}"
                for f in ("trials.csv", "network.npz", "motions.npz", "recording.rrd", "run.json"):
                    assert (d / f).exists(), (task, m, s, f)
    assert list((small_run / "results-small" / "benchmarks" / "train").glob("*.tsv"))


def test_small_pipeline_reports_the_grid_baseline_and_the_measured_ledger(small_run):
    report = (small_run / "paper_report-small" / "README.md").read_text()
    grid = json.loads((small_run / "results-small" / "baseline" / "maze" / "summary.json").read_text())["methods"]
    assert list(grid) == ["grid"] and grid["grid"]["seeds"] == [1, 2]
    assert grid["grid"]["n_actor"] == [225, 225] and grid["grid"]["n_critic"] == [225, 225]
    k = sum(grid["grid"]["success"])
    assert f"| fixed grid | 225 ± 0 / 225 ± 0 | {k}/2 [" in report
    assert "17,935,225 units per network" in report and "| θ̇_P [rad/s] | -8.73 | 8.73 | 11 | 1.587 |" in report
    assert "](../figures-small/baseline.png)" in report
    baseline_md = (small_run / "paper_report-small" / "baseline.md").read_text()
    assert f"| fixed grid | 225 ± 0 / 225 ± 0 | {k}/2 [" in baseline_md and "](../figures-small/baseline.png)" in baseline_md
    assert (small_run / "figures-small" / "baseline.png").read_bytes()[:4] == b"\x89PNG"
    # The ledger's measured column: the maze variants from their summaries, the humanoid's as a link.
    assert "| ambiguity | the paper | our choice | config key | effect of the alternative (measured) |" in report
    slide = json.loads((small_run / "results-small" / "sensitivity" / "wall-slide" / "maze" / "summary.json")
                       .read_text())["methods"]
    want = (f"`wall-slide` (moves slide along walls instead of stopping): success AE {sum(slide['ae']['success'])}/2, "
            f"A {sum(slide['a']['success'])}/2")
    walls = next(line for line in report.splitlines() if line.startswith("| Walls |"))
    assert want in walls
    noise = next(line for line in report.splitlines() if line.startswith("| Exploration noise n_j(t)"))
    assert "`noise-half`" in noise and "`noise-double`" in noise
    m_row = next(line for line in report.splitlines() if line.startswith("| M for an 8-D state |"))
    assert m_row.endswith("`pitch-m-small`: see [sensitivity.md](sensitivity.md) (`snakemake -j2 sensitivity`) |")
    order = next(line for line in report.splitlines() if line.startswith("| Order within a step |"))
    assert order.endswith("| not measured |")
    assert not _runs_in(small_run / "results-small" / "sensitivity" / "pitch-m-small")


def test_rerun_is_a_no_op_and_figures_are_byte_stable(root, small_run):
    before = {n: (small_run / "figures-small" / f"{n}.png").read_bytes() for n in FIGS}
    proc = snakemake(root, small_run, "-j2", "--configfile", str(root / "configs" / "small.yaml"), "-n")
    assert proc.returncode == 0 and "Nothing to be done" in proc.stdout + proc.stderr
    proc = snakemake(root, small_run, "-j2", "--configfile", str(root / "configs" / "small.yaml"),
                     "--forcerun", "maze_figure")
    assert proc.returncode == 0, proc.stderr[-2000:]
    for n in FIGS:
        assert (small_run / "figures-small" / f"{n}.png").read_bytes() == before[n], n
    report = (small_run / "paper_report-small" / "README.md").read_bytes()
    proc = snakemake(root, small_run, "-j1", "--configfile", str(root / "configs" / "small.yaml"),
                     "--forcerun", "report")
    assert proc.returncode == 0 and (small_run / "paper_report-small" / "README.md").read_bytes() == report


def test_a_checkout_elsewhere_finds_nothing_to_do(root, small_run, tmp_path):
    """The same sources at another path (a clone, a moved checkout) plan no job over finished
    results: nothing Snakemake tracks per job (params, shell text) holds the checkout's path."""
    clone = tmp_path / "elsewhere"
    outputs = {".git", ".venv", ".snakemake", ".pytest_cache", "results", "figures", "paper_report"}
    shutil.copytree(root, clone, ignore=lambda d, names: [
        n for n in names if n == "__pycache__" or (d == str(root) and n in outputs)])
    proc = snakemake(clone, small_run, "-n", "-j2", "--configfile", str(clone / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Nothing to be done" in proc.stdout + proc.stderr, (proc.stdout + proc.stderr)[-3000:]


def test_figures_and_report_without_results_are_rebuilt(root, small_run, tmp_path):
    """As in a fresh clone: the committed figures and report are there, results/ is not; the
    workflow must retrain and redraw rather than find nothing to do."""
    import shutil

    for d in ("figures-small", "paper_report-small"):
        shutil.copytree(small_run / d, tmp_path / d)
    proc = snakemake(root, tmp_path, "-n", "-j1", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    assert "Nothing to be done" not in out
    for rule in ("train", "aggregate", "maze_figure", "humanoid_figure", "report"):
        assert f"rule {rule}:" in out, rule


def _fresh_clone_with_data(small_run_copy, tmp_path):
    """The small run's committed part alone, as a fresh clone holds it: data, figures and reports,
    no results/ and no .snakemake/ (and no directory time stamps, which git does not keep)."""
    clone = tmp_path / "clone"
    for d in ("data-small", "figures-small", "paper_report-small"):
        shutil.copytree(small_run_copy / d, clone / d, ignore=shutil.ignore_patterns(".snakemake_timestamp"))
    return clone


def test_paper_rebuilds_every_figure_and_report_from_data_alone(root, small_run_copy, tmp_path):
    small_run = small_run_copy  # (what the run made, copied before any test reran Snakemake in it)
    clone = _fresh_clone_with_data(small_run, tmp_path)
    proc = snakemake(root, clone, "-j2", "paper", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    log = proc.stdout + proc.stderr
    assert "rule train:" not in log and "rule pack_task:" not in log and not (clone / "results-small" / "maze" / "a").exists()
    assert "rule aggregate:" in log and "rule report:" in log  # made again, not found
    for d in ("figures-small", "paper_report-small"):
        for f in (small_run / d).iterdir():
            assert (clone / d / f.name).read_bytes() == f.read_bytes(), f.name
    notices = sorted((clone / "results-small" / "notice").glob("*.md"))
    assert "humanoid+maze.md" in [n.name for n in notices]  # the main report's: the kinds it reads
    assert not any(n.read_text() for n in notices)  # the data's fingerprints hold


def test_a_moved_fingerprint_makes_every_rebuilt_report_say_so(root, small_run_copy, tmp_path):
    small_run = small_run_copy
    clone = _fresh_clone_with_data(small_run, tmp_path)
    fp = clone / "data-small" / "fingerprints" / "maze.json"
    made = json.loads(fp.read_text())
    moved = sorted(made["fingerprints"])[0]
    made["fingerprints"][moved] = "0" * 64  # as if the code that made the data had given other results
    fp.write_text(json.dumps(made))
    small = ["--configfile", str(root / "configs" / "small.yaml")]
    proc = snakemake(root, clone, "-j2", "paper", *small)
    assert proc.returncode != 0 and "changed: data-small/fingerprints/maze.json" in proc.stderr  # unrecorded
    # recorded as a meant change (the manifest's rule, as the refusal says), the rebuild goes ahead
    proc = snakemake(root, clone, "-j1", *small, "--allowed-rules", "data_manifest", "--forcerun", "data_manifest",
                     "--", "data-small/manifest.json")
    assert proc.returncode == 0, proc.stderr[-3000:]
    proc = snakemake(root, clone, "-j2", "paper", *small)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for md in ("README.md", "baseline.md"):
        text = (clone / "paper_report-small" / md).read_text()
        assert text.startswith("> **Stale results.**"), md
        assert f"maze (data made at `{made['code_revision'][:12]}`): `{moved}`" in text.split("\n\n")[0]
        assert text.split("\n\n", 1)[1] == (small_run / "paper_report-small" / md).read_text()
    assert "humanoid (data made" not in (clone / "paper_report-small" / "README.md").read_text()


def test_another_wall_layout_plans_without_code_changes(root, tmp_path):
    # The maze's sensitivity variants of two kinds laid over the other layout: a reading of the env
    # and a second layout (the others change the learner or the env as the first does).
    variants = [v for v in C.load(root / "config.yaml")["sensitivity"]["variants"]
                if v["name"] in ("reward-as-printed", "deep-pocket")]
    assert len(variants) == 2
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump({
        "seeds": 1, "tasks": ["maze"], "results_dir": "r", "figures_dir": "f", "report_dir": "p",
        "sensitivity": {"variants": variants},
        "maze": {"trials": 3, "layout": {"name": "zigzag", "arena": [0, 0, 6, 6], "start": [1, 1], "goal": [5, 5],
                                         "walls": [[0, 2, 4, 2], [2, 4, 6, 4]]}}}))
    proc = snakemake(root, tmp_path, "-n", "-j1", "--configfile", str(other))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "train" in proc.stdout
    proc = snakemake(root, tmp_path, "-j2", "--configfile", str(other))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "zigzag" in (tmp_path / "p" / "README.md").read_text()
    for v in variants:
        runs = sorted((tmp_path / "r" / "sensitivity" / v["name"] / "maze").glob("*/seed1/run.json"))
        assert len(runs) == 2, v["name"]
    layouts = {v["name"]: C.load_raw(tmp_path / "r" / "sensitivity" / v["name"] / "maze" / "config.yaml")["maze"]["layout"]
               for v in variants}
    assert layouts["reward-as-printed"]["name"] == "zigzag" and layouts["deep-pocket"]["name"] == "deep-pocket"
    assert layouts["deep-pocket"]["arena"] == [0, 0, 6, 6]  # (laid over the other layout, not the default's)


def test_lint_passes(root, tmp_path):
    proc = snakemake(root, tmp_path, "--lint", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]


def test_bad_config_stops_the_workflow_with_the_key(root, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"maze": {"network": {"kappa": 1.5}}}))
    proc = snakemake(root, tmp_path, "-n", "--configfile", str(bad))
    assert proc.returncode != 0 and "maze.network.kappa" in proc.stdout + proc.stderr


@pytest.mark.slow  # a second small run, killed and resumed
def test_killed_workflow_resumes_to_the_same_results(root, small_run_copy, tmp_path):
    """kill -9 the whole workflow mid-run, run `snakemake -j2` again (no cleanup, no flags):
    every result and figure equals those of the uninterrupted run."""
    small_run = small_run_copy
    import os
    import signal
    import time

    cmd = ["snakemake", "-s", str(root / "Snakefile"), "-d", str(tmp_path), "-j2",
           "--configfile", str(root / "configs" / "small.yaml")]
    proc = subprocess.Popen(cmd, env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    runs = tmp_path / "results-small"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        if len(list(runs.glob("*/*/seed*/checkpoint.pkl"))) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the workflow ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "paper_report-small" / "README.md").exists()
    again = snakemake(root, tmp_path, "-j2", "--configfile", str(root / "configs" / "small.yaml"))
    assert again.returncode == 0, again.stderr[-3000:]
    for f in (small_run / "results-small").glob("*/*/seed*/*"):
        if f.name in ("trials.csv", "network.npz", "motions.npz"):
            g = runs / f.relative_to(small_run / "results-small")
            assert g.read_bytes() == f.read_bytes(), f
    for name in FIGS:
        assert (tmp_path / "figures-small" / f"{name}.png").read_bytes() == \
            (small_run / "figures-small" / f"{name}.png").read_bytes(), name


def test_slurm_profile_dry_runs_and_scales_by_config(root, tmp_path):
    proc = snakemake(root, tmp_path, "-n", "--profile", str(root / "profiles" / "slurm"),
                     "--configfile", str(root / "configs" / "small.yaml"), "--config", "seeds=10")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    counts = dict(line.split()[:2] for line in out.splitlines()
                  if line.startswith(("train ", "aggregate ", "train_variant ")))
    # (10 seeds rather than the small configuration's 2: the plan scales; 100 cost 6x the time to plan)
    assert counts["train"] == "50"  # 10 seeds x (2 methods x 2 tasks + the maze's fixed grid)
    assert counts["train_variant"] == "120"  # the report's 6 maze variants x 2 methods x 10 seeds
    assert "runtime=" in out and "mem_mb=1000" in out


def test_snakemake_html_report(root, small_run):
    out = small_run / "report.html"
    proc = snakemake(root, small_run, "--configfile", str(root / "configs" / "small.yaml"), "--report", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    html = out.read_text(errors="replace")
    assert "fig4_reward.png" in html and "fig11_bases.png" in html and "README.md" in html


def test_sensitivity_target_plans_every_variant(root, tmp_path):
    proc = snakemake(root, tmp_path, "-n", "sensitivity", "--configfile", str(root / "configs" / "small.yaml"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-2000:]
    counts = dict(line.split()[:2] for line in out.splitlines() if line.startswith(("train_variant ", "aggregate_variant ")))
    assert counts == {"train_variant": "28", "aggregate_variant": "7"}  # 7 variants x 2 methods x 2 seeds


def test_sensitivity_table_from_summaries(small_run_copy, tmp_path):
    from gsbfn.pipeline.sensitivity import write_sensitivity

    small_run = small_run_copy

    maze = small_run / "results-small" / "maze" / "summary.json"
    md, png = tmp_path / "report" / "sensitivity.md", tmp_path / "figs" / "sensitivity.png"
    write_sensitivity({"maze": maze}, [("same-again", "maze", "the main runs once more", maze)], md, png)
    text = md.read_text()
    assert "| main (config.yaml) |" in text and "| same-again | the main runs once more |" in text
    revs = json.loads(maze.read_text())["code_revisions"]
    assert f"from runs on the same seeds as the main runs (code revision `{revs[0][:12]}`)" in text and len(revs) == 1
    assert "](../figs/sensitivity.png)" in text and png.read_bytes()[:4] == b"\x89PNG"


def test_claim_map_plans_ae_only_cells(root, tmp_path):
    proc = snakemake(root, tmp_path, "-n", "claim_map", "--configfile", str(root / "configs" / "small.yaml"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-2000:]
    counts = dict(line.split()[:2] for line in out.splitlines() if line.startswith(("train_variant ", "aggregate_variant ")))
    # Distinct AE-only cells: eps_max x kappa 4 x 3 - 1 (the main configuration's own cell: the main
    # runs) = 11; T_erase x eps_max 3 x 3 less its T_erase = 100 row (cells of the first map) = 6;
    # eps_max x wall contact: 2 sliding-wall cells (the 'stop' column is the first map's, and the cell
    # at eps_max = 5 is the sensitivity variant wall-slide, which also gives every sliding cell its
    # A-GSBFN runs). 19 AE-only variants x 2 seeds + wall-slide's 2 methods x 2 seeds.
    assert counts == {"train_variant": "42", "aggregate_variant": "20"}
    assert "sensitivity/map-a-" not in out and "sensitivity/wall-slide/maze/a/seed2/run.json" in out
    assert "seed3" not in out


def test_claim_map_table_from_summaries(small_run_copy, tmp_path):
    from gsbfn.core import config as C
    from gsbfn.pipeline.sensitivity import write_claim_map

    small_run = small_run_copy

    maps = C.claim_maps(C.resolve({}))
    maze = small_run / "results-small" / "maze" / "summary.json"
    m = json.loads(maze.read_text())["methods"]
    k = {x: sum(m[x]["success"]) for x in ("a", "ae")}
    md = tmp_path / "claim_map.md"
    pngs = [tmp_path / f"{cm['figure']}.png" for cm in maps]
    write_claim_map(maps, lambda v: maze, md, pngs)
    text = md.read_text()
    assert f"Generated by `snakemake -j2 claim_map` (code revision `{json.loads(maze.read_text())['code_revisions'][0][:12]}`)" in text
    assert "| network.eps_max \\ network.kappa | 0.5 | 0.7 | 0.9 |" in text
    assert "| network.T_erase \\ network.eps_max | 2.5 | 5 | 20 |" in text
    assert "| network.eps_max \\ env.wall_contact | stop | slide |" in text
    assert "in no cell of this grid does AE-GSBFN beat A-GSBFN" in text or "beats A-GSBFN" in text
    # The faithful cells first, with the counts of the runs given (here the small main runs everywhere).
    faithful = text.index("## The faithful result")
    assert faithful < text.index("## Where AE-GSBFN wins")
    assert (f"at the paper's values (network.eps_max = 5, network.kappa = 0.9): AE-GSBFN {k['ae']}/2, "
            f"A-GSBFN {k['a']}/2") in text
    assert "Not mapped: the fate of an eliminated unit's weights" in text
    assert [p.name for p in pngs] == ["claim_map.png", "claim_map_t-erase.png", "claim_map_walls.png"]
    for png in pngs:
        assert png.read_bytes()[:4] == b"\x89PNG"


def test_humanoid_map_target_on_the_small_config(root, small_run):
    """`snakemake humanoid_map`: each cell trained on the map's seeds and trials, its behaviours'
    returns, where each cell's units go, and humanoid_map.md with the numbers of those files;
    nothing of the protocol is trained."""
    proc = snakemake(root, small_run, "-j2", "humanoid_map", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = small_run / "results-small"
    cell = res / "sensitivity" / "hmap-rate-gamma-s" / "humanoid"
    assert sorted(p.name for p in cell.glob("a/seed*")) == ["seed1"] and not (cell / "ae").exists()
    run = json.loads((cell / "a" / "seed1" / "run.json").read_text())
    assert run["trials"] == 2 and run["config"]["humanoid"]["env"]["reward_scale"] == "rate"
    assert not _runs_in(res / "sensitivity" / "hprot-rate-gamma-s")
    beh = json.loads((cell / "behaviours.json").read_text())
    main = json.loads((res / "humanoid" / "behaviours.json").read_text())
    assert beh["best_discounted"] == "stand" and beh["gamma_per_step"] == pytest.approx(0.9 ** 0.01)
    assert main["gamma_per_step"] == 0.9
    md = (small_run / "paper_report-small" / "humanoid_map.md").read_text()
    sit = beh["behaviours"]["sit"]
    assert f"| rate-gamma-s | the running term a rate, gamma per second | {beh['gamma_per_step']:.5g} | " \
           f"{sit['return']:.4g} ({sit['discounted']:.4g}) |" in md  # |sitting| < 1,000 under the rate reading
    # a row per cell in the behaviours table and in the map, two per cell in the units tables
    assert md.count("| faithful |") == 4 and md.count("| faithful | A-GSBFN |") == 2
    assert md.count("| rate-gamma-s |") == 4 and md.count("| rate-gamma-s | A-GSBFN |") == 2
    units = json.loads((res / "humanoid_map" / "units_hmap-faithful.json").read_text())
    assert units["a"]["runs"] == 1 and units["a"]["trials"] == 2 and len(units["a"]["centre_percentiles"]) == 3
    assert units["a"]["alloc"] == sum(units["a"]["stage_alloc"]) and list(units) == ["a"]
    assert f"| faithful | A-GSBFN | 2 | {units['a']['alloc']} | " in md
    assert "## Where the units go" in md and "[humanoid_protocol.md](humanoid_protocol.md)" in md
    assert "](../figures-small/humanoid_map.png)" in md
    assert (small_run / "figures-small" / "humanoid_map.png").read_bytes()[:4] == b"\x89PNG"


def test_humanoid_protocol_target_on_the_small_config(root, small_run):
    """`snakemake humanoid_protocol`: the protocol reading on the main seeds with both methods and
    humanoid.trials, its claims re-tested and its units tabled in humanoid_protocol.md."""
    proc = snakemake(root, small_run, "-j2", "humanoid_protocol", "--configfile", str(root / "configs" / "small.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = small_run / "results-small"
    prot = res / "sensitivity" / "hprot-rate-gamma-s" / "humanoid"
    assert sorted(p.name for p in prot.glob("*/seed*")) == ["seed1", "seed1", "seed2", "seed2"]
    assert json.loads((prot / "ae" / "seed2" / "run.json").read_text())["trials"] == 4
    units = json.loads((res / "humanoid_map" / "units_hprot-rate-gamma-s.json").read_text())
    assert sorted(units) == ["a", "ae"] and units["ae"]["runs"] == 2 and units["ae"]["trials"] == 8
    md = (small_run / "paper_report-small" / "humanoid_protocol.md").read_text()
    assert "## Reading `rate-gamma-s`: the running term a rate, gamma per second" in md
    revs = {json.loads(p.read_text())["code_revision"][:12] for p in prot.glob("*/seed*/run.json")}
    assert f"from the runs it trained (code revision `{revs.pop()}`)" in md and not revs
    assert f"| rate-gamma-s | AE-GSBFN | 8 | {units['ae']['alloc']} | " in md
    assert "[humanoid_map.md](humanoid_map.md)" in md
