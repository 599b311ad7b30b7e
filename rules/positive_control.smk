# `snakemake -j2 positive_control`: the humanoid's positive control (src/gsbfn/pipeline/positive_control/):
# Stable-Baselines3's PPO on the GSBFN runs' own environment, one job per (reading, seed) of
# config["positive_control"], then the aggregate and the report. Not part of `snakemake -j2`: it
# needs the optional `control` extra (pip install -e '.[control]'), which the training jobs check.
localrules:
    positive_control_config,


wildcard_constraints:
    reading=r"[a-z0-9][a-z0-9-]*",


rule positive_control_config:
    # What one reading's runs depend on (the humanoid env and discount, positive_control with
    # this reading alone): changing another reading or the seed count keeps finished runs.
    output:
        f"{PC}/{{reading}}/config.yaml",
    params:
        section=lambda w: pc_spec.run_config(config, w.reading),
    log:
        f"{RESULTS}/logs/positive_control/{{reading}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule positive_control_train:
    input:
        config=ancient(f"{PC}/{{reading}}/config.yaml"),  # (see config_sha256)
    output:
        episodes=f"{PC}/{{reading}}/seed{{seed}}/episodes.csv",
        evaluation=f"{PC}/{{reading}}/seed{{seed}}/evaluation.json",
        trajectory=f"{PC}/{{reading}}/seed{{seed}}/evaluation.npz",
        model=f"{PC}/{{reading}}/seed{{seed}}/model.zip",
        vecnormalize=f"{PC}/{{reading}}/seed{{seed}}/vecnormalize.pkl",
        run=f"{PC}/{{reading}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: config_sha256(pc_spec.run_config(config, w.reading)),
    threads: 1
    resources:
        runtime=get_pc_runtime,
        mem_mb=1500,
    log:
        f"{RESULTS}/logs/positive_control/{{reading}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/positive_control/{{reading}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control train --reading {wildcards.reading} --seed {wildcards.seed}"
        " --config {input.config} --out $(dirname {output.run}) > {log} 2>&1"


rule positive_control_aggregate:
    input:
        data=[p for r in PC_READINGS for p in data_items(f"{DATA}/positive_control/{r}")],
    output:
        summary=f"{PC}/summary.json",
        curves=f"{PC}/curves.npz",
    params:
        runs=[data_of(d) for d in get_pc_run_dirs()],
    log:
        f"{RESULTS}/logs/positive_control/aggregate.log",
    benchmark:
        f"{RESULTS}/benchmarks/positive_control/aggregate.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control aggregate --runs {params.runs}"
        " --out-summary {output.summary} --out-curves {output.curves} > {log} 2>&1"


PC_SHOWS_GSBFN = is_complete(f"{DATA}/humanoid")


rule positive_control_report:
    # The GSBFN main runs' summary is shown beside PPO's where their data are in data/humanoid (it is
    # aggregated from them; without them this target does not train them).
    input:
        summary=f"{PC}/summary.json",
        curves=f"{PC}/curves.npz",
        gsbfn_summary=[f"{RESULTS}/humanoid/summary.json"] if PC_SHOWS_GSBFN else [],
        notice=notice_for(*(["humanoid"] if PC_SHOWS_GSBFN else [])),
    output:
        table=report(f"{REPORT}/positive_control.md", caption="../report/positive_control.rst",
                     category="Positive control"),
        figure=report(f"{FIGURES}/positive_control.png", caption="../report/positive_control.rst",
                      category="Positive control"),
    params:
        gsbfn=lambda w, input: f"--gsbfn-summary {input.gsbfn_summary}" if input.gsbfn_summary else "",
        note=pc_spec.map_protocol_note(config) or "",  # which protocol readings of the map PPO covers
    log:
        f"{RESULTS}/logs/positive_control/report.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control report --summary {input.summary} --curves {input.curves}"
        " {params.gsbfn} --note {params.note:q} --notice {input.notice} --out-md {output.table}"
        " --out-figure {output.figure} > {log} 2>&1"


rule positive_control:
    # The runs are targets too: with their data, report and figure committed, a fresh clone (no
    # results/) must still train rather than find nothing to do.
    input:
        [f"{d}/run.json" for d in get_pc_run_dirs()],
        rules.positive_control_report.output,
        rules.positive_control_aggregate.output,
