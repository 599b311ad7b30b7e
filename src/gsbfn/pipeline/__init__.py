"""The pipeline's steps after the runs, each a function a Snakemake rule or the CLI calls:
aggregation, the figures, the report and its sections (baseline, sensitivity and claim maps, the
humanoid map), and the positive control (a deep-RL agent on the same env)."""
