"""Each method's parameters on a rung, chosen from the tuning grid (ladder.tuning) on the tuning
seeds: the cell with the best mean final return (the noise-free evaluation's mean return) over
those seeds, the first such cell in the grid's order on a tie."""

from __future__ import annotations

import json
from pathlib import Path

from ...core import config as C
from ...core.files import json_bytes, write_bytes_if_changed


def select(run_dirs: list[Path]) -> tuple[dict, dict]:
    """The tuning runs of one (rung, method), each in .../{cell}/seed{N}: the chosen cell's
    configuration (what the evaluation runs read) and the table of every cell."""
    cells: dict[str, dict] = {}
    env = method = None
    for d in run_dirs:
        d = Path(d)
        run = json.loads((d / "run.json").read_text())
        if env is None:
            env, method = run["env"], run["method"]
        if (run["env"], run["method"]) != (env, method):
            raise ValueError(f"{d}: a run of {run['env']}/{run['method']}, the others are of {env}/{method}")
        cell = cells.setdefault(d.parent.name, {"cell": d.parent.name, "values": C.grid_values(run["config"]),
                                                "learner": run["config"]["ladder"]["learner"],
                                                "grid_max_dim": run["config"]["ladder"]["grid_max_dim"],
                                                "seeds": [], "final_return": [], "n_actor": [], "n_critic": [],
                                                "env_steps": [], "wall_time_s": []})
        s = run["summary"]
        cell["seeds"].append(run["seed"])
        cell["final_return"].append(s["eval_return"])
        cell["n_actor"].append(s["n_actor"])
        cell["n_critic"].append(s["n_critic"])
        cell["env_steps"].append(s["total_steps"])
        cell["wall_time_s"].append(run["wall_time_s"])
    if not cells:
        raise ValueError("no tuning runs")
    for c in cells.values():
        c["mean_final_return"] = sum(c["final_return"]) / len(c["final_return"])
    best = max(cells.values(), key=lambda c: c["mean_final_return"])  # (max keeps the first of equals)
    table = {"env": env, "method": method, "selected": best["cell"],
             "cells": [{k: v for k, v in c.items() if k not in ("learner", "grid_max_dim")} for c in cells.values()]}
    chosen = {"ladder": {"learner": best["learner"], "grid_max_dim": best["grid_max_dim"]}}
    return chosen, table


def write_selection(run_dirs: list[Path], out_config: Path, out_table: Path) -> dict:
    """The selection's two files, each written only where it does not hold its bytes already (the
    Snakefile writes them when read, once the tuning records are all packed)."""
    chosen, table = select(run_dirs)
    C.write_yaml_if_changed(chosen, out_config)
    write_bytes_if_changed(out_table, json_bytes(table))
    return table
