# `snakemake -j2 sensitivity`: every variant of config["sensitivity"]["variants"] trained on the
# same seeds as the main runs, aggregated, and compared with the main runs.
localrules:
    variant_config,


# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    aggregate_variant,
    sensitivity_table,
    claim_map_table,


rule variant_config:
    output:
        f"{SENS}/{{variant}}/{{task}}/config.yaml",
    params:
        section=lambda w: derived_section(gconf.variant_task_config, w.variant),
    log:
        f"{RESULTS}/logs/sensitivity/{{variant}}_{{task}}_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


use rule train as train_variant with:
    input:
        config=ancient(f"{SENS}/{{variant}}/{{task}}/config.yaml"),
    params:
        config_sha256=lambda w: section_sha256(gconf.variant_task_config, w.variant),
    output:
        trials=f"{SENS}/{{variant}}/{{task}}/{{method}}/seed{{seed}}/trials.csv",
        network=f"{SENS}/{{variant}}/{{task}}/{{method}}/seed{{seed}}/network.npz",
        motions=f"{SENS}/{{variant}}/{{task}}/{{method}}/seed{{seed}}/motions.npz",
        recording=f"{SENS}/{{variant}}/{{task}}/{{method}}/seed{{seed}}/recording.rrd",
        run=f"{SENS}/{{variant}}/{{task}}/{{method}}/seed{{seed}}/run.json",
    log:
        f"{RESULTS}/logs/sensitivity/{{variant}}_{{task}}_{{method}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sensitivity/{{variant}}_{{task}}_{{method}}_seed{{seed}}.tsv"


use rule aggregate as aggregate_variant with:
    input:
        data=lambda w: data_items(f"{DATA}/sensitivity/{w.variant}/{w.task}"),
    output:
        summary=f"{SENS}/{{variant}}/{{task}}/summary.json",
        curves=f"{SENS}/{{variant}}/{{task}}/curves.npz",
    params:
        runs=lambda w: [data_of(d) for d in get_variant_run_dirs(w.variant)],
    log:
        f"{RESULTS}/logs/sensitivity/aggregate_{{variant}}_{{task}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sensitivity/aggregate_{{variant}}_{{task}}.tsv"


rule sensitivity_table:
    input:
        base=sorted({f"{RESULTS}/{VARIANTS[n]['task']}/summary.json" for n in SENSITIVITY}),
        variants=[variant_summary(n) for n in SENSITIVITY],
        notice=notice_for(*(VARIANTS[n]["task"] for n in SENSITIVITY)),
    output:
        table=report(f"{REPORT}/sensitivity.md", caption="../report/sensitivity.rst", category="Sensitivity"),
        figure=report(f"{FIGURES}/sensitivity.png", caption="../report/sensitivity.rst", category="Sensitivity"),
    log:
        f"{RESULTS}/logs/sensitivity/table.log",
    run:
        from gsbfn.pipeline.sensitivity import write_sensitivity

        base = {Path(p).parent.name: p for p in input.base}
        variants = [(n, VARIANTS[n]["task"], VARIANTS[n].get("about", ""), variant_summary(n)) for n in SENSITIVITY]
        write_sensitivity(base, variants, output.table, output.figure, notice=notice_of(input))


rule sensitivity:
    # The runs are targets too (a fresh clone has their data but no results/).
    input:
        [f"{d}/run.json" for n in SENSITIVITY for d in get_variant_run_dirs(n)],
        rules.sensitivity_table.output,


rule claim_map_table:
    input:
        base=f"{RESULTS}/{config['claim_map']['task']}/summary.json",
        cells=[variant_summary(n) for n in MAP_CELLS],
        notice=notice_for(config["claim_map"]["task"]),
    output:
        table=report(f"{REPORT}/claim_map.md", caption="../report/claim_map.rst", category="Sensitivity"),
        figures=[report(f"{FIGURES}/{m['figure']}.png", caption="../report/claim_map.rst", category="Sensitivity")
                 for m in CLAIM_MAPS],
    log:
        f"{RESULTS}/logs/sensitivity/claim_map.log",
    run:
        from gsbfn.pipeline.sensitivity import write_claim_map

        write_claim_map(CLAIM_MAPS, lambda v: input.base if v is None else variant_summary(v["name"]),
                        output.table, output.figures, notice=notice_of(input))


rule claim_map:
    input:
        [f"{d}/run.json" for n in MAP_CELLS for d in get_variant_run_dirs(n)],
        rules.claim_map_table.output,
