# Shared helpers: the validated configuration, paths, and the list of final outputs.
import functools
import hashlib
import os
import shlex
import sys
import threading
from pathlib import Path

SRC = str(Path(workflow.basedir) / "src")
sys.path.insert(0, SRC)
from gsbfn.core import config as gconf  # noqa: E402

# Validate against src/gsbfn/config.schema.yaml and fill every default (stops on a bad value).
try:
    config.update(gconf.resolve(config))
except gconf.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

RESULTS = config["results_dir"]
DATA = config["data_dir"]  # the committed results data (rules/data.smk)
FIGURES = config["figures_dir"]
REPORT = config["report_dir"]
SEEDS = gconf.seeds(config)
METHODS = config["methods"]
TASKS = config["tasks"]
# `gsbfn` in the shell commands is the CLI from this checkout's src/, run by the python of the
# job's conda env with --sdm conda, else by the python that runs Snakemake (the project's venv).
# It is a shell function in every job's prefix, not a param: Snakemake reruns a job whose params
# or shell text changed, and both paths differ between checkouts and venvs, so as a param they
# made a clone elsewhere (or a new venv) retrain every finished run.
from snakemake.settings.types import DeploymentMethod  # noqa: E402

_in_conda = DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
PYTHON = "python" if _in_conda else sys.executable
_GSBFN = f'gsbfn() {{ PYTHONPATH={shlex.quote(SRC)}${{PYTHONPATH:+:$PYTHONPATH}} {shlex.quote(PYTHON)} -m gsbfn "$@"; }}'
_BRACES = str.maketrans({"{": "{{", "}": "}}"})  # shell.prefix() formats its text like a shell command
shell.prefix(f"set -euo pipefail; {_GSBFN.translate(_BRACES)}; ")
MAZE_FIGURES = ["fig3_maze", "fig4_reward", "fig5_steps", "fig6_bases_ae", "fig7_bases_a"]
HUMANOID_FIGURES = ["fig8_standup", "fig9_model", "fig10_stages", "fig11_bases"]


wildcard_constraints:
    task="|".join(gconf.TASKS),
    method="|".join(gconf.METHODS),
    seed=r"\d+",
    variant=r"[a-z0-9][a-z0-9-]*",


# Seconds of one training trial, measured on the 2-core reference machine with -j2 (the benchmark:
# files under results/benchmarks/train/ of the default configuration): maze at most 0.018 s
# (1000 trials in at most 18 s), humanoid at most 0.145 s (3000 trials in 200-440 s; a trial's cost
# grows with the number of units). The SLURM profile asks for 3x that, plus 10 min.
TRIAL_SECONDS = {"maze": 0.02, "humanoid": 0.15}


def get_train_runtime(wildcards):
    """Minutes a training job may run (SLURM `runtime`)."""
    trials = config[wildcards.task]["trials"]
    return int(10 + 3 * TRIAL_SECONDS[wildcards.task] * trials / 60)


def config_sha256(section):
    """A training job's configuration file, hashed: its param. The file is an ancient() input, written
    when the Snakefile is read (write_derived_configs), so that its fresh mtime in a fresh clone does
    not make the runs already packed in data/ due again; a changed section retrains (params trigger)."""
    return hashlib.sha256(gconf.yaml_text(section).encode()).hexdigest()


@functools.cache
def derived_section(make, *args):
    """make(config, *args) (a run group's configuration section: gconf.variant_task_config, ...),
    made once per Snakemake start for each (make, args). (Read only: it is shared.)"""
    return make(config, *args)


@functools.cache
def section_sha256(make, *args):
    """config_sha256 of derived_section(make, *args), once per start: every job of a run group asks
    for it when the DAG is built (some 3,500 jobs for the default `paper`)."""
    return config_sha256(derived_section(make, *args))


def get_run_dirs(task):
    return [f"{RESULTS}/{task}/{m}/seed{s}" for m in METHODS for s in SEEDS]


