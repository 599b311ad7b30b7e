# `snakemake -j2 ablation`, beyond the paper: the actor trace x the horizon x the learner
# (config["ablation"], src/gsbfn/pipeline/ablation/) on the ladder's chosen cell of each rung and
# learner, and a humanoid reading with and without the trace: paper_report/ablation.md,
# figures/ablation.png. Each run is packed into data/ablation/ (rules/data.smk) as it finishes.
# Not part of `snakemake -j2`: its rungs need the ladder's data and the `mujoco` extra.
localrules:
    ablation_cell_config,
    ablation_config,
    ablation_humanoid_config,


# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    ablation_report,


rule ablation_cell_config:
    # The ladder's chosen cell with the factors laid over it (written when the Snakefile is read
    # wherever the ladder's choice is known: see write_ablation_configs).
    input:
        f"{LADDER}/{{rung}}/{{method}}/config.yaml",
    output:
        f"{ABL}/{{rung}}/{{method}}/{{cell}}/config.yaml",
    log:
        f"{RESULTS}/logs/ablation/{{rung}}_{{method}}_{{cell}}_config.log",
    run:
        gconf.write_yaml(ab_spec.cell_config(gconf.load_raw(input[0]), config, wildcards.cell), output[0])


use rule ladder_train as ablation_train with:
    # No hash param, as the ladder's evaluation runs (the chosen cell is known only once the tuning
    # runs are): the report checks that every run ran its rung's chosen cell.
    input:
        config=ancient(f"{ABL}/{{rung}}/{{method}}/{{cell}}/config.yaml"),
    output:
        trials=f"{ABL}/{{rung}}/{{method}}/{{cell}}/seed{{seed}}/trials.csv",
        network=f"{ABL}/{{rung}}/{{method}}/{{cell}}/seed{{seed}}/network.npz",
        motions=f"{ABL}/{{rung}}/{{method}}/{{cell}}/seed{{seed}}/motions.npz",
        recording=f"{ABL}/{{rung}}/{{method}}/{{cell}}/seed{{seed}}/recording.rrd",
        run=f"{ABL}/{{rung}}/{{method}}/{{cell}}/seed{{seed}}/run.json",
    log:
        f"{RESULTS}/logs/ablation/train/{{rung}}_{{method}}_{{cell}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ablation/train/{{rung}}_{{method}}_{{cell}}_seed{{seed}}.tsv"


rule ablation_humanoid_config:
    output:
        f"{ABL}/humanoid/{{cell}}/config.yaml",
    params:
        section=lambda w: ab_spec.humanoid_config(config, w.cell),
    log:
        f"{RESULTS}/logs/ablation/humanoid_{{cell}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule ablation_humanoid_train:
    input:
        config=ancient(f"{ABL}/humanoid/{{cell}}/config.yaml"),  # (see config_sha256)
    output:
        trials=f"{ABL}/humanoid/{{method}}/{{cell}}/seed{{seed}}/trials.csv",
        network=f"{ABL}/humanoid/{{method}}/{{cell}}/seed{{seed}}/network.npz",
        motions=f"{ABL}/humanoid/{{method}}/{{cell}}/seed{{seed}}/motions.npz",
        recording=f"{ABL}/humanoid/{{method}}/{{cell}}/seed{{seed}}/recording.rrd",
        run=f"{ABL}/humanoid/{{method}}/{{cell}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: section_sha256(ab_spec.humanoid_config, w.cell),
    resources:
        runtime=int(10 + 3 * TRIAL_SECONDS["humanoid"] * config["humanoid"]["trials"] / 60),
        mem_mb=1000,
    log:
        f"{RESULTS}/logs/ablation/train/humanoid_{{method}}_{{cell}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ablation/train/humanoid_{{method}}_{{cell}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn train --task humanoid --method {wildcards.method} --seed {wildcards.seed}"
        " --config {input.config} --quiet --out $(dirname {output.run}) > {log} 2>&1"


rule ablation_config:
    # What the report reads of the configuration: which rungs, learners, cells and seeds to expect.
    output:
        f"{ABL}/config.yaml",
    params:
        section=lambda w: {k: config[k] for k in ("first_seed", "ladder", "ablation", "positive_control")},
    log:
        f"{RESULTS}/logs/ablation/config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule ablation_report:
    # From the packed runs in data/ablation, and the ladder's summary: its learns test, its chosen cells.
    input:
        config=f"{ABL}/config.yaml",
        ladder=f"{LADDER}/summary.json",
        data=[p for g in get_ablation_groups() for p in data_items(g)],
        notice=notice_for("gym", *(["humanoid"] if ABL_HUMANOID else [])),
    output:
        table=report(f"{REPORT}/ablation.md", caption="../report/ablation.rst", category="Ablation"),
        figure=report(f"{FIGURES}/ablation.png", caption="../report/ablation.rst", category="Ablation"),
        summary=f"{ABL}/summary.json",  # (what it found: the headline's and ladder.md's sentence)
    params:
        root=lambda w, input: str(Path(input.data[0]).parents[3]),  # (data/ablation/{rung}/{method}/{cell}/seed{N})
    log:
        f"{RESULTS}/logs/ablation/report.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn ablation report --config {input.config} --ladder {input.ladder} --root {params.root}"
        " --notice {input.notice} --out-md {output.table} --out-figure {output.figure}"
        " --out-summary {output.summary} > {log} 2>&1"


rule ablation:
    # The runs are targets too (a fresh clone has their data but no results/).
    input:
        [f"{d}/run.json" for g in ABL_RUNGS + (["humanoid"] if ABL_HUMANOID else []) for d in get_ablation_run_dirs(g)],
        rules.ablation_report.output,
