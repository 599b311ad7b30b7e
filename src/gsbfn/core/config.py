"""The configuration: config.yaml validated against config.schema.yaml, defaults filled in, and
the variants (sensitivity, claim maps, the humanoid map) it defines. run/spec.py turns a
validated configuration into the typed parameters the code uses."""

from __future__ import annotations

import copy
import functools
import itertools
import json
import math
from importlib import resources
from pathlib import Path

import gymnasium
import jsonschema
import yaml

from .errors import ConfigError
from .files import atomic_write_bytes, write_bytes_if_changed

TASKS = ("maze", "humanoid")
METHODS = ("a", "ae", "grid")
CONTROL_LEARNERS = ("ppo", "sac", "ars", "cma")  # the humanoid's positive control (pipeline/positive_control)
"""a = A-GSBFN, ae = AE-GSBFN; grid = the fixed-grid baseline (learner/grid.py; maze only)."""
GRID_TASKS = ("maze",)


def schema() -> dict:
    return copy.deepcopy(_schema())


@functools.lru_cache(maxsize=1)
def _schema() -> dict:
    text = resources.files("gsbfn").joinpath("config.schema.yaml").read_text()
    # libyaml's loader where PyYAML has it: the same result, ten times faster (0.4 s per command).
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _is_finite_number(checker, instance) -> bool:
    """JSON Schema's number, less NaN and the infinities: NaN compares false with every bound, so
    `minimum: 0, maximum: 1` alone lets gamma = NaN through."""
    return jsonschema.Draft202012Validator.TYPE_CHECKER.is_type(instance, "number") and math.isfinite(instance)


_Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("number", _is_finite_number))


@functools.lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft202012Validator:
    return _Validator(_schema())


@functools.lru_cache(maxsize=None)
def _section_validator(section: str) -> jsonschema.Draft202012Validator:
    """A validator of one top-level section (its $refs resolved against the whole schema), for
    checking a changed section without resolving a whole configuration."""
    sch = _schema()
    return _Validator({"$defs": sch["$defs"], **sch["properties"][section]})


def allowed(sub: dict) -> str:
    """What a leaf of the schema allows, in words: "a number in [0, 1]", "an integer >= 1",
    "one of gaussian, lowpass", "true or false"."""
    if "enum" in sub:
        return "one of " + ", ".join(str(v) for v in sub["enum"])
    kind = sub.get("type")
    if kind == "boolean":
        return "true or false"
    if kind not in ("number", "integer"):
        return f"a value of type {kind}" if kind else "a value of the schema"
    lo = ("[", sub["minimum"]) if "minimum" in sub else ("(", sub["exclusiveMinimum"]) if "exclusiveMinimum" in sub else None
    hi = (sub["maximum"], "]") if "maximum" in sub else (sub["exclusiveMaximum"], ")") if "exclusiveMaximum" in sub else None
    what = "a finite number" if kind == "number" else "an integer"
    if lo and hi:
        return f"{what} in {lo[0]}{lo[1]}, {hi[0]}{hi[1]}"
    if lo:
        return f"{what} {'>=' if lo[0] == '[' else '>'} {lo[1]}"
    if hi:
        return f"{what} {'<=' if hi[1] == ']' else '<'} {hi[0]}"
    return what


LEAF_CHECKS = ("type", "enum", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def _message(err: jsonschema.ValidationError, section: str = "") -> str:
    """One error's line: where (inside `section`, if the error is of one section's validator), the
    value, and what is allowed there."""
    if err.validator in LEAF_CHECKS and isinstance(err.schema, dict):
        return f"{_where(err, section)}: {err.instance!r} is not allowed; allowed: {allowed(err.schema)}"
    return f"{_where(err, section)}: {err.message}"


def _raise_invalid(errors, section: str = ""):
    """ConfigError listing the schema's errors (none: nothing), as resolve() words them."""
    lines = [_message(e, section) for e in sorted(errors, key=lambda e: list(e.absolute_path))]
    if len(lines) == 1:
        raise ConfigError(f"invalid configuration: {lines[0]}")
    if lines:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(lines))


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, val in over.items():
        out[key] = _deep_merge(out[key], val) if isinstance(val, dict) and isinstance(out.get(key), dict) else val
    return out


