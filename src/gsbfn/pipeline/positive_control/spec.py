"""The positive control's readings and the specification of one run, from the validated
configuration. Nothing here imports torch or Stable-Baselines3."""

from __future__ import annotations

import copy
import importlib.util

from ...core import config as C
from ...run.spec import step_discount

ALGORITHMS = ("ppo",)
EXTRA_MODULES = ("stable_baselines3", "torch")
INSTALL = "pip install -e '.[control]'"


class ControlExtraMissing(ImportError):
    """The optional `control` extra (Stable-Baselines3, torch) is not installed."""


def require_control_extra() -> None:
    """Stop with the install command when Stable-Baselines3 or torch cannot be imported."""
    missing = [m for m in EXTRA_MODULES if importlib.util.find_spec(m) is None]
    if missing:
        raise ControlExtraMissing(
            f"the positive control needs the optional 'control' extra ({', '.join(missing)} cannot be imported): "
            f"install it with {INSTALL} (into this environment; torch must be its CPU build, see README.md)")


def reading_names(cfg: dict) -> list[str]:
    return [r["name"] for r in cfg["positive_control"]["readings"]]


def reading(cfg: dict, name: str) -> dict:
    """The entry of positive_control.readings called `name`."""
    for r in cfg["positive_control"]["readings"]:
        if r["name"] == name:
            return r
    raise C.ConfigError(f"reading {name!r} is not in positive_control.readings "
                        f"(allowed: {', '.join(reading_names(cfg))})")


def reading_task_config(cfg: dict, name: str) -> dict:
    """The humanoid section under a reading: the main one with the reading's `set` laid over it
    (as sensitivity.variants[].set), validated like any configuration."""
    r = reading(cfg, name)
    merged = C._deep_merge(cfg["humanoid"], r["set"])
    try:
        return C.resolve({"humanoid": merged}, check_maps=False)["humanoid"]
    except C.ConfigError as exc:
        raise C.ConfigError(f"positive_control.readings[{name}].set does not give a valid humanoid section: "
                            f"{exc}") from None


def check_readings(cfg: dict) -> None:
    """Every reading's name is unique and its humanoid section valid (raises ConfigError)."""
    names = reading_names(cfg)
    if len(set(names)) != len(names):
        raise C.ConfigError(f"positive_control.readings: names must be unique, got {names}")
    for name in names:
        reading_task_config(cfg, name)


def discount(cfg: dict, name: str) -> tuple[float, str]:
    """PPO's discount per control step under a reading, and where it comes from."""
    r = reading(cfg, name)
    setting = r.get("gamma", cfg["positive_control"]["gamma"])
    where = f"positive_control.readings[{name}].gamma" if "gamma" in r else "positive_control.gamma"
    if setting == "reading":
        tc = reading_task_config(cfg, name)
        a = tc["agent"]
        return step_discount(tc), f"the reading's own (humanoid.agent.gamma = {a['gamma']} per {a['gamma_per']})"
    return float(setting), where


def map_protocol_note(cfg: dict) -> str | None:
    """Which of the humanoid map's protocol readings (humanoid_map.protocol) PPO has a control for:
    a reading that leaves the env and the discount per control step as a PPO reading has them
    changes only the GSBFN learner (e.g. its networks' M), so that reading's PPO runs are its
    control; any other reading is named as not covered."""
    if not cfg["humanoid_map"]["protocol"]:
        return None
    ours = {n: reading_task_config(cfg, n) for n in reading_names(cfg)}
    parts = []
    for cell in cfg["humanoid_map"]["protocol"]:
        tc = C.variant_task_config(cfg, C.HUMANOID_MAP_PREFIX + cell)["humanoid"]
        same = [n for n, t in ours.items()
                if t["env"] == tc["env"] and step_discount(t) == step_discount(tc)]
        if same:
            parts.append(f"`{cell}` changes only the GSBFN learner (the env and γ per control step are those of "
                         f"reading `{same[0]}`), so PPO's `{same[0]}` runs are its control")
        else:
            parts.append(f"`{cell}` changes the env or the discount, and no reading of `positive_control.readings` "
                         "matches it: not covered")
    return ("The humanoid map's readings run at the paper's protocol (`humanoid_map.protocol`, "
            "[humanoid_protocol.md](humanoid_protocol.md)): " + "; ".join(parts) + ".")


