# The replication pipeline: train every (task, method, seed), aggregate, draw the paper's
# figures, write paper_report/. `snakemake -j2` runs it all; see README.md.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


report: "report/workflow.rst"


include: "rules/common.smk"
include: "rules/train.smk"
include: "rules/aggregate.smk"
include: "rules/figures.smk"
include: "rules/report.smk"
include: "rules/sensitivity.smk"
include: "rules/baseline.smk"
include: "rules/positive_control.smk"
include: "rules/humanoid_map.smk"
include: "rules/ladder.smk"
include: "rules/ablation.smk"
include: "rules/data.smk"


rule all:
    input:
        get_final_outputs(),
    default_target: True
