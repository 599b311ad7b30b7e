# `snakemake -j2 positive_control`: the humanoid's positive control (src/gsbfn/pipeline/positive_control/):
# PPO and SAC (Stable-Baselines3) and ARS (sb3-contrib) on the GSBFN runs' own environment, and the
# open-loop CMA-ES search of the reward alone (cma), one job per (learner, reading, seed) of
# config["positive_control"]["runs"], what each reading makes optimal for each learner, then the
# aggregate and the report. Not part of `snakemake -j2`: it needs the
# optional `control` extra (pip install -e '.[control]'), which the training jobs check.
localrules:
    positive_control_config,


# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    positive_control_aggregate,
    positive_control_gsbfn_protocol,
    positive_control_report,


wildcard_constraints:
    reading=r"[a-z0-9][a-z0-9-]*",
    learner=r"ppo|sac|ars|cma",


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
    wildcard_constraints:
        learner=r"ppo|sac|ars",
    input:
        config=ancient(f"{PC}/{{learner}}/{{reading}}/config.yaml"),  # (see config_sha256)
    output:
        episodes=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/episodes.csv",
        evaluation=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/evaluation.json",
        trajectory=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/evaluation.npz",
        model=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/model.zip",
        run=f"{PC}/{{learner}}/{{reading}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: section_sha256(pc_spec.run_config, w.reading, w.learner),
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


rule positive_control_open_loop:
    # The reward-only check: CMA-ES over an open-loop plan (no policy, so no model.zip: plan.json).
    input:
        config=ancient(f"{PC}/cma/{{reading}}/config.yaml"),  # (see config_sha256)
    output:
        episodes=f"{PC}/cma/{{reading}}/seed{{seed}}/episodes.csv",
        evaluation=f"{PC}/cma/{{reading}}/seed{{seed}}/evaluation.json",
        trajectory=f"{PC}/cma/{{reading}}/seed{{seed}}/evaluation.npz",
        plan=f"{PC}/cma/{{reading}}/seed{{seed}}/plan.json",
        run=f"{PC}/cma/{{reading}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: section_sha256(pc_spec.run_config, w.reading, "cma"),
    threads: 1
    resources:
        runtime=lambda w: get_pc_runtime(w, learner="cma"),
        mem_mb=1000,
    log:
        f"{RESULTS}/logs/positive_control/cma_{{reading}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/positive_control/cma_{{reading}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control train --learner cma --reading {wildcards.reading}"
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
# GSBFN under the controls' own readings: the humanoid map's cells that train it on the same task, where
# their runs are in data/ (reading -> the cell's variant).
PC_MAP_VARIANTS = {r: gconf.HUMANOID_MAP_PREFIX + c for r, c in pc_spec.map_cells(config).items()
                   if any(r == reading for _, reading, _ in PC_RUNS)
                   and is_complete(f"{DATA}/sensitivity/{gconf.HUMANOID_MAP_PREFIX}{c}")}

# GSBFN at the paper's protocol under a control's reading: the ablation's humanoid runs without the
# actor trace (the paper's method; config["ablation"]["humanoid"]), once all of them are in data/.
ABL_TRACE_OFF = next((t["name"] for t in ab_spec.trace_levels(config) if not t["on"]), None)
PC_PROTOCOL_GROUPS = ([f"{DATA}/ablation/humanoid/{m}/{ABL_TRACE_OFF}" for m in ab_spec.humanoid_methods(config)]
                      if ABL_TRACE_OFF else [])
PC_PROTOCOL_READING = config["ablation"]["humanoid"]["reading"]
PC_SHOWS_PROTOCOL = (bool(PC_PROTOCOL_GROUPS) and any(r == PC_PROTOCOL_READING for _, r, _ in PC_RUNS)
                     and all(is_complete(g) for g in PC_PROTOCOL_GROUPS))


rule positive_control_gsbfn_protocol:
    # The ablation's trace-off humanoid runs aggregated as the main runs are (from data/).
    input:
        data=[p for g in PC_PROTOCOL_GROUPS for p in data_items(g)],
    output:
        summary=f"{ABL}/humanoid/{ABL_TRACE_OFF}/summary.json",
        curves=f"{ABL}/humanoid/{ABL_TRACE_OFF}/curves.npz",
    log:
        f"{RESULTS}/logs/positive_control/gsbfn_protocol.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn aggregate --task humanoid --runs {input.data}"
        " --out-summary {output.summary} --out-curves {output.curves} > {log} 2>&1"


rule positive_control_report:
    # The GSBFN main runs' summary is shown beside PPO's where their data are in data/humanoid (it is
    # aggregated from them; without them this target does not train them).
    input:
        summary=f"{PC}/summary.json",
        curves=f"{PC}/curves.npz",
        gsbfn_summary=[f"{RESULTS}/humanoid/summary.json"] if PC_SHOWS_GSBFN else [],
        gsbfn_map=[variant_summary(v) for v in PC_MAP_VARIANTS.values()],
        gsbfn_protocol=rules.positive_control_gsbfn_protocol.output.summary if PC_SHOWS_PROTOCOL else [],
        notice=notice_for(*(["humanoid"] if PC_SHOWS_GSBFN or PC_MAP_VARIANTS or PC_SHOWS_PROTOCOL else [])),
    output:
        table=report(f"{REPORT}/positive_control.md", caption="../report/positive_control.rst",
                     category="Positive control"),
        figure=report(f"{FIGURES}/positive_control.png", caption="../report/positive_control.rst",
                      category="Positive control"),
    params:
        gsbfn=lambda w, input: f"--gsbfn-summary {input.gsbfn_summary}" if input.gsbfn_summary else "",
        gsbfn_map=" ".join(f"--gsbfn-map {r} {v[len(gconf.HUMANOID_MAP_PREFIX):]} {variant_summary(v)}"
                           for r, v in PC_MAP_VARIANTS.items()),
        gsbfn_protocol=lambda w, input: (f"--gsbfn-protocol {PC_PROTOCOL_READING} {input.gsbfn_protocol}"
                                         if input.gsbfn_protocol else ""),
        note=pc_spec.map_protocol_note(config) or "",  # which protocol readings of the map PPO covers
    log:
        f"{RESULTS}/logs/positive_control/report.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn positive-control report --summary {input.summary} --curves {input.curves}"
        " {params.gsbfn} {params.gsbfn_map} {params.gsbfn_protocol} --note {params.note:q} --notice {input.notice}"
        " --out-md {output.table} --out-figure {output.figure} > {log} 2>&1"


rule positive_control:
    # The runs are targets too: with their data, report and figure committed, a fresh clone (no
    # results/) must still train rather than find nothing to do.
    input:
        [f"{d}/run.json" for d in get_pc_run_dirs()],
        rules.positive_control_report.output,
        rules.positive_control_aggregate.output,
