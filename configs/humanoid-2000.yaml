# The humanoid at 2000 trials per run instead of config.yaml's 3000 (which passes the paper's
# trial 2922): the scale the committed humanoid results come from, the most that fitted the
# time available for the committed run on 2 cores. Every run checkpoints, and a finished run is
# extended (not retrained) when `trials` grows, so a plain `snakemake -j2` afterwards takes
# the same runs on to 3000 trials.
#   snakemake -j2 --configfile configs/humanoid-2000.yaml
humanoid:
  trials: 2000
