"""The HOAP-1-like humanoid stand-up task (Sec. 4.2 of the paper), simulated with DART."""


def make_env(config: dict | None = None, render_mode: str | None = None):
    """The stand-up env of the default configuration, `config` (a partial configuration of the
    shape of config.yaml) laid over it: what gymnasium.make("gsbfn/HumanoidStandUp-v0") builds.
    A bad value raises gsbfn.config.ConfigError naming its key."""
    from ... import config as C  # both when an env is made: importing the package (for its model,
    from .env import HumanoidStandUpEnv  # say) needs neither, and env.py imports DART

    return HumanoidStandUpEnv(C.humanoid_params(C.resolve(config or {})["humanoid"]), render_mode=render_mode)
