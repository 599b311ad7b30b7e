# `snakemake -j2 ablation --configfile configs/ablation-screen.yaml`: the ablation screened, one seed
# per cell (about a tenth of the full cost); the full ablation later reuses these runs.
ablation:
  screen: true
