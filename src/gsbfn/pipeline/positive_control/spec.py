"""The positive control's learners, readings and runs, and the specification of one run, from
the validated configuration. Nothing here imports torch or Stable-Baselines3.

A run is one (learner, reading, seed): a learner of `LEARNERS` (PPO and SAC from
Stable-Baselines3, ARS from sb3-contrib, and `cma`: no learner but an open-loop CMA-ES search of the
reward alone, open_loop.py) trained on the humanoid env under a reading of
`positive_control.readings`; `positive_control.runs` lists which pairs train and how many seeds."""

from __future__ import annotations

import copy
import importlib.util
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from ...core import config as C
from ...run.spec import step_discount

LEARNERS = C.CONTROL_LEARNERS
LABELS = {"ppo": "PPO", "sac": "SAC", "ars": "ARS", "cma": "CMA-ES open loop"}
EXTRA_MODULES = {"ppo": ("stable_baselines3", "torch"), "sac": ("stable_baselines3", "torch"),
                 "ars": ("stable_baselines3", "sb3_contrib", "torch"), "cma": ("cma",)}
INSTALL = "pip install -e '.[control]'"
UNDISCOUNTED = "none: it maximizes the undiscounted return of a whole episode"
UNDISCOUNTED_LEARNERS = ("ars", "cma")  # ARS and the open-loop search (CMA-ES): no discount


class ControlExtraMissing(ImportError):
    """The optional `control` extra (Stable-Baselines3, sb3-contrib, torch) is not installed."""


def require_control_extra(learner: str = "ppo") -> None:
    """Stop with the install command when a module the learner needs cannot be imported."""
    missing = [m for m in EXTRA_MODULES[learner] if importlib.util.find_spec(m) is None]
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
        return C.resolve_task_section("humanoid", merged)
    except C.ConfigError as exc:
        raise C.ConfigError(f"positive_control.readings[{name}].set does not give a valid humanoid section: "
                            f"{exc}") from None


def check_learner(learner: str) -> None:
    if learner not in LEARNERS:
        raise C.ConfigError(f"learner {learner!r}; allowed: {', '.join(LEARNERS)}")


def runs(cfg: dict) -> list[tuple[str, str, list[int]]]:
    """(learner, reading, seeds) of every entry of positive_control.runs, seeds from first_seed."""
    first = cfg["first_seed"]
    return [(r["learner"], r["reading"], list(range(first, first + r.get("seeds", 1))))
            for r in cfg["positive_control"]["runs"]]


def check_readings(cfg: dict) -> None:
    """Every reading's name is unique and its humanoid section valid; every run names a reading
    and a learner, once, and ARS no reading whose only change is a discount (raises ConfigError)."""
    names = reading_names(cfg)
    if len(set(names)) != len(names):
        raise C.ConfigError(f"positive_control.readings: names must be unique, got {names}")
    for name in names:
        reading_task_config(cfg, name)
    pairs = [(r["learner"], r["reading"]) for r in cfg["positive_control"]["runs"]]
    for learner, name in pairs:
        if name not in names:
            raise C.ConfigError(f"positive_control.runs: reading {name!r} is not in positive_control.readings "
                                f"(allowed: {', '.join(names)})")
        if learner in UNDISCOUNTED_LEARNERS and "gamma" in reading(cfg, name):
            raise C.ConfigError(f"positive_control.runs: {LABELS[learner]} under reading {name!r}, whose `gamma` is a "
                                f"discount: {LABELS[learner]} has none (it maximizes the undiscounted return)")
    if len(set(pairs)) != len(pairs):
        raise C.ConfigError(f"positive_control.runs: each (learner, reading) once, got {pairs}")


def discount(cfg: dict, name: str, learner: str = "ppo") -> tuple[float, str]:
    """The learner's discount per control step under a reading, and where it comes from (ARS and
    the open-loop search: 1, the undiscounted return)."""
    if learner in UNDISCOUNTED_LEARNERS:
        return 1.0, UNDISCOUNTED
    r = reading(cfg, name)
    setting = r.get("gamma", cfg["positive_control"]["gamma"])
    where = f"positive_control.readings[{name}].gamma" if "gamma" in r else "positive_control.gamma"
    if setting == "reading":
        tc = reading_task_config(cfg, name)
        a = tc["agent"]
        return step_discount(tc), f"the reading's own (humanoid.agent.gamma = {a['gamma']} per {a['gamma_per']})"
    return float(setting), where