def get_figures():
    figs = []
    if "maze" in TASKS:
        figs += MAZE_FIGURES
    if "humanoid" in TASKS:
        figs += HUMANOID_FIGURES
    return [f"{FIGURES}/{name}.png" for name in figs]


def get_final_outputs():
    # Every run of the default pipeline is a target (a fresh clone holds data/ but no results/, and
    # only missing results make `snakemake -j2` train), then the data refreshed from them, and every
    # figure and report whose data exist, rebuilt.
    runs = [f"{d}/run.json" for t in TASKS for d in get_run_dirs(t)]
    runs += [f"{d}/run.json" for d in (get_baseline_run_dirs() if "maze" in TASKS else [])]
    runs += [f"{d}/run.json" for n in REPORT_VARIANTS for d in get_variant_run_dirs(n)]
    return runs + get_paper_outputs() + get_readme_outputs() + [f"{DATA}/manifest.json"] + get_example_recordings()


def get_result_summaries():
    summaries = [f"{RESULTS}/{t}/summary.json" for t in TASKS]
    if "maze" in TASKS:
        summaries.append(f"{BASELINE}/maze/summary.json")
    return summaries + [variant_summary(n) for n in REPORT_VARIANTS]


# Sensitivity variants (rules/sensitivity.smk).
VARIANTS = {v["name"]: v for v in gconf.all_variants(config)}
SENSITIVITY = [v["name"] for v in config["sensitivity"]["variants"]]
CLAIM_MAPS = gconf.claim_maps(config)
MAP_CELLS = [v["name"] for v in gconf.map_variants(config)]
SENS = f"{RESULTS}/sensitivity"
# The maze's sensitivity variants are cheap: the report's ledger shows their measured effect, so
# `snakemake -j2` trains them; the humanoid's stay in the `sensitivity` target.
REPORT_VARIANTS = [n for n in SENSITIVITY if VARIANTS[n]["task"] == "maze" and "maze" in TASKS]


def variant_summary(name):
    return f"{SENS}/{name}/{VARIANTS[name]['task']}/summary.json"


# The fixed-grid baseline (rules/baseline.smk): the maze's grid runs on the main runs' seeds.
BASELINE = f"{RESULTS}/baseline"


def get_baseline_run_dirs():
    return [f"{RESULTS}/maze/grid/seed{s}" for s in SEEDS]


def get_baseline_outputs():
    return [f"{REPORT}/baseline.md", f"{FIGURES}/baseline.png"] if "maze" in TASKS else []


def get_variant_run_dirs(variant):
    v = VARIANTS[variant]
    methods = [m for m in METHODS if m in v.get("methods", METHODS)]
    # The humanoid map's cells name their own seeds (humanoid_map.seeds); other variants use the main ones.
    return [f"{SENS}/{variant}/{v['task']}/{m}/seed{s}" for m in methods for s in v.get("seeds", SEEDS)]


# The humanoid map (rules/humanoid_map.smk): its cells, and the readings run at the paper's protocol.
HMAP_V = {v["name"]: v for v in gconf.humanoid_map_variants(config)}
HPROT_V = {v["name"]: v for v in gconf.humanoid_protocol_variants(config)}  # (a sensitivity variant where equal)
HMAP, HPROT = list(HMAP_V), list(HPROT_V)


def protocol_cell(n):
    """A protocol reading's map cell (the same reading, other trials): its behaviours are the reading's."""
    return f"{gconf.HUMANOID_MAP_PREFIX}{HPROT_V[n]['cell']}"


def data_behaviours(variant):
    """A humanoid map cell's behaviours.json in data/."""
    return f"{variant_group(variant)}/behaviours.json"


def get_map_cells():
    """The humanoid map's cells as its table reads them: each cell's variant, summary, curves and behaviours."""
    return [{**HMAP_V[n], "name": HMAP_V[n]["cell"], "summary": variant_summary(n),
             "curves": variant_summary(n).replace("summary.json", "curves.npz"), "behaviours": data_behaviours(n)}
            for n in HMAP]


