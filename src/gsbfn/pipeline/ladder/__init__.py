"""The ladder (`snakemake -j2 ladder`): A-GSBFN and AE-GSBFN on Gymnasium's continuous-control tasks
of rising state dimension, beside published scores and our own PPO. tuning.py chooses each
method's parameters on the tuning seeds; summary.py gathers the runs; report.py writes
paper_report/ladder.md and figures/ladder.png."""
