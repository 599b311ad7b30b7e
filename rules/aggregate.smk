# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    aggregate,


rule aggregate:
    # From the packed runs in data/ (rules/data.smk), never from results/.
    input:
        data=lambda w: data_items(f"{DATA}/{w.task}"),
    output:
        summary=f"{RESULTS}/{{task}}/summary.json",
        curves=f"{RESULTS}/{{task}}/curves.npz",
    params:
        runs=lambda w: [data_of(d) for d in get_run_dirs(w.task)],
    log:
        f"{RESULTS}/logs/aggregate_{{task}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate_{{task}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn aggregate --task {wildcards.task} --runs {params.runs}"
        " --out-summary {output.summary} --out-curves {output.curves} > {log} 2>&1"
