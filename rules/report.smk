# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    report,
    costs,
    readme,


rule report:
    input:
        data=[p for t in TASKS for p in data_items(f"{DATA}/{t}")],  # (their config.yaml)
        config=f"{RESULTS}/report_config.yaml",
        summaries=[f"{RESULTS}/{t}/summary.json" for t in TASKS],
        figures=get_figures(),
        # The fixed-grid baseline and the maze's sensitivity variants (cheap, so part of the default
        # pipeline): the report's baseline section and the ledger's measured effects.
        baseline=[f"{BASELINE}/maze/summary.json", f"{FIGURES}/baseline.png"] if "maze" in TASKS else [],
        variants=[variant_summary(n) for n in REPORT_VARIANTS],
        # What the main reading makes optimal (the returns of sitting, falling and standing up: its
        # behaviours.json in data/humanoid).
        behaviours=[f"{DATA}/humanoid/behaviours.json"] if "humanoid" in TASKS else [],
        # The ladder's answer to "is the learner sound?", where its data are in data/.
        ladder=[f"{LADDER}/summary.json"] if has_data("ladder") else [],
        # Whether the humanoid as modelled is learnable, where the positive control's data are in data/.
        control=[f"{PC}/summary.json"] if has_data("positive_control") else [],
        # What the ablation (beyond the paper) found, beside the ladder's row, where its data are in data/.
        ablation=[f"{ABL}/summary.json"] if has_data("ablation") else [],
        notice=notice_for(*TASKS, *(["gym"] if has_data("ladder") else [])),
    output:
        report(f"{REPORT}/README.md", caption="../report/paper_report.rst", category="Report"),
    params:
        configs=[f"{DATA}/{t}/config.yaml" for t in TASKS],
        figures_dir=lambda w, input: os.path.dirname(input.figures[0]),
        config_name=" + ".join(os.path.basename(f) for f in workflow.configfiles),
        baseline=f"--baseline {BASELINE}/maze/summary.json" if "maze" in TASKS else "",
        variants=" ".join(f"--variant {n} {variant_summary(n)}" for n in REPORT_VARIANTS),
        behaviours=f"--behaviours {DATA}/humanoid/behaviours.json" if "humanoid" in TASKS else "",
        ladder=f"--ladder {LADDER}/summary.json" if has_data("ladder") else "",
        control=f"--control {PC}/summary.json" if has_data("positive_control") else "",
        ablation=f"--ablation {ABL}/summary.json" if has_data("ablation") else "",
    log:
        f"{RESULTS}/logs/report.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn report --config {params.configs} {input.config} --config-name '{params.config_name}'"
        " --summary {input.summaries} --figures-dir {params.figures_dir} {params.baseline} {params.variants}"
        " {params.behaviours} {params.ladder} {params.control} {params.ablation} --notice {input.notice}"
        " --out {output} > {log} 2>&1"


rule costs:
    # What each target's committed runs cost (their run.json): the README and docs/ link here. It
    # reads no notice, so the sources' hash is a param: an edit of the code that writes it rebuilds it.
    input:
        [p for _, groups in get_cost_targets() for g in groups for p in data_items(g)],
    output:
        f"{REPORT}/costs.md",
    params:
        sources=SOURCES_SHA256,
        targets=" ".join(f"--target {name} {' '.join(groups)}" for name, groups in get_cost_targets()),
    log:
        f"{RESULTS}/logs/costs.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn costs {params.targets} --out {output} > {log} 2>&1"


rule readme:
    # The README's bottom line and headline table: copies of the default report's, between their
    # markers (gsbfn readme; tests/test_pages.py checks that the committed README holds them).
    input:
        f"{REPORT}/README.md",
    output:
        touch(f"{RESULTS}/readme.synced"),
    log:
        f"{RESULTS}/logs/readme.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn readme --readme README.md --report {input} > {log} 2>&1"