def _merged(sch: dict, root: dict) -> dict:
    """A subschema with its local `$ref` resolved; the referring schema's own keys (e.g. a
    task's `properties: {shape: {default: ...}}`) are laid over the referenced ones."""
    if "$ref" not in sch:
        return sch
    base = root
    for part in sch["$ref"].removeprefix("#/").split("/"):
        base = base[part]
    return _deep_merge(_merged(base, root), {k: v for k, v in sch.items() if k != "$ref"})


def _fill_defaults(instance, sch: dict, root: dict):
    """Insert the schema's `default:` for every missing property, recursively."""
    if not isinstance(instance, dict):
        return
    for key, sub in _merged(sch, root).get("properties", {}).items():
        sub = _merged(sub, root)
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            _fill_defaults(instance[key], sub, root)


def _where(err: jsonschema.ValidationError, section: str = "") -> str:
    return ".".join([section] * bool(section) + [str(p) for p in err.absolute_path]) or "(top level)"


def resolve(raw: dict | None) -> dict:
    """Validate a (possibly partial) configuration and return it with every default filled in."""
    cfg = copy.deepcopy(raw) if raw is not None else {}
    if not isinstance(cfg, dict):
        raise ConfigError(f"the configuration must be a mapping of keys, got {type(cfg).__name__}")
    sch = _schema()  # (read only here)
    _fill_defaults(cfg, sch, sch)
    _raise_invalid(_validator().iter_errors(cfg))
    _check_semantics(cfg)
    names = [v["name"] for v in cfg["sensitivity"]["variants"]]
    if len(set(names)) != len(names):
        raise ConfigError(f"sensitivity.variants: names must be unique, got {names}")
    _check_claim_maps(cfg)
    _check_humanoid_map(cfg)
    return cfg


def resolve_task_section(task: str, section: dict) -> dict:
    """One task's section with every default filled in, validated as resolve() validates it in a
    whole configuration (the same checks and messages: the other sections would be defaults) without
    resolving the whole one: what a variant, a claim-map value or a control's reading changes is its
    task's section, and the Snakefile checks some fifty of them each time it is read."""
    if task not in TASKS:
        raise ConfigError(f"task {task!r}; allowed: {', '.join(TASKS)}")
    out = copy.deepcopy(section)
    sch = _schema()
    _fill_defaults(out, sch["properties"][task], sch)
    _raise_invalid(_section_validator(task).iter_errors(out), task)
    (_check_maze_semantics if task == "maze" else _check_humanoid_semantics)(out)
    return out


def _check_humanoid_map(cfg: dict):
    """The humanoid map's cells have unique names, each `set` is a valid change of the humanoid
    section, and humanoid_map.protocol names cells of the map."""
    hm = cfg["humanoid_map"]
    names = [c["name"] for c in hm["cells"]]
    if len(set(names)) != len(names):
        raise ConfigError(f"humanoid_map.cells: names must be unique, got {names}")
    for i, c in enumerate(hm["cells"]):
        merged = _deep_merge(cfg["humanoid"], c["set"])
        errors = sorted(_section_validator("humanoid").iter_errors(merged), key=lambda e: list(e.absolute_path))
        where = f"humanoid_map.cells[{i}] ({c['name']}).set"
        if errors:
            raise ConfigError(f"{where}: humanoid.{_where(errors[0])}: {errors[0].message}")
        try:
            _check_humanoid_semantics(merged)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    for n in hm["protocol"]:
        if n not in names:
            raise ConfigError(f"humanoid_map.protocol: {n!r} is not a cell of humanoid_map.cells ({', '.join(names)})")


