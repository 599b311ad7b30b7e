# A first stage of the paper-scale humanoid replication: 1000 trials per run. Every run
# checkpoints, and a finished run is extended (not retrained) when `trials` grows, so running
# plain `snakemake -j2` afterwards takes the same runs on to config.yaml's 3000 trials.
#   snakemake -j2 --configfile configs/humanoid-1000.yaml
humanoid:
  trials: 1000
