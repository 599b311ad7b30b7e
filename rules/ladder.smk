# `snakemake -j2 ladder`: A-GSBFN, AE-GSBFN (and the fixed grid on small states) on Gymnasium's
# continuous-control tasks of rising state dimension (config["ladder"]), beside published scores
# and our own PPO: paper_report/ladder.md, figures/ladder.png. Per rung: the random policy's
# returns; the tuning grid on the tuning seeds; each method's best cell; that cell on the
# evaluation seeds; PPO. Not part of `snakemake -j2`: its MuJoCo rungs need the `mujoco` extra
# and PPO the `control` extra (requirements/ladder.txt installs both).
localrules:
    ladder_cell_config,
    ladder_rung_config,


# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    ladder_select,
    ladder_aggregate,
    ladder_report,


wildcard_constraints:
    rung="|".join(LADDER_RUNGS) if LADDER_RUNGS else "$^",
    cell=r"[a-z0-9][a-z0-9-]*",


rule ladder_cell_config:
    # ladder.learner with one tuning cell laid over it: the cell's runs depend on this file alone.
    output:
        f"{LADDER}/{{rung}}/tuning/{{method}}/{{cell}}/config.yaml",
    params:
        section=lambda w: gconf.ladder_cell_config(config, w.method, w.cell),
    log:
        f"{RESULTS}/logs/ladder/{{rung}}_{{method}}_{{cell}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule ladder_tune:
    input:
        config=ancient(f"{LADDER}/{{rung}}/tuning/{{method}}/{{cell}}/config.yaml"),  # (see config_sha256)
    output:
        trials=f"{LADDER}/{{rung}}/tuning/{{method}}/{{cell}}/seed{{seed}}/trials.csv",
        run=f"{LADDER}/{{rung}}/tuning/{{method}}/{{cell}}/seed{{seed}}/run.json",
    params:
        steps=lambda w: get_rung(w.rung)["tuning_budget"],
        config_sha256=lambda w: section_sha256(gconf.ladder_cell_config, w.method, w.cell),
    resources:
        runtime=lambda w: get_ladder_runtime(w.rung, "tuning_budget"),
        mem_mb=1000,
    log:
        f"{RESULTS}/logs/ladder/tune/{{rung}}_{{method}}_{{cell}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder/tune/{{rung}}_{{method}}_{{cell}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn train --env {wildcards.rung} --method {wildcards.method} --seed {wildcards.seed}"
        " --env-steps {params.steps} --config {input.config} --no-record --quiet"
        " --out $(dirname {output.run}) > {log} 2>&1"


rule ladder_select:
    # Each method's cell with the best mean final return over the tuning seeds, read from their
    # packed records in data/ (a later sitting trains the evaluation runs without the tuning's results/).
    input:
        runs=lambda w: [data_of(d) for d in get_tuning_run_dirs(w.rung, w.method)],
    output:
        config=f"{LADDER}/{{rung}}/{{method}}/config.yaml",
        table=f"{LADDER}/{{rung}}/{{method}}/tuning.json",
    params:
        runs=lambda w: [data_of(d) for d in get_tuning_run_dirs(w.rung, w.method)],
    log:
        f"{RESULTS}/logs/ladder/select_{{rung}}_{{method}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder select --runs {params.runs} --out-config {output.config}"
        " --out-table {output.table} > {log} 2>&1"


rule ladder_train:
    # The selected cell's configuration: ancient() as the others (config_sha256), without a hash
    # param, since the cell is known only once the tuning runs are; the ladder's aggregate checks
    # that every evaluation run ran the cell its rung's packed tuning records select.
    input:
        config=ancient(f"{LADDER}/{{rung}}/{{method}}/config.yaml"),
    output:
        trials=f"{LADDER}/{{rung}}/{{method}}/seed{{seed}}/trials.csv",
        network=f"{LADDER}/{{rung}}/{{method}}/seed{{seed}}/network.npz",
        motions=f"{LADDER}/{{rung}}/{{method}}/seed{{seed}}/motions.npz",
        recording=f"{LADDER}/{{rung}}/{{method}}/seed{{seed}}/recording.rrd",
        run=f"{LADDER}/{{rung}}/{{method}}/seed{{seed}}/run.json",
    params:
        steps=lambda w: get_rung(w.rung)["budget"],
    resources:
        runtime=lambda w: get_ladder_runtime(w.rung, "budget"),
        mem_mb=1000,
    log:
        f"{RESULTS}/logs/ladder/train/{{rung}}_{{method}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder/train/{{rung}}_{{method}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn train --env {wildcards.rung} --method {wildcards.method} --seed {wildcards.seed}"
        " --env-steps {params.steps} --config {input.config} --quiet"
        " --out $(dirname {output.run}) > {log} 2>&1"


rule ladder_random:
    # The random policy's returns on the evaluation's episodes: what "learns" is measured against.
    input:
        config=ancient(f"{LADDER}/{{rung}}/config.yaml"),
    params:
        config_sha256=lambda w: section_sha256(gconf.ladder_rung_config, w.rung),
    output:
        f"{LADDER}/{{rung}}/random.json",
    log:
        f"{RESULTS}/logs/ladder/random_{{rung}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder random --env {wildcards.rung} --config {input.config} --out {output} > {log} 2>&1"