def env_steps(cfg: dict, learner: str) -> int:
    """The learner's training budget in control steps (positive_control.env_steps: one number for
    every learner, or one per learner)."""
    e = cfg["positive_control"]["env_steps"]
    if not isinstance(e, int) and learner not in e:
        raise C.ConfigError(f"positive_control.env_steps has no budget for {learner!r} (it has "
                            f"{', '.join(sorted(e))}): give one number, or add the key {learner}")
    return int(e if isinstance(e, int) else e[learner])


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
                if t["env"] == tc["env"] and step_discount(t) == step_discount(tc) and "gamma" not in reading(cfg, n)]
        if same:
            parts.append(f"`{cell}` changes only the GSBFN learner (the env and γ per control step are those of "
                         f"reading `{same[0]}`), so the controls' `{same[0]}` runs are its control")
        else:
            parts.append(f"`{cell}` changes the env or the discount, and no reading of `positive_control.readings` "
                         "matches it: not covered")
    return ("The humanoid map's readings run at the paper's protocol (`humanoid_map.protocol`, "
            "[humanoid_protocol.md](humanoid_protocol.md)): " + "; ".join(parts) + ".")


def map_cells(cfg: dict) -> dict[str, str]:
    """The humanoid map's cell (humanoid_map.cells) for each control reading other than `main`
    (whose GSBFN runs are the main runs) that trains GSBFN on the very same task: the same humanoid
    section but for the number of trials, and no discount of the reading's own (which would
    change the controls' objective, not GSBFN's). Reading name -> cell name."""
    out = {}
    for name in reading_names(cfg):
        if name == "main" or "gamma" in reading(cfg, name):
            continue
        ours = {k: v for k, v in reading_task_config(cfg, name).items() if k != "trials"}
        for cell in cfg["humanoid_map"]["cells"]:
            tc = C.variant_task_config(cfg, C.HUMANOID_MAP_PREFIX + cell["name"])["humanoid"]
            if {k: v for k, v in tc.items() if k != "trials"} == ours:
                out[name] = cell["name"]
                break
    return out


# Keys of a run's specification that do not change what is learned: a checkpoint made under
# other values is resumed (env_steps too, so that a finished run can be extended).
NOT_LEARNING = ("env_steps", "checkpoint_every", "about", "evaluation", "source")


def hyper_parameters(cfg: dict, learner: str) -> dict:
    """The learner's section of positive_control (its hyper-parameters), without its `source`."""
    return {k: copy.deepcopy(v) for k, v in cfg["positive_control"][learner].items() if k != "source"}


@dataclass(frozen=True)
class ControlSpec:
    """One control run, typed, as the GSBFN runs' RunSpec: what the trainers (train.py's
    train_control, open_loop.py's train_open_loop) read, and nothing else. Made only by run_spec
    (a humanoid reading) and ladder_spec (a ladder rung); `record` is the same as plain JSON data,
    written into run.json as its `spec` and keyed for the checkpoint (learning_key)."""

    algorithm: str                      # a learner of LEARNERS
    seed: int
    env_steps: int                      # the budget, in control steps
    checkpoint_every: int               # env steps
    gamma: float                        # the discount per control step (1 for ARS and CMA-ES)
    params: Mapping                     # the learner's hyper-parameters (positive_control.<learner>, a rung's ppo)
    reading: str | None = None          # the humanoid's reading (None on a ladder rung)
    humanoid: Mapping | None = None     # the humanoid section's env and discount (_relevant)
    env_id: str | None = None           # a ladder rung's Gymnasium id (None on the humanoid)
    evaluation: Mapping | None = None   # a rung's evaluation episodes {episodes, seed}
    record: Mapping = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_record(cls, record: dict) -> ControlSpec:
        """The typed spec of a plain record (as run_spec and ladder_spec build it, as run.json keeps it)."""
        learner = record["algorithm"]
        return cls(algorithm=learner, seed=int(record["seed"]), env_steps=int(record["env_steps"]),
                   checkpoint_every=int(record["checkpoint_every"]), gamma=float(record["gamma"]),
                   params=_frozen(record[learner]), reading=record.get("reading"),
                   humanoid=_frozen(record["humanoid"]) if "humanoid" in record else None,
                   env_id=record.get("env"),
                   evaluation=_frozen(record["evaluation"]) if "evaluation" in record else None,
                   record=_frozen(record))

    @property
    def is_ladder(self) -> bool:
        """A ladder rung's run (a Gymnasium env), not the humanoid's positive control."""
        return self.env_id is not None

    @property
    def label(self) -> str:
        return f"ladder/{self.env_id}/ppo" if self.is_ladder else f"positive_control/{self.algorithm}/{self.reading}"

    def as_dict(self) -> dict:
        """The record as plain JSON data (a copy)."""
        return _thawed(self.record)

    @property
    def key(self) -> str:
        """What identifies the run's checkpoint (learning_key of the record)."""
        return learning_key(self.as_dict())


