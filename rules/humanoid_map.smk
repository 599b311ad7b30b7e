# `snakemake -j2 humanoid_map`: the humanoid under other readings of Sec. 4.2. Each cell of
# config["humanoid_map"]["cells"] is a variant (trained by rules/sensitivity.smk's train_variant on
# the map's own seeds and trial count). `snakemake -j2 humanoid_protocol`: the cells of
# humanoid_map.protocol at the paper's protocol, every humanoid claim re-tested there. Every
# reading's behaviours (the returns of sitting, falling and the scripted stand-up) are computed
# beside its runs.
# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    units,
    humanoid_map_table,
    humanoid_protocol_table,


rule behaviours:
    input:
        config=ancient(f"{SENS}/{{variant}}/humanoid/config.yaml"),  # (see config_sha256)
    output:
        f"{SENS}/{{variant}}/humanoid/behaviours.json",
    params:
        config_sha256=lambda w: section_sha256(gconf.variant_task_config, w.variant),
    log:
        f"{RESULTS}/logs/humanoid_map/behaviours_{{variant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/humanoid_map/behaviours_{{variant}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn behaviours --config {input.config} --out {output} > {log} 2>&1"


use rule behaviours as behaviours_main with:
    input:
        config=ancient(f"{RESULTS}/humanoid/config.yaml"),
    output:
        f"{RESULTS}/humanoid/behaviours.json",
    params:
        config_sha256=section_sha256(gconf.task_config, "humanoid") if "humanoid" in TASKS else "",
    log:
        f"{RESULTS}/logs/humanoid_map/behaviours_main.log",
    benchmark:
        f"{RESULTS}/benchmarks/humanoid_map/behaviours_main.tsv"


rule units:
    # Where the actor's units lie and which trials allocated them (a map cell's runs, or a protocol reading's).
    input:
        data=lambda w: data_items(variant_group(w.which)),
    output:
        f"{RESULTS}/humanoid_map/units_{{which}}.json",
    wildcard_constraints:
        which="|".join(HMAP + HPROT),
    params:
        runs=lambda w: [data_of(d) for d in get_variant_run_dirs(w.which)],
    log:
        f"{RESULTS}/logs/humanoid_map/units_{{which}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn units --runs {params.runs} --out {output} > {log} 2>&1"


rule humanoid_map_table:
    input:
        main=f"{DATA}/humanoid/behaviours.json",
        summaries=[variant_summary(n) for n in HMAP],
        data=[p for n in HMAP for p in data_items(variant_group(n))],  # (their behaviours.json)
        units=list(MAP_UNITS.values()),
        notice=notice_for("humanoid"),
    output:
        table=report(f"{REPORT}/humanoid_map.md", caption="../report/humanoid_map.rst", category="Humanoid map"),
        figure=report(f"{FIGURES}/humanoid_map.png", caption="../report/humanoid_map.rst", category="Humanoid map"),
    log:
        f"{RESULTS}/logs/humanoid_map/table.log",
    run:
        from gsbfn.pipeline.humanoid_map import write_humanoid_map
        drawn(write_humanoid_map, config, get_map_cells(), f"{DATA}/humanoid/behaviours.json", output.table,
              output.figure, MAP_UNITS, notice=notice_of(input))


rule humanoid_map:
    # The runs are targets too (a fresh clone has their data but no results/).
    input:
        [f"{d}/run.json" for n in HMAP for d in get_variant_run_dirs(n)],
        rules.humanoid_map_table.output,


rule humanoid_protocol_table:
    input:
        summaries=[variant_summary(n) for n in HPROT],
        data=[p for n in HPROT for p in data_items(variant_group(protocol_cell(n)))],  # (the map cells' behaviours.json)
        units=list(PROTOCOL_UNITS.values()),
        notice=notice_for("humanoid"),
    output:
        report(f"{REPORT}/humanoid_protocol.md", caption="../report/humanoid_map.rst", category="Humanoid map"),
    log:
        f"{RESULTS}/logs/humanoid_map/protocol_table.log",
    run:
        from gsbfn.pipeline.humanoid_map import write_humanoid_protocol
        write_humanoid_protocol(config, get_protocol_readings(), output[0], PROTOCOL_UNITS, notice=notice_of(input))


rule humanoid_protocol:
    input:
        [f"{d}/run.json" for n in HPROT for d in get_variant_run_dirs(n)],
        rules.humanoid_protocol_table.output,
