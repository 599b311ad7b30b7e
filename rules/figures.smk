# Seconds of reading and drawing: on a cluster, Snakemake runs these itself rather than queue them
# (docs/cluster.md).
localrules:
    maze_figure,
    humanoid_figure,


rule maze_figure:
    # Figs. 3-7: one job per figure, drawn from the maze aggregates.
    input:
        config=f"{DATA}/maze/config.yaml",
        data=data_items(f"{DATA}/maze"),
        summary=f"{RESULTS}/maze/summary.json",
        curves=f"{RESULTS}/maze/curves.npz",
    output:
        report(f"{FIGURES}/{{name}}.png", caption="../report/maze_figure.rst", category="Maze"),
    wildcard_constraints:
        name="|".join(MAZE_FIGURES),
    log:
        f"{RESULTS}/logs/figures/{{name}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn figure {wildcards.name} --config {input.config} --summary {input.summary}"
        " --curves {input.curves} --out {output} > {log} 2>&1"


rule humanoid_figure:
    # Figs. 8-11, drawn from the humanoid aggregates and the runs' recorded motions.
    input:
        config=f"{DATA}/humanoid/config.yaml",
        data=data_items(f"{DATA}/humanoid"),  # (the runs' motions, through summary.json's run folders)
        summary=f"{RESULTS}/humanoid/summary.json",
        curves=f"{RESULTS}/humanoid/curves.npz",
    output:
        report(f"{FIGURES}/{{name}}.png", caption="../report/humanoid_figure.rst", category="Humanoid"),
    wildcard_constraints:
        name="|".join(HUMANOID_FIGURES),
    log:
        f"{RESULTS}/logs/figures/{{name}}.log",
    conda:
        "../envs/gsbfn.yaml"
    shell:
        "gsbfn figure {wildcards.name} --config {input.config} --summary {input.summary}"
        " --curves {input.curves} --out {output} > {log} 2>&1"
