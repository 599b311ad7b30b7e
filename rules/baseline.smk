# The fixed-grid baseline (method "grid": src/gsbfn/learner/grid.py, the report's part in
# src/gsbfn/pipeline/baseline.py): the maze trained with units on a covering grid, on the main
# runs' seeds by the main `train` rule (results/maze/grid/seed{N}), aggregated apart from the
# main runs, and set beside A-GSBFN and AE-GSBFN, with the count an 8-D grid of the same
# resolution would need for the humanoid. Part of `snakemake -j2`.
localrules:
    report_config,


# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    aggregate_baseline,
    baseline_table,


rule report_config:
    # What the report and the baseline table read beyond the tasks' sections.
    output:
        f"{RESULTS}/report_config.yaml",
    params:
        section={"baseline": config["baseline"], "sensitivity": config["sensitivity"],
                 "humanoid": {"network": config["humanoid"]["network"]}, "ladder": config["ladder"]},
    log:
        f"{RESULTS}/logs/report_config.log",
    run:
        gconf.write_yaml(params.section, output[0])


use rule aggregate as aggregate_baseline with:
    input:
        data=data_items(f"{DATA}/maze"),
    output:
        summary=f"{BASELINE}/{{task}}/summary.json",
        curves=f"{BASELINE}/{{task}}/curves.npz",
    params:
        runs=[data_of(d) for d in get_baseline_run_dirs()],
    log:
        f"{RESULTS}/logs/aggregate_baseline_{{task}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate_baseline_{{task}}.tsv"


rule baseline_table:
    input:
        data=data_items(f"{DATA}/maze"),  # (its config.yaml)
        config=f"{RESULTS}/report_config.yaml",
        main=f"{RESULTS}/maze/summary.json",
        grid=f"{BASELINE}/maze/summary.json",
        notice=notice_for("maze"),
    output:
        table=report(f"{REPORT}/baseline.md", caption="../report/baseline.rst", category="Baseline"),
        figure=report(f"{FIGURES}/baseline.png", caption="../report/baseline.rst", category="Baseline"),
    log:
        f"{RESULTS}/logs/baseline_table.log",
    run:
        from gsbfn.pipeline.baseline import write_baseline
        drawn(write_baseline, gconf.load_many([f"{DATA}/maze/config.yaml", input.config]), input.main, input.grid,
              output.table, output.figure, notice=notice_of(input))


rule baseline:
    input:
        rules.baseline_table.output,
