# `snakemake -j2 positive_control`: the humanoid's positive control (src/gsbfn/pipeline/positive_control/):
# PPO and SAC (Stable-Baselines3) and ARS (sb3-contrib) on the GSBFN runs' own environment, one job
# per (learner, reading, seed) of config["positive_control"]["runs"], what each reading makes optimal
# for each learner, then the aggregate and the report. Not part of `snakemake -j2`: it needs the
# optional `control` extra (pip install -e '.[control]'), which the training jobs check.
localrules:
    positive_control_config,


wildcard_constraints:
    reading=r"[a-z0-9][a-z0-9-]*",
    learner=r"ppo|sac|ars",


rule positive_control_config:
    # What one (learner, reading)'s runs depend on (the humanoid env and discount, positive_control
    # with this reading and learner alone): changing another one or the seed count keeps finished runs.
    output:
        f"{PC}/{{learner}}/{{reading}}/config.yaml",
    params:
        section=lambda w: pc_spec.run_config(config, w.reading, w.learner),
    log:
        f"{RESULTS}/logs/positive_control/{{learner}}_{{reading}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule positive_control_behaviours:
    # The returns of sitting, falling at once and the scripted stand-up under the reading, discounted
    # with the learner's own gamma (ARS: undiscounted): what its objective ranks first.
    input:
        config=ancient(f"{PC}/{{learner}}/{{reading}}/config.yaml"),
    output:
        f"{PC}/{{learner}}/{{reading}}/behaviours.json",
    log:
        f"{RESULTS}/logs/positive_control/{{learner}}_{{reading}}_behaviours.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control behaviours --learner {wildcards.learner} --reading {wildcards.reading}"
        " --config {input.config} --out {output} > {log} 2>&1"


rule positive_control_train:
    input:
        config=ancient(f"{PC}/{{learner}}/{{reading}}/config.yaml"),  # (see config_sha256)
    output:
        episodes=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/episodes.csv",
        evaluation=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/evaluation.json",
        trajectory=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/evaluation.npz",
        model=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/model.zip",
        run=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: config_sha256(pc_spec.run_config(config, w.reading, w.learner)),
    threads: 1
    resources:
        runtime=get_pc_runtime,
        mem_mb=1500,
    log:
        f"{RESULTS}/logs/positive_control/{{learner}}_{{reading}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/positive_control/{{learner}}_{{reading}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control train --learner {wildcards.learner} --reading {wildcards.reading}"
        " --seed {wildcards.seed} --config {input.config} --out $(dirname {output.run}) > {log} 2>&1"


rule positive_control_aggregate:
    input:
        data=[p for g in PC_GROUPS for p in data_items(f"{DATA}/positive_control/{g}")],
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