def _check_claim_maps(cfg: dict):
    """Each claim-map axis names a key of the task's section, and each of its values is valid there."""
    task = cfg["claim_map"]["task"]
    names = [m["name"] for m in cfg["claim_map"].get("more", [])]
    if len(set(names)) != len(names):
        raise ConfigError(f"claim_map.more: names must be unique, got {names}")
    valid: set = set()  # (key, value) pairs already tried (the maps share many)
    for n, m in enumerate(_map_axes(cfg)):
        where = "claim_map" if n == 0 else f"claim_map.more[{n - 1}]"
        for axis in ("rows", "cols"):
            key = m[axis]["key"]
            try:
                current = _get_key(cfg[task], key)
            except (KeyError, TypeError):
                raise ConfigError(f"{where}.{axis}.key: {key!r} is not a key of the {task} section") from None
            if isinstance(current, (dict, list)):
                raise ConfigError(f"{where}.{axis}.key: {key!r} is a whole section; name one value in it")
            for val in m[axis]["values"]:
                if (key, canonical(val)) in valid or val == current:
                    continue
                try:
                    resolve_task_section(task, _deep_merge(cfg[task], _nested([(key, val)])))
                except ConfigError as exc:
                    raise ConfigError(f"{where}.{axis}.values: {val!r} is not a valid {task}.{key}: "
                                      f"{str(exc).splitlines()[-1].strip()}") from None
                valid.add((key, canonical(val)))


def schema_at(dotted: str) -> dict:
    """The schema of one dotted key of config.yaml (e.g. maze.agent.gamma), its $refs resolved;
    ConfigError naming the first part that is not a key there."""
    sch = root = _schema()
    done = []
    for part in dotted.split("."):
        props = _merged(sch, root).get("properties", {})
        if part not in props:
            where = ".".join(done) or "the top level"
            raise ConfigError(f"{dotted}: {part!r} is not a key of {where} ({', '.join(props) or 'no keys'})")
        sch = props[part]
        done.append(part)
    return _merged(sch, root)


def typed_value(dotted: str, text: str):
    """The text of a `--set key=value` as the schema types the key: a number, an integer, true or
    false, a string (an enum's), or YAML for a list or a mapping. A value that is not of the key's
    type is left as text, for the schema to refuse in its one line."""
    sub = schema_at(dotted)
    kind = sub.get("type")
    try:
        if kind == "number":
            return float(text)  # (nan and inf read as numbers, for the schema to refuse by name)
        if kind == "integer":
            return int(text)
        if kind == "boolean" and text.lower() in ("true", "false"):
            return text.lower() == "true"
    except ValueError:
        return text
    if kind in ("array", "object"):
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {dotted}: {text!r} is not valid YAML ({exc.problem})") from None
    return text


def with_settings(raw: dict, settings: list[str]) -> dict:
    """A raw configuration with `key=value` settings (dotted keys of config.yaml) laid over it,
    each value typed by the schema (typed_value); resolve() then validates the whole."""
    changes = []
    for item in settings:
        key, eq, text = item.partition("=")
        if not eq or not key:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. maze.agent.gamma=0.95")
        changes.append((key.strip(), typed_value(key.strip(), text.strip())))
    return _deep_merge(raw, _nested(changes))


def load(path: str | Path | None) -> dict:
    """Read a YAML configuration file (None: the defaults) and resolve it."""
    return resolve({} if path is None else load_raw(path))


