"""The ablation (`snakemake -j2 ablation`), beyond the paper: the actor trace x the horizon x the
learner, on the ladder's chosen cells and on a humanoid reading. spec.py lays out its cells, runs
and configurations; report.py writes paper_report/ablation.md and figures/ablation.png."""
