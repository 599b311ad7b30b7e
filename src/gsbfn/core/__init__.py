"""What every other floor shares: errors, the trial result, the paper's reported numbers, the
configuration (validated against config.schema.yaml), atomic files, statistics, provenance."""