def get_protocol_readings():
    """The readings run at the paper's protocol, with their map cell's behaviours."""
    return [{**HPROT_V[n], "name": HPROT_V[n]["cell"], "summary": variant_summary(n),
             "behaviours": data_behaviours(protocol_cell(n))} for n in HPROT]


def unit_files(variants):
    """Where each map cell's (or protocol reading's) actor units lie: its cell -> units_{variant}.json.
    The cell is read from the entry itself: a protocol reading may share its name with a sensitivity
    variant, whose VARIANTS entry names no cell."""
    return {v["cell"]: f"{RESULTS}/humanoid_map/units_{v['name']}.json" for v in variants.values()}


# (Built when the Snakefile is read, so that any run of it, a dry run too, meets a bad lookup.)
MAP_UNITS, PROTOCOL_UNITS = unit_files(HMAP_V), unit_files(HPROT_V)


# The humanoid's positive control (rules/positive_control.smk): its readings, seeds and runs.
from gsbfn.pipeline.positive_control import spec as pc_spec  # noqa: E402

try:
    pc_spec.check_readings(config)
except gconf.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

PC = f"{RESULTS}/positive_control"
PC_RUNS = pc_spec.runs(config)  # (learner, reading, seeds) of positive_control.runs
PC_GROUPS = [f"{learner}/{reading}" for learner, reading, _ in PC_RUNS]
# Seconds of one env step of a training job, per learner: PPO 4.1 ms measured over 20k steps on the
# 2-core machine while other jobs held it; SAC (a gradient step per env step) about 15 ms there; ARS
# (no gradient step) as PPO; the open-loop search (cma: the env alone) as ARS. The SLURM profile asks
# for 3x that, plus 10 min.
PC_STEP_SECONDS = {"ppo": 0.005, "sac": 0.02, "ars": 0.005, "cma": 0.005}


def get_pc_run_dirs():
    return [f"{PC}/{learner}/{reading}/seed{s}" for learner, reading, seeds in PC_RUNS for s in seeds]


def get_pc_group_items(learner, reading):
    """A (learner, reading)'s runs and what the reading makes optimal for it, under results/."""
    seeds = next(s for l, r, s in PC_RUNS if (l, r) == (learner, reading))
    return [f"{PC}/{learner}/{reading}/seed{s}" for s in seeds] + [f"{PC}/{learner}/{reading}/behaviours.json"]


def get_pc_runtime(wildcards, learner=None):
    """Minutes a positive-control training job may run (SLURM `runtime`)."""
    learner = learner or wildcards.learner
    steps = pc_spec.env_steps(config, learner)
    return int(10 + 3 * PC_STEP_SECONDS[learner] * steps / 60)


# The ladder (rules/ladder.smk): Gymnasium tasks of rising state dimension.
LADDER = f"{RESULTS}/ladder"
LADDER_RUNGS = [r["env"] for r in config["ladder"]["rungs"]]
LADDER_SEEDS = list(range(config["first_seed"], config["first_seed"] + config["ladder"]["seeds"]))
LADDER_PPO_SEEDS = list(range(config["first_seed"], config["first_seed"] + config["ladder"]["ppo_seeds"]))
# Seconds of one env step of a training job, an upper bound measured on the 2-core machine beside
# other jobs (GSBFN on the MuJoCo rungs: 120-160 us with tens of units; growing with the units);
# the SLURM profile asks for 3x that, plus 10 min.
LADDER_STEP_SECONDS = 0.0005
PPO_STEP_SECONDS = 0.003


def get_rung(env_id):
    return gconf.ladder_rung(config, env_id)


def get_ladder_methods(env_id):
    return gconf.ladder_methods(config, get_rung(env_id))


