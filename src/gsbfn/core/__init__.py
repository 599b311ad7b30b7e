"""What every other floor shares: errors, the trial result, the paper's reported numbers, the
configuration (validated against config.schema.yaml), atomic files, statistics, provenance."""

VERSION = "0.1.0"
"""The package's version (pyproject.toml's), here so that provenance reads it from its own floor."""
