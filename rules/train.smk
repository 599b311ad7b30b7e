localrules:
    task_config,


rule task_config:
    # The resolved configuration of one task: its runs depend on this file, so changing a
    # task's parameters retrains that task only (seed counts and paths are not in it).
    output:
        f"{RESULTS}/{{task}}/config.yaml",
    params:
        section=lambda w: gconf.task_config(config, w.task),
    log:
        f"{RESULTS}/logs/task_config_{{task}}.log",
    run:
        gconf.write_yaml(params.section, output[0])


rule train:
    input:
        config=ancient(f"{RESULTS}/{{task}}/config.yaml"),  # (see config_sha256)
    output:
        trials=f"{RESULTS}/{{task}}/{{method}}/seed{{seed}}/trials.csv",
        network=f"{RESULTS}/{{task}}/{{method}}/seed{{seed}}/network.npz",
        motions=f"{RESULTS}/{{task}}/{{method}}/seed{{seed}}/motions.npz",
        recording=f"{RESULTS}/{{task}}/{{method}}/seed{{seed}}/recording.rrd",
        run=f"{RESULTS}/{{task}}/{{method}}/seed{{seed}}/run.json",
    params:
        config_sha256=lambda w: section_sha256(gconf.task_config, w.task),
    resources:
        runtime=get_train_runtime,
        mem_mb=1000,  # measured peak RSS of a training job: at most about 415 MB (3000 humanoid trials)
    log:
        f"{RESULTS}/logs/train/{{task}}_{{method}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train/{{task}}_{{method}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn train --task {wildcards.task} --method {wildcards.method} --seed {wildcards.seed}"
        " --config {input.config} --out $(dirname {output.run}) > {log} 2>&1"