def get_tuning_run_dirs(env_id, method):
    seeds = config["ladder"]["tuning"]["seeds"]
    return [f"{LADDER}/{env_id}/tuning/{method}/{c['name']}/seed{s}"
            for c in gconf.ladder_cells(config, method) for s in seeds]


def get_ladder_run_dirs(env_id, method):
    seeds = LADDER_PPO_SEEDS if method == "ppo" else gconf.ladder_seeds(config, get_rung(env_id))
    return [f"{LADDER}/{env_id}/{method}/seed{s}" for s in seeds]


def get_ladder_run_files():
    """The evaluation runs, PPO's, and the random and do-nothing policies' returns of every rung."""
    out = []
    for r in LADDER_RUNGS:
        out += [f"{LADDER}/{r}/random.json", f"{LADDER}/{r}/idle.json"]
        for m in get_ladder_methods(r) + ["ppo"]:
            out += [f"{d}/run.json" for d in get_ladder_run_dirs(r, m)]
    return out


def get_ladder_runtime(env_id, budget_key):
    """Minutes a ladder training job may run (SLURM `runtime`)."""
    return int(10 + 3 * LADDER_STEP_SECONDS * get_rung(env_id)[budget_key] / 60)
LADDER_PROJECT = [t for t in config["ladder"]["project_rungs"] if t in TASKS]


# The ablation (rules/ablation.smk): actor trace x horizon x learner on the ladder's chosen cells.
from gsbfn.pipeline.ablation import spec as ab_spec  # noqa: E402

try:
    ab_spec.check(config)
except gconf.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

ABL = f"{RESULTS}/ablation"
ABL_RUNGS = ab_spec.rung_envs(config)
ABL_CELLS = [c["name"] for c in ab_spec.cells(config)]
ABL_HUMANOID = [t["name"] for t in ab_spec.trace_levels(config)] if ab_spec.humanoid_methods(config) else []


def get_ablation_run_dirs(group):
    """An ablation group's runs under results/: a rung's, or the humanoid's ("humanoid")."""
    if group == "humanoid":
        return [f"{ABL}/humanoid/{m}/{c}/seed{s}" for m, c, s in ab_spec.humanoid_runs(config)]
    return [f"{ABL}/{e}/{m}/{c}/seed{s}" for e, m, c, s in ab_spec.rung_runs(config) if e == group]


def get_ablation_groups():
    """The ablation's data groups: one per rung, and one per (method, trace level) of the humanoid,
    so that the humanoid runs of one level (the trace-off level: GSBFN at the paper's protocol under
    the positive control's reading) are packed and recorded whole without the other's."""
    return [f"{DATA}/ablation/{g}" for g in ABL_RUNGS] + [
        f"{DATA}/ablation/humanoid/{m}/{t}" for m in ab_spec.humanoid_methods(config) for t in ABL_HUMANOID]


# Results as data (rules/data.smk): the groups of runs packed into data/, what each report reads.
def notice_for(*kinds):
    """The stale-results notice of a page that reads data of these kinds (rule data_notice; empty
    while their fingerprints hold). A page names only the kinds it reads, so that a report never
    requires (and so trains) the runs of data it does not show."""
    return f"{RESULTS}/notice/{'+'.join(sorted(set(kinds))) or 'none'}.md"


def notice_kinds(name):
    return [] if name == "none" else name.split("+")


