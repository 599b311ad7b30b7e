"""The ablation's cells, seeds and runs, and the configuration each run reads, from the validated
configuration (config.yaml's `ablation` section) and the ladder's selection.

A rung's cell is the ladder's chosen cell of (rung, learner) (the `ladder` section gsbfn ladder
select writes) with one level of each factor laid over its agent section: the actor trace
(agent.actor_trace set, or left out: Eq. 4 as printed) and the horizon (agent.gamma, agent.lambda).
Nothing else changes, so that a difference between two cells is the factor's. The humanoid's cells
are a positive-control reading with and without the actor trace."""

from __future__ import annotations

import copy
import json
from pathlib import Path

from ...core import config as C
from ..positive_control import spec as pc_spec

TRACE_KEYS = ("actor_trace", "actor_lambda")


def _slug_number(v: float) -> str:
    return C._slug(C._fmt_axis_value(v))


def trace_levels(cfg: dict) -> list[dict]:
    """The actor-trace factor's levels: [{"name", "agent"}] (agent: the keys an on level sets)."""
    ab = cfg["ablation"]
    out = []
    for on in ab["actor_trace"]:
        agent = {"actor_trace": True} if on else {}
        name = "trace-on" if on else "trace-off"
        if on and "actor_lambda" in ab:
            agent["actor_lambda"] = ab["actor_lambda"]
            name += f"-la-{_slug_number(ab['actor_lambda'])}"
        out.append({"name": name, "on": on, "agent": agent})
    return out


def cells(cfg: dict) -> list[dict]:
    """A rung's cells, trace-major: [{"name", "trace", "horizon", "agent"}]. A cell's name spells
    its values, so that a changed level is a new cell (and new runs), never a stale one."""
    out = []
    for t in trace_levels(cfg):
        for h in cfg["ablation"]["horizons"]:
            hname = f"gamma-{_slug_number(h['gamma'])}-lambda-{_slug_number(h['lambda'])}"
            out.append({"name": f"{t['name']}-{hname}", "trace": t["name"], "on": t["on"], "horizon": hname,
                        "gamma": h["gamma"], "lambda": h["lambda"],
                        "agent": {"gamma": h["gamma"], "lambda": h["lambda"], **t["agent"]}})
    return out


def rung_envs(cfg: dict) -> list[str]:
    return [r["env"] for r in cfg["ablation"]["rungs"]]


def rung_methods(cfg: dict, env: str) -> list[str]:
    """The ladder's learners on the rung: ladder.methods and the grid where the state is small enough."""
    return C.ladder_methods(cfg, C.ladder_rung(cfg, env))


def rung_seeds(cfg: dict, env: str) -> list[int]:
    """The rung's first `seeds` evaluation seeds of the ladder (the first alone in a screen)."""
    n = 1 if cfg["ablation"]["screen"] else next(r["seeds"] for r in cfg["ablation"]["rungs"] if r["env"] == env)
    return C.ladder_seeds(cfg, C.ladder_rung(cfg, env))[:n]


def humanoid_seeds(cfg: dict) -> list[int]:
    h = cfg["ablation"]["humanoid"]
    n = min(1, h["seeds"]) if cfg["ablation"]["screen"] else h["seeds"]
    return list(range(cfg["first_seed"], cfg["first_seed"] + n))


def humanoid_methods(cfg: dict) -> list[str]:
    return list(cfg["ablation"]["humanoid"]["methods"]) if humanoid_seeds(cfg) else []


def with_cell(chosen: dict, agent: dict) -> dict:
    """The ladder's chosen configuration ({"ladder": {"learner", ...}}) with a cell's agent keys laid
    over it. An off cell leaves the trace keys out (absent is off: an explicit false would train
    the same bytes under another hash)."""
    out = copy.deepcopy(chosen)
    learner_agent = out["ladder"]["learner"].setdefault("agent", {})
    for k in TRACE_KEYS:
        learner_agent.pop(k, None)
    learner_agent.update(copy.deepcopy(agent))
    return out


def cell_config(chosen: dict, cfg: dict, cell: str) -> dict:
    """A rung cell's configuration: the ladder's chosen one (read from its file) with the cell laid over."""
    c = next((c for c in cells(cfg) if c["name"] == cell), None)
    if c is None:
        raise C.ConfigError(f"ablation cell {cell!r}: not a cell of ablation.actor_trace x ablation.horizons "
                            f"({', '.join(c['name'] for c in cells(cfg))})")
    return with_cell(chosen, c["agent"])


def humanoid_config(cfg: dict, trace: str) -> dict:
    """A humanoid cell's configuration: the reading's humanoid section, the trace level laid over it."""
    level = next((t for t in trace_levels(cfg) if t["name"] == trace), None)
    if level is None:
        raise C.ConfigError(f"ablation humanoid cell {trace!r}: not a level of ablation.actor_trace")
    section = pc_spec.reading_task_config(cfg, cfg["ablation"]["humanoid"]["reading"])
    for k in TRACE_KEYS:
        section["agent"].pop(k, None)
    section["agent"].update(level["agent"])
    return {"humanoid": section}


