# Shared helpers: the validated configuration, paths, and the list of final outputs.
import os
import shlex
import sys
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
    # The aggregated results are targets too: the figures and the report are committed, so in a
    # fresh clone (no results/) only these missing files make `snakemake -j2` retrain and redraw.
    return (get_figures() + get_baseline_outputs() + [f"{REPORT}/README.md"]
            + get_result_summaries())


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
HMAP = [v["name"] for v in gconf.humanoid_map_variants(config)]
HPROT_V = {v["name"]: v for v in gconf.humanoid_protocol_variants(config)}  # (a sensitivity variant where equal)
HPROT = list(HPROT_V)


def protocol_behaviours(n):
    """A protocol reading's behaviours: those of its map cell (the same reading, other trials)."""
    return f"{SENS}/{gconf.HUMANOID_MAP_PREFIX}{HPROT_V[n]['cell']}/humanoid/behaviours.json"


# The humanoid's positive control (rules/positive_control.smk): its readings, seeds and runs.
from gsbfn.pipeline.positive_control import spec as pc_spec  # noqa: E402

try:
    pc_spec.check_readings(config)
except gconf.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

PC = f"{RESULTS}/positive_control"
PC_READINGS = pc_spec.reading_names(config)
PC_SEEDS = list(range(config["first_seed"], config["first_seed"] + config["positive_control"]["seeds"]))
# Seconds of one env step of a training job: 4.1 ms measured over 20k steps on the 2-core machine
# while other jobs held it (README, Positive control); the SLURM profile asks for 3x that, plus 10 min.
PC_STEP_SECONDS = 0.005


def get_pc_run_dirs():
    return [f"{PC}/{r}/seed{s}" for r in PC_READINGS for s in PC_SEEDS]


def get_pc_runtime(wildcards):
    """Minutes a positive-control training job may run (SLURM `runtime`)."""
    return int(10 + 3 * PC_STEP_SECONDS * config["positive_control"]["env_steps"] / 60)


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
    seeds = LADDER_PPO_SEEDS if method == "ppo" else LADDER_SEEDS
    return [f"{LADDER}/{env_id}/{method}/seed{s}" for s in seeds]


def get_ladder_run_files():
    """The evaluation runs, PPO's and the random policy's returns of every rung."""
    out = []
    for r in LADDER_RUNGS:
        out.append(f"{LADDER}/{r}/random.json")
        for m in get_ladder_methods(r) + ["ppo"]:
            out += [f"{d}/run.json" for d in get_ladder_run_dirs(r, m)]
    return out


def get_ladder_runtime(env_id, budget_key):
    """Minutes a ladder training job may run (SLURM `runtime`)."""
    return int(10 + 3 * LADDER_STEP_SECONDS * get_rung(env_id)[budget_key] / 60)
LADDER_PROJECT = [t for t in config["ladder"]["project_rungs"] if t in TASKS]