rule ladder_idle:
    # The do-nothing policy's returns (the action box's centre) on the evaluation's episodes: "learns"
    # is measured against the better of it and the random policy.
    input:
        config=ancient(f"{LADDER}/{{rung}}/config.yaml"),
    params:
        config_sha256=lambda w: section_sha256(gconf.ladder_rung_config, w.rung),
    output:
        f"{LADDER}/{{rung}}/idle.json",
    log:
        f"{RESULTS}/logs/ladder/idle_{{rung}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder idle --env {wildcards.rung} --config {input.config} --out {output} > {log} 2>&1"


rule ladder_rung_config:
    # The rung and the evaluation settings: its PPO runs and random policy depend on this file alone.
    output:
        f"{LADDER}/{{rung}}/config.yaml",
    params:
        section=lambda w: gconf.ladder_rung_config(config, w.rung),
    log:
        f"{RESULTS}/logs/ladder/{{rung}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule ladder_ppo:
    input:
        config=ancient(f"{LADDER}/{{rung}}/config.yaml"),  # (see config_sha256)
    params:
        config_sha256=lambda w: section_sha256(gconf.ladder_rung_config, w.rung),
    output:
        episodes=f"{LADDER}/{{rung}}/ppo/seed{{seed}}/episodes.csv",
        evaluation=f"{LADDER}/{{rung}}/ppo/seed{{seed}}/evaluation.json",
        run=f"{LADDER}/{{rung}}/ppo/seed{{seed}}/run.json",
    threads: 1
    resources:
        runtime=lambda w: int(10 + 3 * PPO_STEP_SECONDS * get_rung(w.rung)["budget"] / 60),
        mem_mb=1500,
    log:
        f"{RESULTS}/logs/ladder/ppo/{{rung}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder/ppo/{{rung}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder ppo --env {wildcards.rung} --seed {wildcards.seed} --config {input.config}"
        " --out $(dirname {output.run}) > {log} 2>&1"


rule ladder_tuning:
    # The tuning runs alone (each method's selection follows from them).
    input:
        [f"{d}/run.json" for r in LADDER_RUNGS for m in get_ladder_methods(r) for d in get_tuning_run_dirs(r, m)],


rule ladder_runs:
    # Every run of the ladder: tuning, evaluation, PPO and the random policy.
    input:
        rules.ladder_tuning.input,
        get_ladder_run_files(),


rule ladder_config:
    # The ladder section: the aggregate reads which rungs, methods and seeds to expect.
    output:
        f"{LADDER}/config.yaml",
    params:
        section=lambda w: {"first_seed": config["first_seed"], "ladder": config["ladder"]},
    log:
        f"{RESULTS}/logs/ladder/config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule ladder_aggregate:
    # From the packed rungs in data/ladder (rules/data.smk).
    input:
        config=f"{LADDER}/config.yaml",
        data=[p for r in LADDER_RUNGS for p in data_items(f"{DATA}/ladder/{r}")],
    output:
        summary=f"{LADDER}/summary.json",
        curves=f"{LADDER}/curves.npz",
    params:
        root=lambda w, input: str(Path(input.data[0]).parents[2]),  # (data/ladder/{rung}/{method}/seed{N})
    log:
        f"{RESULTS}/logs/ladder/aggregate.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder/aggregate.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder aggregate --config {input.config} --root {params.root}"
        " --out-summary {output.summary} --out-curves {output.curves} > {log} 2>&1"


rule ladder_report:
    input:
        summary=f"{LADDER}/summary.json",
        curves=f"{LADDER}/curves.npz",
        project=[f"{RESULTS}/{t}/summary.json" for t in LADDER_PROJECT],
        notice=notice_for("gym", *LADDER_PROJECT),
        # The positive control's PPO runs on the humanoid, where data/ holds them (what "In short" says of them).
        positive_control=get_ladder_pc_runs(),
        # What the ablation (beyond the paper) found, where its data are in data/.
        ablation=[f"{ABL}/summary.json"] if has_data("ablation") else [],
    output:
        table=report(f"{REPORT}/ladder.md", caption="../report/ladder.rst", category="Ladder"),
        figure=report(f"{FIGURES}/ladder.png", caption="../report/ladder.rst", category="Ladder"),
    params:
        project=" ".join(f"--project {t} {RESULTS}/{t}/summary.json" for t in LADDER_PROJECT),
        positive_control=lambda w, input: f"--positive-control {' '.join(input.positive_control)}"
        if input.positive_control else "",
        ablation=lambda w, input: f"--ablation {input.ablation}" if input.ablation else "",
    log:
        f"{RESULTS}/logs/ladder/report.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ladder report --summary {input.summary} --curves {input.curves} {params.project}"
        " --notice {input.notice} {params.positive_control} {params.ablation}"
        " --out-md {output.table} --out-figure {output.figure} > {log} 2>&1"


rule ladder:
    # The runs are targets too: with their data, report and figure committed, a fresh clone (no
    # results/) must still train rather than find nothing to do.
    input:
        rules.ladder_runs.input,
        rules.ladder_report.output,
        rules.ladder_aggregate.output,