def load_raw(path: str | Path) -> dict:
    """A YAML configuration file as written (not validated)."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror}") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ConfigError(f"config file {path}: expected a mapping of keys, got {type(raw).__name__}")
    return raw


def load_many(paths: list) -> dict:
    """Several partial configuration files (e.g. the per-task ones) laid over each other."""
    merged: dict = {}
    for path in paths:
        part = load_raw(path)
        for key, val in part.items():
            if isinstance(val, dict) and isinstance(merged.get(key), dict):
                merged[key] = {**merged[key], **val}
            else:
                merged[key] = val
    return resolve(merged)


def _point_segment_distance(p, seg) -> float:
    ax, ay, bx, by = seg
    ex, ey = bx - ax, by - ay
    u = max(0.0, min(1.0, ((p[0] - ax) * ex + (p[1] - ay) * ey) / (ex * ex + ey * ey)))
    return math.hypot(p[0] - ax - u * ex, p[1] - ay - u * ey)


def _collinear_overlap(s1, s2) -> bool:
    """Two walls on one line sharing more than a point (a duplicate or a partial repeat)."""
    ax, ay, bx, by = s1
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    for px, py in ((s2[0], s2[1]), (s2[2], s2[3])):
        if abs(ex * (py - ay) - ey * (px - ax)) > 1e-9 * length2:
            return False  # not on the same line
    u = sorted((((s2[0] - ax) * ex + (s2[1] - ay) * ey) / length2, ((s2[2] - ax) * ex + (s2[3] - ay) * ey) / length2))
    return min(1.0, u[1]) - max(0.0, u[0]) > 1e-9


def _check_semantics(cfg: dict):
    """Checks a JSON schema cannot express."""
    _check_maze_semantics(cfg["maze"])
    _check_humanoid_semantics(cfg["humanoid"])
    _check_ladder(cfg["ladder"])
    for i, (lo, hi) in enumerate(cfg["baseline"]["humanoid_box"]):
        if not lo < hi:
            raise ConfigError(f"baseline.humanoid_box[{i}]: [{lo}, {hi}] must have low < high "
                              f"(the range of state entry {i} of Eq. 15)")


def _check_maze_semantics(m: dict):
    """The maze section's checks a JSON schema cannot express."""
    lay = m["layout"]
    x0, y0, x1, y1 = lay["arena"]
    if not (x0 < x1 and y0 < y1):
        raise ConfigError(f"maze.layout.arena: {lay['arena']} must have x_min < x_max and y_min < y_max")
    for key in ("start", "goal"):
        x, y = lay[key]
        if not (x0 < x < x1 and y0 < y < y1):
            raise ConfigError(f"maze.layout.{key}: {lay[key]} lies outside the arena {lay['arena']}")
    walls = [tuple(map(float, w)) for w in lay["walls"]]
    for i, (ax, ay, bx, by) in enumerate(walls):
        if math.hypot(bx - ax, by - ay) < 1e-9:
            raise ConfigError(f"maze.layout.walls[{i}]: {list(walls[i])} has zero length")
        if not all(x0 <= x <= x1 and y0 <= y <= y1 for x, y in ((ax, ay), (bx, by))):
            raise ConfigError(f"maze.layout.walls[{i}]: {list(walls[i])} reaches outside the arena {lay['arena']}")
        for key in ("start", "goal"):
            if _point_segment_distance(lay[key], walls[i]) < 1e-6:
                raise ConfigError(f"maze.layout.{key}: {lay[key]} lies on wall {i} {list(walls[i])}")
        for j in range(i):
            if _collinear_overlap(walls[i], walls[j]):
                raise ConfigError(f"maze.layout.walls[{i}]: {list(walls[i])} overlaps walls[{j}] {list(walls[j])}")
    if lay["goal_radius"] >= math.dist(lay["start"], lay["goal"]):
        raise ConfigError(f"maze.layout.goal_radius: {lay['goal_radius']} reaches S: the maze would be solved at the start")
    if len(m["network"]["shape"]) != 2:
        raise ConfigError(f"maze.network.shape: {m['network']['shape']} needs 2 entries, one per state dimension")


def _check_ladder(lad: dict):
    # (every variant's resolve() checks the same default ladder section: once is enough)
    _check_ladder_text(canonical(lad))


