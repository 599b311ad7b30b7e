rule aggregate:
    input:
        runs=lambda w: [f"{d}/run.json" for d in get_run_dirs(w.task)],
        trials=lambda w: [f"{d}/trials.csv" for d in get_run_dirs(w.task)],
    output:
        summary=f"{RESULTS}/{{task}}/summary.json",
        curves=f"{RESULTS}/{{task}}/curves.npz",
    params:
        runs=lambda w: get_run_dirs(w.task),
    log:
        f"{RESULTS}/logs/aggregate_{{task}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate_{{task}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn aggregate --task {wildcards.task} --runs {params.runs}"
        " --out-summary {output.summary} --out-curves {output.curves} > {log} 2>&1"