# The package's sources, hashed: a param of the current code's fingerprints (and of a page that reads
# no notice), so that an edit recomputes them, and a checkout at another path (other file paths, the
# same bytes) does not.
def sources_sha256():
    h = hashlib.sha256()
    for p in sorted(Path(SRC, "gsbfn").rglob("*")):
        if p.suffix in (".py", ".yaml", ".urdf"):
            h.update(p.relative_to(SRC).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()


SOURCES_SHA256 = sources_sha256()
EXAMPLES = config["examples"]


def notice_of(input):
    """The stale-results notice's text (a rule's `notice` input)."""
    return Path(input.notice).read_text()


def data_of(path):
    """A results path's twin under data/."""
    return f"{DATA}/{os.path.relpath(path, RESULTS)}"


def get_pack_runs(task):
    """A task's runs packed into data/{task}: the main runs, and the maze's grid baseline."""
    return get_run_dirs(task) + (get_baseline_run_dirs() if task == "maze" else [])


def get_pack_json(task):
    """What a task's data hold beside the runs: its configuration (what the figures and reports read
    of it), and the humanoid's behaviours."""
    return [f"{RESULTS}/{task}/config.yaml"] + ([f"{RESULTS}/humanoid/behaviours.json"] if task == "humanoid" else [])


def get_variant_json(variant):
    return [f"{SENS}/{variant}/humanoid/behaviours.json"] if variant in HMAP else []


def get_rung_pack_runs(rung):
    return [d for m in get_ladder_methods(rung) + ["ppo"] for d in get_ladder_run_dirs(rung, m)]


def get_rung_tuning_runs(rung):
    return [d for m in get_ladder_methods(rung) for d in get_tuning_run_dirs(rung, m)]


def get_rung_json(rung):
    return [f"{LADDER}/{rung}/random.json", f"{LADDER}/{rung}/idle.json"] + [
        f"{LADDER}/{rung}/{m}/tuning.json" for m in get_ladder_methods(rung)]


def prefix_of(path, rel):
    """path (a job's file) less its trailing part rel: the results or data folder it lies under."""
    return path[: len(path) - len(rel)].rstrip(os.sep)


def pack_how(run):
    """How pack_run packs one run (its path under results/), as gsbfn.pipeline.data.pack's keyword
    arguments: the maze's main and grid runs with their networks, the humanoid's main runs with
    their drawable motions, a ladder tuning run and an ablation run as their records alone (their
    tables read nothing else, and data/'s budget would not hold the trials of the ablation's rung
    runs), but the ablation's humanoid runs without the actor trace, whose trials the positive
    control's page reads (GSBFN at the protocol, PC_PROTOCOL_GROUPS); any other run (PPO's
    included) whole."""
    src = f"{RESULTS}/{run}"
    tuning = run.startswith("ladder/") and "/tuning/" in run
    whole = tuple(f"{os.path.relpath(g, DATA)}/" for g in PC_PROTOCOL_GROUPS)
    if tuning or (run.startswith("ablation/") and not run.startswith(whole)):
        return {"runs_without_trials": [src]}
    task = Path(run).parts[0]
    return {"runs": [src], "network": task == "maze", "motions": task == "humanoid"}


_DRAWING = threading.Lock()


def drawn(write, *args, **kwargs):
    """write(*args, **kwargs) by a run: job that draws a figure (baseline_table, humanoid_map_table):
    such jobs run in Snakemake's threads (profiles/default: force-use-threads), and pyplot's figures
    and settings are global, so they draw one at a time."""
    with _DRAWING:
        return write(*args, **kwargs)


def pack_here(log, results, data, runs=(), **how):
    """`gsbfn pack` in Snakemake's own process (pack_run, pack_file): a pack is milliseconds of work
    after half a second of a new process's imports, and every run and small result is packed."""
    from gsbfn.pipeline.data import pack

    written = pack(results, data, runs, **how)
    Path(log).write_text("".join(f"packed {p}\n" for p in written))


def data_items(group):
    """What a data group (a task's main runs, a sensitivity variant, a positive-control reading, a
    ladder rung: a folder under data/) holds once complete: its packed runs and small files. Each run
    is packed on its own (the pack_run rule), so a group fills up run by run, across sittings: a run
    already in data/ is never trained again by the targets that read data/ (a missing input of an
    existing output is not remade)."""
    rel = Path(os.path.relpath(group, DATA)).parts
    if rel[0] == "sensitivity":
        paths = get_variant_run_dirs(rel[1]) + get_variant_json(rel[1])
    elif rel[0] == "positive_control":
        paths = get_pc_group_items(rel[1], rel[2])
    elif rel[0] == "ablation":  # a rung, or a (method, trace level) of the humanoid
        paths = [d for d in get_ablation_run_dirs(rel[1]) if os.path.relpath(d, RESULTS).startswith(f"{Path(*rel)}/")]
    elif rel[0] == "ladder":
        paths = get_rung_pack_runs(rel[1]) + get_rung_tuning_runs(rel[1]) + get_rung_json(rel[1])
    else:
        paths = get_pack_runs(rel[0]) + get_pack_json(rel[0])
    return [data_of(p) for p in paths]


def missing_items(group):
    return [p for p in data_items(group) if not os.path.exists(p)]


def is_complete(group):
    return not missing_items(group)


def get_fingerprinted_runs(kind):
    """A kind's main runs (the ladder's evaluation runs for the Gymnasium envs), under results/."""
    if kind == "gym":
        return [d for r in LADDER_RUNGS for m in get_ladder_methods(r) for d in get_ladder_run_dirs(r, m)]
    return get_run_dirs(kind)


def get_fingerprint_inputs(kind):
    """A kind's packed main runs, which recompute its data fingerprint when one is packed again. One
    that data/ holds without results/ behind it is an ancient() input, so that a fresh clone (whose
    checkout may give the packed runs later mtimes than the fingerprint file) computes nothing again."""
    out = []
    for d in get_fingerprinted_runs(kind):
        packed = data_of(d)
        out.append(ancient(packed) if os.path.exists(packed) and not os.path.exists(f"{d}/run.json") else packed)
    return out


def variant_group(name):
    return f"{DATA}/sensitivity/{name}/{VARIANTS[name]['task']}"


# Each report (its files) and the data groups it reads.
PAPER_GROUPS = {
    "main": (get_figures() + get_baseline_outputs() + [f"{REPORT}/README.md"],
             [f"{DATA}/{t}" for t in TASKS] + [variant_group(n) for n in REPORT_VARIANTS]),
    "sensitivity": ([f"{REPORT}/sensitivity.md", f"{FIGURES}/sensitivity.png"],
                    sorted({f"{DATA}/{VARIANTS[n]['task']}" for n in SENSITIVITY}) + [variant_group(n) for n in SENSITIVITY]),
    "claim_map": ([f"{REPORT}/claim_map.md"] + [f"{FIGURES}/{m['figure']}.png" for m in CLAIM_MAPS],
                  [f"{DATA}/{config['claim_map']['task']}"] + [variant_group(n) for n in MAP_CELLS]),
    "humanoid_map": ([f"{REPORT}/humanoid_map.md", f"{FIGURES}/humanoid_map.png"],
                     [f"{DATA}/humanoid"] + [variant_group(n) for n in HMAP]),
    "humanoid_protocol": ([f"{REPORT}/humanoid_protocol.md"],
                          [variant_group(n) for n in HPROT] + [variant_group(protocol_cell(n)) for n in HPROT]),
    "positive_control": ([f"{REPORT}/positive_control.md", f"{FIGURES}/positive_control.png"],
                         [f"{DATA}/positive_control/{g}" for g in PC_GROUPS] + [f"{DATA}/humanoid"]),
    "ladder": ([f"{REPORT}/ladder.md", f"{FIGURES}/ladder.png"],
               [f"{DATA}/ladder/{r}" for r in LADDER_RUNGS] + [f"{DATA}/{t}" for t in LADDER_PROJECT]),
    # (the ladder's rungs too: the learns test and the chosen cells are the ladder's)
    "ablation": ([f"{REPORT}/ablation.md", f"{FIGURES}/ablation.png"],
                 get_ablation_groups() + [f"{DATA}/ladder/{r}" for r in LADDER_RUNGS]),
}


def has_data(name):
    """Whether all the data a report reads are in data/."""
    return all(is_complete(g) for g in PAPER_GROUPS[name][1])


# The kinds of data checked for staleness: the tasks', and the Gymnasium envs' where the ladder's are in data/.
FINGERPRINT_KINDS = list(TASKS) + (["gym"] if has_data("ladder") else [])


def get_paper_outputs():
    """The default report, and every other report whose data are all in data/ (a fresh clone's
    committed ones), with the aggregates they read (missing in a fresh clone, so rebuilt)."""
    out = list(PAPER_GROUPS["main"][0]) + get_result_summaries() + [f"{REPORT}/costs.md"]
    for name, (files, groups) in PAPER_GROUPS.items():
        if name != "main" and has_data(name):
            out += files
    return out


def manifest_differences():
    """One line naming every file of data/ that differs from data/manifest.json (changed, missing, or
    not in it) and how to restore it; '' when they agree or there is no manifest (data/ still filling)."""
    manifest = f"{DATA}/manifest.json"
    if not os.path.exists(manifest):
        return ""
    from gsbfn.pipeline.data import check_manifest

    diff = check_manifest(Path(DATA), Path(manifest))
    if not diff:
        return ""
    kinds = {"changed": [], "missing": [], "not in the manifest": []}
    for line in diff:
        kind, _, path = line.partition(": ")
        kinds[kind].append(f"{DATA}/{path}")
    named = "; ".join(f"{k}: {', '.join(v)}" for k, v in kinds.items() if v)
    return (f"{DATA}/ differs from {manifest}, so no page was rebuilt: {named}. `git checkout -- {DATA}/` restores "
            f"the committed files (and `git clean -n {DATA}/` lists the extra ones); if the change is meant, "
            f"`snakemake -j1 --allowed-rules data_manifest --forcerun data_manifest -- {manifest}` records it")


def get_rebuild_outputs(wildcards):
    """`snakemake paper`'s targets. It stops, before any job, where data/ differs from its manifest
    (naming the files), and where the default report's data are missing (it would train)."""
    differs = manifest_differences()
    if differs:
        raise WorkflowError(differs)
    missing = {g: missing_items(g) for g in PAPER_GROUPS["main"][1]}
    missing = [f"{g} ({len(m)} of its {len(data_items(g))} runs and files)" for g, m in missing.items() if m]
    if missing:
        raise WorkflowError(f"snakemake paper rebuilds from {DATA}/, which lacks {', '.join(missing)}: "
                            "`snakemake -j2 fill_data` trains only what is missing and packs it there")
    return get_paper_outputs() + get_readme_outputs()


def get_readme_outputs():
    """The README's generated blocks, synced from the default report just rebuilt: only where the
    README is beside it (the repository's checkout, not a configuration writing its report elsewhere)."""
    return [f"{RESULTS}/readme.synced"] if REPORT == "paper_report" and os.path.exists("README.md") else []


def get_data_groups():
    """The data groups the default pipeline writes, and any other present in data/ (whole or in part)."""
    groups = set(PAPER_GROUPS["main"][1])
    for name, (_, gs) in PAPER_GROUPS.items():
        groups |= {g for g in gs if os.path.isdir(g)}
    return sorted(groups)


def get_manifest_items():
    """What the manifest records: the default pipeline's data groups whole (`snakemake -j2` packs
    them first), and of any other group what data/ holds of it: a group that fills run by run across
    sittings (the ablation's) is recorded as far as it goes, and writing the manifest trains none of
    the runs it lacks."""
    main = set(PAPER_GROUPS["main"][1])
    return [p for g in get_data_groups() for p in data_items(g) if g in main or os.path.exists(p)]


def get_all_data_groups():
    """Every data group of every report (the fill_data target)."""
    return sorted({g for _, gs in PAPER_GROUPS.values() for g in gs})


def get_example_recordings():
    return [f"{DATA}/recordings/{t}-{EXAMPLES['method']}-seed{EXAMPLES['seed']}.rrd" for t in TASKS]


# The configuration files the training jobs read are functions of config.yaml (and, for a ladder
# rung's selected cell, of the packed tuning records): they are written here, when the Snakefile is
# read, wherever they do not hold their bytes already (an unchanged file keeps its mtime). A fresh
# clone thus has them before any job runs, and no job that remakes one is planned: such a job would
# make every run that reads the file due again, those already packed in data/ with them (Snakemake
# plans the dependants of a job that runs, even those whose results are missing because data/ holds
# them). Their rules (task_config, ...) stay, and remake a file that a job's run deletes.
def write_derived_configs():
    for t in TASKS:
        gconf.write_yaml_if_changed(gconf.task_config(config, t), f"{RESULTS}/{t}/config.yaml")
    for name, v in VARIANTS.items():
        gconf.write_yaml_if_changed(derived_section(gconf.variant_task_config, name), f"{SENS}/{name}/{v['task']}/config.yaml")
    for learner, reading, _ in PC_RUNS:
        gconf.write_yaml_if_changed(pc_spec.run_config(config, reading, learner), f"{PC}/{learner}/{reading}/config.yaml")
    cells = {}  # (a cell's configuration is the same on every rung)
    for rung in LADDER_RUNGS:
        gconf.write_yaml_if_changed(gconf.ladder_rung_config(config, rung), f"{LADDER}/{rung}/config.yaml")
        for m in get_ladder_methods(rung):
            if m not in cells:
                cells[m] = {c["name"]: gconf.ladder_cell_config(config, m, c["name"]) for c in gconf.ladder_cells(config, m)}
            for name, section in cells[m].items():
                gconf.write_yaml_if_changed(section, f"{LADDER}/{rung}/tuning/{m}/{name}/config.yaml")
            packed = [data_of(d) for d in get_tuning_run_dirs(rung, m)]
            if all(os.path.exists(f"{d}/run.json") for d in packed):
                from gsbfn.pipeline.ladder.tuning import write_selection

                write_selection(packed, f"{LADDER}/{rung}/{m}/config.yaml", f"{LADDER}/{rung}/{m}/tuning.json")
    write_ablation_configs()


def write_ablation_configs():
    """The ablation's cells (rules/ablation.smk), as the ladder's: a rung's cell wherever the ladder's
    chosen cell of its learner is known, the humanoid's from config.yaml."""
    for rung in ABL_RUNGS:
        for m in get_ladder_methods(rung):
            chosen = f"{LADDER}/{rung}/{m}/config.yaml"
            if os.path.exists(chosen):
                for c in ABL_CELLS:
                    gconf.write_yaml_if_changed(ab_spec.cell_config(gconf.load_raw(chosen), config, c),
                                                f"{ABL}/{rung}/{m}/{c}/config.yaml")
    for c in ABL_HUMANOID:
        gconf.write_yaml_if_changed(ab_spec.humanoid_config(config, c), f"{ABL}/humanoid/{c}/config.yaml")


write_derived_configs()


# The ladder's page shows the positive control's PPO runs (rules/ladder.smk).
def get_ladder_pc_runs():
    """The positive control's PPO runs of its first reading in data/, when the group is whole (else none)."""
    ppo = [(reading, seeds) for learner, reading, seeds in PC_RUNS if learner == "ppo"]
    if "humanoid" not in LADDER_PROJECT or not ppo:
        return []
    reading, seeds = ppo[0]
    group = f"{DATA}/positive_control/ppo/{reading}"
    return [f"{group}/seed{s}" for s in seeds] if is_complete(group) else []


# costs.md (rules/report.smk).
def get_cost_targets():
    """The targets whose data are all in data/, each with the data groups (PAPER_GROUPS) it trains:
    the default pipeline's, and for every other target those it reads beyond them."""
    main = PAPER_GROUPS["main"][1]
    return [(name, groups if name == "main" else [g for g in groups if g not in main])
            for name, (_, groups) in PAPER_GROUPS.items() if name == "main" or has_data(name)]