@functools.lru_cache(maxsize=8)
def _check_ladder_text(text: str):
    _check_ladder_section(json.loads(text))


def _check_ladder_section(lad: dict):
    """The ladder's checks a JSON schema cannot express: M comes from the rule, the tuning grid names
    keys of ladder.learner with valid values, each rung is a registered Gymnasium id, once."""
    if "shape" in lad["learner"]["network"]:
        raise ConfigError("ladder.learner.network.shape: M is set by the rule M_i = shape_scale / spread_i "
                          "(ladder.learner.shape_scale); leave shape out")
    for key, values in grid_axes(lad["tuning"]["grid"]):
        try:
            current = _get_key(lad["learner"], key)
        except (KeyError, TypeError):
            raise ConfigError(f"ladder.tuning.grid: {key!r} is not a key of ladder.learner") from None
        if isinstance(current, (dict, list)):
            raise ConfigError(f"ladder.tuning.grid: {key!r} is a whole section; name one value in it")
        for val in values:
            merged = _deep_merge(lad["learner"], _nested([(key, val)]))
            errors = list(_section_validator("ladder").iter_errors({**lad, "learner": merged}))
            if errors:
                raise ConfigError(f"ladder.tuning.grid.{key}: {val!r} is not a valid value: {errors[0].message}")
    envs = [r["env"] for r in lad["rungs"]]
    for i, env in enumerate(envs):
        if envs.index(env) != i:
            raise ConfigError(f"ladder.rungs[{i}].env: {env} is a rung already (rungs[{envs.index(env)}])")
        if env not in gymnasium.registry:
            raise ConfigError(f"ladder.rungs[{i}].env: {env!r} is not a registered Gymnasium environment")


def _check_humanoid_semantics(h: dict):
    """The humanoid section's checks a JSON schema cannot express."""
    if len(h["network"]["shape"]) != 8:
        raise ConfigError(f"humanoid.network.shape: {h['network']['shape']} needs 8 entries, one per entry of s (Eq. 15)")
    ratio = h["env"]["dt"] / h["env"]["physics_dt"]
    if abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(f"humanoid.env.physics_dt: {h['env']['physics_dt']} must divide humanoid.env.dt = {h['env']['dt']}")
    if h["env"]["l_down"] >= h["env"]["l_stand"]:
        raise ConfigError(f"humanoid.env.l_down: {h['env']['l_down']} must be below l_stand = {h['env']['l_stand']}")


def ladder_rung(cfg: dict, env_id: str) -> dict | None:
    """The ladder's rung on env_id (None if there is none), its omitted keys filled: tuning_budget
    is its budget, its ppo section SB3's defaults as the schema gives them."""
    for r in cfg["ladder"]["rungs"]:
        if r["env"] == env_id:
            item = _schema()["properties"]["ladder"]["properties"]["rungs"]["items"]
            out = copy.deepcopy(r)
            out.setdefault("tuning_budget", out["budget"])
            out.setdefault("anchors", [])
            out["ppo"] = out.get("ppo", {})
            _fill_defaults(out["ppo"], item["properties"]["ppo"], _schema())
            return out
    return None


def seeds(cfg: dict) -> list[int]:
    return list(range(cfg["first_seed"], cfg["first_seed"] + cfg["seeds"]))


def canonical(cfg: dict) -> str:
    """A stable text form of a configuration (for hashing and for run.json)."""
    return json.dumps(cfg, sort_keys=True, separators=(",", ":"))


def task_config(cfg: dict, task: str) -> dict:
    """The part of a configuration that one task's runs depend on (seed lists, paths and the
    other tasks' sections left out, so changing them does not invalidate finished runs)."""
    if task not in TASKS:
        raise ConfigError(f"task {task!r}; allowed: {', '.join(TASKS)}")
    return {task: copy.deepcopy(cfg[task])}


