"""The errors every floor of the package raises: a bad configuration value, a run whose numbers
stopped being finite, a network that reached its unit cap."""


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or out of range."""


class NumericalFault(RuntimeError):
    """Weights, values or the simulated state stopped being finite."""


class UnitCapError(RuntimeError):
    """A network would exceed its configured maximum number of units."""


class EnvError(ValueError):
    """An environment id names no environment the learner can train on (unknown, a space it cannot
    take, a missing optional dependency)."""