def rung_runs(cfg: dict) -> list[tuple[str, str, str, int]]:
    """Every rung run: (env, method, cell, seed)."""
    return [(env, m, c["name"], s) for env in rung_envs(cfg) for m in rung_methods(cfg, env)
            for c in cells(cfg) for s in rung_seeds(cfg, env)]


def humanoid_runs(cfg: dict) -> list[tuple[str, str, int]]:
    """Every humanoid run: (method, trace level, seed)."""
    return [(m, t["name"], s) for m in humanoid_methods(cfg) for t in trace_levels(cfg) for s in humanoid_seeds(cfg)]


def check(cfg: dict) -> None:
    """What the schema cannot say: each rung is a ladder rung, with at most the ladder's evaluation
    seeds there; every cell gives a valid learner; the humanoid's reading exists."""
    ab = cfg["ablation"]
    envs = rung_envs(cfg)
    for i, r in enumerate(ab["rungs"]):
        rung = C.ladder_rung(cfg, r["env"])
        if rung is None:
            raise C.ConfigError(f"ablation.rungs[{i}].env: {r['env']!r} is not a rung of ladder.rungs "
                                f"({', '.join(x['env'] for x in cfg['ladder']['rungs'])})")
        if envs.index(r["env"]) != i:
            raise C.ConfigError(f"ablation.rungs[{i}].env: {r['env']} is a rung already (rungs[{envs.index(r['env'])}])")
        have = len(C.ladder_seeds(cfg, rung))
        if r["seeds"] > have:
            raise C.ConfigError(f"ablation.rungs[{i}].seeds: {r['seeds']}, but the ladder has {have} evaluation "
                                f"seeds on {r['env']}: the ablation runs on the ladder's seeds")
    for c in cells(cfg):
        learner = with_cell({"ladder": {"learner": cfg["ladder"]["learner"]}}, c["agent"])["ladder"]["learner"]
        errors = list(C._section_validator("ladder").iter_errors({**cfg["ladder"], "learner": learner}))
        if errors:
            raise C.ConfigError(f"ablation cell {c['name']}: not a valid ladder.learner: {errors[0].message}")
    if ab["humanoid"]["seeds"]:
        pc_spec.reading(cfg, ab["humanoid"]["reading"])
        for t in trace_levels(cfg):
            humanoid_config(cfg, t["name"])


def cost_estimate(cfg: dict, ladder_data: Path, humanoid_data: Path, ablation_data: Path | None = None) -> dict:
    """Seconds of the ablation's runs that ablation_data (its packed runs) lacks, per (rung, method):
    each missing run priced at the mean wall time of the ablation's own runs of its cell in
    ablation_data, else of the runs it repeats: the ladder's evaluation runs of the rung and method in
    ladder_data (the same budget), the humanoid's main runs of the method in humanoid_data (the same
    protocol); None where none is there."""
    def walls(d: Path) -> list[float]:
        return [json.loads(p.read_text())["wall_time_s"] for p in sorted(Path(d).glob("seed*/run.json"))]

    def mean(xs: list[float]) -> float | None:
        return sum(xs) / len(xs) if xs else None

    def row(where: str, method: str, groups: list[tuple[str, list[int]]], repeated: Path) -> dict:
        """groups: (the cell's folder under ablation_data, its seeds)."""
        fallback, done, left, unpriced, by = mean(walls(repeated)), 0, 0.0, 0, set()
        for cell, seeds in groups:
            d = None if ablation_data is None else Path(ablation_data) / cell
            have = [] if d is None else [s for s in seeds if (d / f"seed{s}" / "run.json").exists()]
            done += len(have)
            per = mean(walls(d)) if have else fallback
            missing = len(seeds) - len(have)
            if missing and per is None:
                unpriced += missing
            elif missing:
                left += per * missing
                by.add("the ablation's" if have else "the repeated")
        n = sum(len(seeds) for _, seeds in groups)
        return {"where": where, "method": method, "runs": n, "done": done, "seconds": None if unpriced else left,
                "priced_by": " and ".join(sorted(by))}

    rows = []
    for env in rung_envs(cfg):
        for m in rung_methods(cfg, env):
            rows.append(row(env, m, [(f"{env}/{m}/{c['name']}", rung_seeds(cfg, env)) for c in cells(cfg)],
                            Path(ladder_data) / env / m))
    for m in humanoid_methods(cfg):
        rows.append(row("humanoid", m, [(f"humanoid/{m}/{t['name']}", humanoid_seeds(cfg)) for t in trace_levels(cfg)],
                        Path(humanoid_data) / m))
    known = [r["seconds"] for r in rows if r["seconds"] is not None]
    return {"rows": rows, "seconds": sum(known), "unmeasured": [f"{r['where']}/{r['method']}" for r in rows
                                                               if r["seconds"] is None]}