# Keys A-GSBFN never reads (it neither eliminates nor waits on eta, Eqs. 11-13): a claim map over
# these alone needs no A-GSBFN runs of its own.
ELIMINATION_KEYS = ("network.kappa", "network.eps_max", "network.T_erase", "network.T_add",
                    "network.elimination_rule", "network.eta_initial")


def _fmt_axis_value(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in str(text).lower()).strip("-")


def _nested(changes: list[tuple[str, object]]) -> dict:
    out: dict = {}
    for key, val in changes:
        node = out
        *path, leaf = key.split(".")
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = val
    return out


def _map_axes(cfg: dict) -> list[dict]:
    """The claim maps as written: the first (claim_map.rows x cols), then claim_map.more."""
    cm = cfg["claim_map"]
    first = {"name": "", "about": "", "rows": cm["rows"], "cols": cm["cols"]}
    return [first] + [{"about": "", **m} for m in cm.get("more", [])]


def claim_maps(cfg: dict) -> list[dict]:
    """Every claim map with, per cell (i, j), the variant that trains its AE-GSBFN runs and the one
    of its A-GSBFN runs (None: the main runs serve). A cell's changes are the two axis values,
    less those equal to the main configuration's; the variant's name is made of the changes that
    remain, so a cell equal to the main configuration is no variant at all, and equal cells of two
    maps are one variant."""
    task = cfg["claim_map"]["task"]
    out = []
    for m in _map_axes(cfg):
        rk, ck = m["rows"]["key"], m["cols"]["key"]
        cells = []
        for i, rv in enumerate(m["rows"]["values"]):
            for j, cv in enumerate(m["cols"]["values"]):
                changes = [(k, v) for k, v in sorted(((rk, rv), (ck, cv))) if _get_key(cfg[task], k) != v]
                other = [(k, v) for k, v in changes if k not in ELIMINATION_KEYS]
                cells.append({"cell": (i, j), "about": f"{rk} = {_fmt_axis_value(rv)}, {ck} = {_fmt_axis_value(cv)}",
                              "ae": _cell_variant(cfg, task, "ae", changes), "a": _cell_variant(cfg, task, "a", other)})
        out.append({**m, "task": task, "figure": "claim_map" + (f"_{m['name']}" if m["name"] else ""),
                    "main_values": (_get_key(cfg[task], rk), _get_key(cfg[task], ck)), "cells": cells})
    return out


def _cell_variant(cfg: dict, task: str, method: str, changes: list) -> dict | None:
    """The variant training one method of a cell: None for no changes (the main runs), a
    sensitivity variant making exactly these changes and training this method, else a new one."""
    if not changes:
        return None
    for v in cfg["sensitivity"]["variants"]:
        if v["task"] == task and v["set"] == _nested(changes) and method in v.get("methods", METHODS):
            return v
    name = f"map-{method}-" + "-".join(f"{_slug(k.split('.')[-1])}-{_slug(_fmt_axis_value(v))}" for k, v in changes)
    return {"name": name, "task": task, "methods": [method], "set": _nested(changes),
            "about": ", ".join(f"{k} = {_fmt_axis_value(v)}" for k, v in changes)}


def map_variants(cfg: dict) -> list[dict]:
    """The variants the claim maps train (each once, however many cells share it)."""
    seen: dict = {}
    for m in claim_maps(cfg):
        for c in m["cells"]:
            for v in (c["ae"], c["a"]):
                if v is not None:
                    seen.setdefault(v["name"], v)
    return list(seen.values())


def _get_key(section: dict, dotted: str):
    node = section
    for part in dotted.split("."):
        node = node[part]
    return node


# ---------------------------------------------------------------------- the ladder (ladder.*)
LADDER_GRID_IGNORES = ELIMINATION_KEYS + ("network.delta_max", "network.allocation_test")
"""Keys of ladder.learner the grid baseline never reads (it neither allocates nor eliminates)."""


