# Results as data (src/gsbfn/pipeline/data.py, docs/data.md). Each finished run is packed into
# data/ (committed): the aggregates, and through them every figure and report, read data/,
# never results/, so that `snakemake -j2 paper` rebuilds them all from a fresh clone without
# training. The fingerprints in data/fingerprints/ are those of the code that made the data; the
# current code's are computed anew, and every report opens with a notice where one moved.
# Bookkeeping of the checkout's data/ (copies and hashes of small files, seconds each) runs where
# Snakemake runs, not as cluster jobs: a queue slot and a Snakemake start per copy cost more than it.
localrules:
    data_notice,
    pack_run,
    pack_file,
    data_manifest,


wildcard_constraints:
    kinds=r"none|[a-z]+(\+[a-z]+)*",


rule pack_run:
    # One finished run into its twin folder under data/: the unit that is committed, so that a group
    # fills up run by run across sittings and `snakemake fill_data` trains only the runs data/ lacks.
    input:
        f"{RESULTS}/{{run}}/run.json",
    output:
        directory(f"{DATA}/{{run}}"),
    wildcard_constraints:
        run=r"(maze|humanoid|sensitivity|positive_control|ladder|ablation)/.+/seed\d+",
    params:
        results=lambda w, input: prefix_of(input[0], f"{w.run}/run.json"),
        data=lambda w, output: prefix_of(output[0], w.run),
        how=lambda w: pack_how(w.run),
    log:
        f"{RESULTS}/logs/data/pack/{{run}}.log",
    run:
        pack_here(log[0], params.results, params.data, **params.how)


rule pack_file:
    # A small result beside the runs: a task's config.yaml (what the figures and reports read of it),
    # a reading's behaviours.json (a positive-control learner's too), a rung's random.json and idle.json
    # and each method's tuning.json.
    input:
        f"{RESULTS}/{{path}}",
    output:
        f"{DATA}/{{path}}",
    wildcard_constraints:
        path=r"(maze/config\.yaml|humanoid/config\.yaml|(sensitivity/.+/)?humanoid/behaviours\.json"
        r"|ladder/[^/]+/(random|idle)\.json|ladder/[^/]+/[a-z]+/tuning\.json|positive_control/[a-z]+/[^/]+/behaviours\.json)",
    params:
        results=lambda w, input: prefix_of(input[0], w.path),
        data=lambda w, output: prefix_of(output[0], w.path),
    log:
        f"{RESULTS}/logs/data/pack/{{path}}.log",
    run:
        pack_here(log[0], params.results, params.data, files=[input[0]])


rule data_fingerprint:
    # The fingerprints of the code that made a kind's data: computed again only when its runs are
    # packed again (they are the inputs), so that a later change of the code leaves them as they
    # were. Runs packed in several sittings may come from several revisions: each must give the
    # current code's fingerprints (else the rule fails, naming the runs to train again).
    input:
        lambda w: get_fingerprint_inputs(w.kind),
    output:
        f"{DATA}/fingerprints/{{kind}}.json",
    params:
        runs=lambda w: [data_of(d) for d in get_fingerprinted_runs(w.kind)],
    log:
        f"{RESULTS}/logs/data/fingerprint_{{kind}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn data fingerprint --kind {wildcards.kind} --out {output} --runs {params.runs} > {log} 2>&1"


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
        get_manifest_items(),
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
        config=ancient(f"{RESULTS}/humanoid/config.yaml"),  # (see config_sha256)
    output:
        f"{DATA}/recordings/humanoid-{{method}}-seed{{seed}}.rrd",
    params:
        trials=EXAMPLES["humanoid_trials"],
        config_sha256=section_sha256(gconf.task_config, "humanoid") if "humanoid" in TASKS else "",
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


rule fill_data:
    # Every data group of every report made complete: only the runs data/ lacks are trained (those
    # it holds have no results/ behind them, and a missing input of an existing output is not remade),
    # then packed. A long protocol is thus carried across sittings by committing data/ as it fills.
    input:
        [p for g in get_all_data_groups() for p in data_items(g)],


rule paper:
    # Every figure and report rebuilt from data/ (no training): the aggregates are missing in a
    # fresh clone, so each is made again from the packed runs, and the figures and reports after them.
    input:
        get_rebuild_outputs,
