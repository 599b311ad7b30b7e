# Results as data (src/gsbfn/pipeline/data.py, docs/data.md). Each group of finished runs is packed
# into data/ (committed): the aggregates, and through them every figure and report, read data/,
# never results/, so that `snakemake -j2 paper` rebuilds them all from a fresh clone without
# training. The fingerprints in data/fingerprints/ are those of the code that made the data; the
# current code's are computed anew, and every report opens with a notice where one moved.
localrules:
    data_notice,


wildcard_constraints:
    kinds=r"none|[a-z]+(\+[a-z]+)*",


rule pack_task:
    # A task's main runs (the maze's with their networks, the humanoid's with their drawable
    # motions and the main reading's behaviours).
    input:
        runs=lambda w: [f"{d}/run.json" for d in get_pack_runs(w.task)],
        json=lambda w: get_pack_json(w.task),
    output:
        directory(f"{DATA}/{{task}}"),
    params:
        group=lambda w: f"{RESULTS}/{w.task}",
        runs=lambda w: get_pack_runs(w.task),
        json=lambda w: " ".join(get_pack_json(w.task)),
        keep=lambda w: {"maze": "--network", "humanoid": "--motions"}[w.task],
    log:
        f"{RESULTS}/logs/data/pack_{{task}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn pack --group {params.group} --out {output} --runs {params.runs} {params.keep}"
        " --files {params.json} > {log} 2>&1"


rule pack_variant:
    input:
        runs=lambda w: [f"{d}/run.json" for d in get_variant_run_dirs(w.variant)],
        json=lambda w: get_variant_json(w.variant),
    output:
        directory(f"{DATA}/sensitivity/{{variant}}/{{task}}"),
    params:
        group=lambda w: f"{SENS}/{w.variant}/{w.task}",
        runs=lambda w: get_variant_run_dirs(w.variant),
        json=lambda w: " ".join(get_variant_json(w.variant)),
    log:
        f"{RESULTS}/logs/data/pack_{{variant}}_{{task}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn pack --group {params.group} --out {output} --runs {params.runs} --files {params.json} > {log} 2>&1"


rule pack_positive_control:
    input:
        runs=lambda w: [f"{PC}/{w.reading}/seed{s}/run.json" for s in PC_SEEDS],
    output:
        directory(f"{DATA}/positive_control/{{reading}}"),
    params:
        group=lambda w: f"{PC}/{w.reading}",
        runs=lambda w: [f"{PC}/{w.reading}/seed{s}" for s in PC_SEEDS],
    log:
        f"{RESULTS}/logs/data/pack_positive_control_{{reading}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn pack --group {params.group} --out {output} --runs {params.runs} > {log} 2>&1"


rule pack_rung:
    # A ladder rung: its evaluation and PPO runs whole, its tuning runs' records, the random policy
    # and each method's tuning table.
    input:
        runs=lambda w: [f"{d}/run.json" for d in get_rung_pack_runs(w.rung)],
        tuning=lambda w: [f"{d}/run.json" for m in get_ladder_methods(w.rung) for d in get_tuning_run_dirs(w.rung, m)],
        json=lambda w: get_rung_json(w.rung),
    output:
        directory(f"{DATA}/ladder/{{rung}}"),
    params:
        group=lambda w: f"{LADDER}/{w.rung}",
        runs=lambda w: get_rung_pack_runs(w.rung),
        tuning=lambda w: [d for m in get_ladder_methods(w.rung) for d in get_tuning_run_dirs(w.rung, m)],
        json=lambda w: " ".join(get_rung_json(w.rung)),
    log:
        f"{RESULTS}/logs/data/pack_ladder_{{rung}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn pack --group {params.group} --out {output} --runs {params.runs} --runs-without-trials {params.tuning}"
        " --files {params.json} > {log} 2>&1"


rule data_fingerprint:
    # The fingerprints of the code that made a kind's data: computed again only when its runs are
    # (their run.json are the inputs), so that a later change of the code leaves them as they were.
    input:
        lambda w: get_fingerprinted_runs(w.kind),
    output:
        f"{DATA}/fingerprints/{{kind}}.json",
    log:
        f"{RESULTS}/logs/data/fingerprint_{{kind}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn data fingerprint --kind {wildcards.kind} --out {output} > {log} 2>&1"


rule fingerprint_now:
    # The current code's fingerprints: the sources' hash is a param, so an edit recomputes them.
    output:
        f"{RESULTS}/fingerprints/{{kind}}.json",
    params:
        sources=SOURCES_SHA256,
    log:
        f"{RESULTS}/logs/data/fingerprint_now_{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/data/fingerprint_now_{{kind}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn data fingerprint --kind {wildcards.kind} --out {output} > {log} 2>&1"


rule data_notice:
    # Empty when no fingerprint of the kinds a page reads moved; else the paragraph the page opens with.
    input:
        made=lambda w: [f"{DATA}/fingerprints/{k}.json" for k in notice_kinds(w.kinds)],
        now=lambda w: [f"{RESULTS}/fingerprints/{k}.json" for k in notice_kinds(w.kinds)],
    output:
        f"{RESULTS}/notice/{{kinds}}.md",
    log:
        f"{RESULTS}/logs/data/notice_{{kinds}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn data notice --data-fingerprints {input.made} --now {input.now} --out {output} > {log} 2>&1"


rule data_manifest:
    input:
        get_data_groups(),
        [f"{DATA}/fingerprints/{k}.json" for k in FINGERPRINT_KINDS],
        get_example_recordings(),
    output:
        f"{DATA}/manifest.json",
    log:
        f"{RESULTS}/logs/data/manifest.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn data manifest --data $(dirname {output}) --out {output} > {log} 2>&1"


rule example_maze_recording:
    # A main run's recording, for `rerun data/recordings/maze-...rrd` on a fresh clone.
    input:
        f"{RESULTS}/maze/{{method}}/seed{{seed}}/recording.rrd",
    output:
        f"{DATA}/recordings/maze-{{method}}-seed{{seed}}.rrd",
    log:
        f"{RESULTS}/logs/data/example_maze_{{method}}_seed{{seed}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "cp {input} {output} 2> {log}"


rule example_humanoid_recording:
    # The first examples.humanoid_trials trials of a main humanoid run (the same trials: the run is
    # deterministic), whose recording stays small.
    input:
        config=f"{RESULTS}/humanoid/config.yaml",
    output:
        f"{DATA}/recordings/humanoid-{{method}}-seed{{seed}}.rrd",
    params:
        trials=EXAMPLES["humanoid_trials"],
        run=lambda w: f"{RESULTS}/examples/humanoid/{w.method}/seed{w.seed}",
    log:
        f"{RESULTS}/logs/data/example_humanoid_{{method}}_seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/data/example_humanoid_{{method}}_seed{{seed}}.tsv"
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn train --task humanoid --method {wildcards.method} --seed {wildcards.seed} --trials {params.trials}"
        " --config {input.config} --quiet --out {params.run} > {log} 2>&1 && cp {params.run}/recording.rrd {output}"


rule paper:
    # Every figure and report rebuilt from data/ (no training): the aggregates are missing in a
    # fresh clone, so each is made again from the packed runs, and the figures and reports after them.
    input:
        get_rebuild_outputs,