def grid_axes(grid) -> list[tuple[str, list]]:
    """ladder.tuning.grid as (key, values) pairs. (Runs made before the grid became a list of axes
    recorded it as a mapping of key to values: read either.)"""
    if isinstance(grid, dict):
        return list(grid.items())
    return [(a["key"], list(a["values"])) for a in grid]


def grid_values(cfg: dict) -> dict:
    """A run's values of the tuning grid's keys, read off its (resolved) configuration."""
    lad = cfg["ladder"]
    return {k: _get_key(lad["learner"], k) for k, _ in grid_axes(lad["tuning"]["grid"])}


def ladder_seeds(cfg: dict, rung: dict) -> list[int]:
    """A rung's evaluation seeds: its own count (where cost forces fewer) or ladder.seeds, from first_seed."""
    n = rung.get("seeds", cfg["ladder"]["seeds"])
    return list(range(cfg["first_seed"], cfg["first_seed"] + n))


def ladder_methods(cfg: dict, rung: dict) -> list[str]:
    """The methods run on a rung: ladder.methods, and the grid where the state is small enough."""
    lad = cfg["ladder"]
    return list(lad["methods"]) + (["grid"] if rung["dim"] <= lad["grid_max_dim"] else [])


def ladder_cells(cfg: dict, method: str) -> list[dict]:
    """The tuning grid's cells as one method sees them: every combination of ladder.tuning.grid,
    less the keys the method never reads (ELIMINATION_KEYS for A-GSBFN, LADDER_GRID_IGNORES for the
    grid), each distinct cell once, in the grid's order: [{"name", "set"}] (set: a partial
    ladder.learner)."""
    grid = dict(grid_axes(cfg["ladder"]["tuning"]["grid"]))
    ignored = {"a": ELIMINATION_KEYS, "grid": LADDER_GRID_IGNORES}.get(method, ())
    keys = [k for k in grid if k not in ignored]
    cells: dict = {}
    for values in itertools.product(*(grid[k] for k in keys)):
        changes = list(zip(keys, values))
        name = "-".join(f"{_slug(k.split('.')[-1])}-{_slug(_fmt_axis_value(v))}" for k, v in changes) or "default"
        cells.setdefault(name, {"name": name, "set": _nested(changes)})
    return list(cells.values())


def ladder_cell_config(cfg: dict, method: str, cell: str) -> dict:
    """The configuration a tuning run of one cell reads: ladder.learner with the cell laid over it."""
    for c in ladder_cells(cfg, method):
        if c["name"] == cell:
            return {"ladder": {"learner": _deep_merge(cfg["ladder"]["learner"], c["set"]),
                               "grid_max_dim": cfg["ladder"]["grid_max_dim"]}}
    raise ConfigError(f"ladder tuning cell {cell!r} of method {method!r}: not a cell of ladder.tuning.grid")


def check_rung_dim(rung: dict | None, dim: int) -> None:
    """A rung's declared state length is its env's (the grid baseline is planned from it)."""
    if rung is not None and rung["dim"] != dim:
        raise ConfigError(f"ladder.rungs ({rung['env']}).dim: {rung['dim']}, but the env's observation has {dim} entries")


def ladder_rung_config(cfg: dict, env_id: str) -> dict:
    """What the random policy's and PPO's runs on one rung read: the rung alone, the evaluation's
    episodes and the random policy's count (so that other rungs and the learner can change without
    invalidating them)."""
    lad = cfg["ladder"]
    rung = [r for r in lad["rungs"] if r["env"] == env_id]
    if not rung:
        raise ConfigError(f"{env_id!r} is not a rung of ladder.rungs ({', '.join(r['env'] for r in lad['rungs'])})")
    return {"ladder": {"learner": {"evaluation": copy.deepcopy(lad["learner"]["evaluation"])},
                       "learns": copy.deepcopy(lad["learns"]), "rungs": copy.deepcopy(rung)}}