def _frozen(value):
    """A record's value read-only (mappings as mapping proxies, lists as tuples)."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: _frozen(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    return value


def _thawed(value):
    if isinstance(value, Mapping):
        return {k: _thawed(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thawed(v) for v in value]
    return value


def run_spec(cfg: dict, name: str, seed: int, learner: str = "ppo") -> ControlSpec:
    """Everything one (learner, reading, seed) run depends on (its record, run.json's `spec`, holds
    the learner's hyper-parameters under the learner's name: `ppo`, `sac`, `ars`, `cma`)."""
    check_learner(learner)
    r = reading(cfg, name)
    tc = reading_task_config(cfg, name)
    gamma, gamma_from = discount(cfg, name, learner)
    spec = {
        "algorithm": learner,
        "reading": name,
        "about": r.get("about", ""),
        "set": copy.deepcopy(r["set"]),
        "seed": int(seed),
        "env_steps": env_steps(cfg, learner),
        "checkpoint_every": int(cfg["positive_control"]["checkpoint_every"]),
        "gamma": gamma,
        "gamma_from": gamma_from,
        learner: hyper_parameters(cfg, learner),
        "humanoid": _relevant(tc),
    }
    if learner != "ppo":  # (PPO's runs in data/ predate the key: their spec stays as it was)
        spec["source"] = cfg["positive_control"][learner].get("source", "")
    return ControlSpec.from_record(spec)


def ladder_spec(cfg: dict, env_id: str, seed: int, env_steps: int | None = None) -> ControlSpec:
    """A PPO run on a ladder rung: the rung's ppo section (the RL Zoo's hyper-parameters; its gamma
    is PPO's), its budget, the GSBFN runs' evaluation episodes."""
    rung = C.ladder_rung(cfg, env_id)
    if rung is None:
        raise C.ConfigError(f"{env_id!r} is not a rung of ladder.rungs")
    ppo = {k: v for k, v in rung["ppo"].items() if k not in ("gamma", "source")}
    return ControlSpec.from_record({
        "algorithm": "ppo",
        "env": env_id,
        "seed": int(seed),
        "env_steps": int(env_steps if env_steps is not None else rung["budget"]),
        "checkpoint_every": int(cfg["ladder"]["ppo_checkpoint_every"]),
        "gamma": float(rung["ppo"]["gamma"]),
        "ppo": ppo,
        "source": rung["ppo"].get("source", "SB3 defaults"),
        "evaluation": copy.deepcopy(cfg["ladder"]["learner"]["evaluation"]),
    })


def learning_key(spec: dict) -> str:
    """What identifies a run's checkpoint (NOT_LEARNING left out)."""
    return C.canonical({k: v for k, v in spec.items() if k not in NOT_LEARNING})


def run_config(cfg: dict, name: str, learner: str = "ppo") -> dict:
    """The configuration one (learner, reading)'s runs depend on (what the Snakemake job reads):
    the humanoid section's env and discount, and the positive_control section with this reading,
    this learner's section and budget alone and without the seed count, so that other sections,
    readings, learners and the number of seeds can change without invalidating finished runs."""
    pc = cfg["positive_control"]
    out = {"env_steps": env_steps(cfg, learner), "checkpoint_every": pc["checkpoint_every"], "gamma": pc["gamma"],
           learner: copy.deepcopy(pc[learner]), "readings": [copy.deepcopy(reading(cfg, name))],
           "runs": [{"learner": learner, "reading": name}]}
    return {"humanoid": _relevant(cfg["humanoid"]), "positive_control": out}


def _relevant(task_cfg: dict) -> dict:
    """The part of a humanoid section the controls' runs read: the environment, and the discount
    of Eq. (2) with its time unit (the default of their gamma)."""
    a = task_cfg["agent"]
    return {"env": copy.deepcopy(task_cfg["env"]), "agent": {"gamma": a["gamma"], "gamma_per": a["gamma_per"]}}