# Keys of a run's specification that do not change what is learned: a checkpoint made under
# other values is resumed (env_steps too, so that a finished run can be extended).
NOT_LEARNING = ("env_steps", "checkpoint_every", "about", "evaluation", "source")


def run_spec(cfg: dict, name: str, seed: int) -> dict:
    """Everything one (reading, seed) run depends on, as plain JSON data (its run.json's `spec`)."""
    pc = cfg["positive_control"]
    if pc["algorithm"] not in ALGORITHMS:  # (the schema allows only these)
        raise C.ConfigError(f"positive_control.algorithm {pc['algorithm']!r}; allowed: {', '.join(ALGORITHMS)}")
    r = reading(cfg, name)
    tc = reading_task_config(cfg, name)
    gamma, gamma_from = discount(cfg, name)
    return {
        "algorithm": pc["algorithm"],
        "reading": name,
        "about": r.get("about", ""),
        "set": copy.deepcopy(r["set"]),
        "seed": int(seed),
        "env_steps": int(pc["env_steps"]),
        "checkpoint_every": int(pc["checkpoint_every"]),
        "gamma": gamma,
        "gamma_from": gamma_from,
        "ppo": copy.deepcopy(pc["ppo"]),
        "humanoid": _relevant(tc),
    }


def ladder_spec(cfg: dict, env_id: str, seed: int, env_steps: int | None = None) -> dict:
    """A PPO run on a ladder rung, as plain JSON data: the rung's ppo section (the RL Zoo's
    hyper-parameters; its gamma is PPO's), its budget, the GSBFN runs' evaluation episodes."""
    rung = C.ladder_rung(cfg, env_id)
    if rung is None:
        raise C.ConfigError(f"{env_id!r} is not a rung of ladder.rungs")
    ppo = {k: v for k, v in rung["ppo"].items() if k not in ("gamma", "source")}
    return {
        "algorithm": "ppo",
        "env": env_id,
        "seed": int(seed),
        "env_steps": int(env_steps if env_steps is not None else rung["budget"]),
        "checkpoint_every": int(cfg["ladder"]["ppo_checkpoint_every"]),
        "gamma": float(rung["ppo"]["gamma"]),
        "ppo": ppo,
        "source": rung["ppo"].get("source", "SB3 defaults"),
        "evaluation": copy.deepcopy(cfg["ladder"]["learner"]["evaluation"]),
    }


def learning_key(spec: dict) -> str:
    """What identifies a run's checkpoint (NOT_LEARNING left out)."""
    return C.canonical({k: v for k, v in spec.items() if k not in NOT_LEARNING})


def run_config(cfg: dict, name: str) -> dict:
    """The configuration one reading's runs depend on (what the Snakemake job reads): the humanoid
    section's env and discount, and the positive_control section with this reading alone and
    without the seed count, so that other sections, other readings and the number of seeds can
    change without invalidating finished runs."""
    pc = {k: copy.deepcopy(v) for k, v in cfg["positive_control"].items() if k not in ("seeds", "readings")}
    pc["readings"] = [copy.deepcopy(reading(cfg, name))]
    return {"humanoid": _relevant(cfg["humanoid"]), "positive_control": pc}


def _relevant(task_cfg: dict) -> dict:
    """The part of a humanoid section PPO's runs read: the environment, and the discount of
    Eq. (2) with its time unit (the default of PPO's gamma)."""
    a = task_cfg["agent"]
    return {"env": copy.deepcopy(task_cfg["env"]), "agent": {"gamma": a["gamma"], "gamma_per": a["gamma_per"]}}