HUMANOID_MAP_PREFIX = "hmap-"
"""Variant names of the humanoid map's cells (screened: humanoid_map.seeds x methods x trials)."""
HUMANOID_PROTOCOL_PREFIX = "hprot-"
"""Variant names of the readings run at the paper's protocol (the main seeds, both methods)."""


def humanoid_map_variants(cfg: dict) -> list[dict]:
    """The humanoid map's cells as variants: each cell's `set` over the main humanoid section,
    with humanoid_map.trials trials, on humanoid_map.seeds seeds from first_seed, for
    humanoid_map.methods."""
    hm = cfg["humanoid_map"]
    seeds_ = list(range(cfg["first_seed"], cfg["first_seed"] + hm["seeds"]))
    return [{"name": HUMANOID_MAP_PREFIX + c["name"], "task": "humanoid", "about": c.get("about", ""),
             "set": _deep_merge({"trials": hm["trials"]}, c["set"]), "methods": list(hm["methods"]),
             "seeds": seeds_, "cell": c["name"]} for c in hm["cells"]]


def humanoid_protocol_variants(cfg: dict) -> list[dict]:
    """The cells named in humanoid_map.protocol at the paper's protocol: the main runs' seeds,
    both methods, the main humanoid section's trial count (a cell's own screening `trials` is
    left out)."""
    cells = {c["name"]: c for c in cfg["humanoid_map"]["cells"]}
    out = []
    for n in cfg["humanoid_map"]["protocol"]:
        change = {k: copy.deepcopy(v) for k, v in cells[n]["set"].items() if k != "trials"}
        # A humanoid sensitivity variant making the same change with both methods is the same runs.
        same = [v for v in cfg["sensitivity"]["variants"] if v["task"] == "humanoid" and v["set"] == change
                and {"a", "ae"} <= set(v.get("methods", METHODS))]
        name = same[0]["name"] if same else HUMANOID_PROTOCOL_PREFIX + n
        out.append({"name": name, "task": "humanoid", "about": cells[n].get("about", ""), "set": change,
                    "methods": ["a", "ae"], "seeds": seeds(cfg), "cell": n})
    return out


def all_variants(cfg: dict) -> list[dict]:
    listed = list(cfg["sensitivity"]["variants"]) + map_variants(cfg) + humanoid_map_variants(cfg)
    names = {v["name"] for v in listed}
    return listed + [v for v in humanoid_protocol_variants(cfg) if v["name"] not in names]


def variant(cfg: dict, name: str) -> dict:
    """A sensitivity variant's entry (sensitivity.variants, or a cell of claim_map)."""
    for v in all_variants(cfg):
        if v["name"] == name:
            return v
    raise ConfigError(f"variant {name!r} is neither in sensitivity.variants nor a claim_map cell")


def variant_task_config(cfg: dict, name: str) -> dict:
    """The task section of a variant: the main one with the variant's `set` laid over it,
    validated like any configuration."""
    v = variant(cfg, name)
    merged = _deep_merge(cfg[v["task"]], v["set"])
    try:
        return {v["task"]: resolve_task_section(v["task"], merged)}
    except ConfigError as exc:
        raise ConfigError(f"sensitivity variant {name!r}: {exc}") from None


def yaml_text(data: dict) -> str:
    """yaml.safe_dump's text, by libyaml's emitter where PyYAML has it (the same bytes, about 4x
    faster: the Snakefile writes hundreds of derived configurations each time it is read)."""
    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False,
                     default_flow_style=None)


def write_yaml(data: dict, path: str | Path):
    atomic_write_bytes(path, yaml_text(data).encode())


def write_yaml_if_changed(data: dict, path: str | Path) -> bool:
    """write_yaml unless the file holds these bytes already (its mtime kept); whether it wrote."""
    return write_bytes_if_changed(path, yaml_text(data).encode())
