"""The humanoid map's numbers from tiny hand-made summaries and curves (known answers)."""

import json

import numpy as np
import pytest

from gsbfn.core import config as C
from gsbfn.pipeline.humanoid_map import map_summary, outcome
from gsbfn.pipeline.units import unit_spread


def cell(success, max_height, stage_firsts, walls=(60.0, 120.0)):
    """A two-run, five-trial cell of A-GSBFN."""
    summary = {"methods": {"a": {
        "seeds": [1, 2], "trials": 5, "criterion": "greedy_rollout", "success": success,
        "first_stage_trial": stage_firsts, "n_actor": [10, 30], "mean_steps_last_tenth": [100.0, 300.0],
        "total_steps": [1000, 3000], "wall_time_s": list(walls)}}}
    curves = {"a_success": np.array([[0, 0, 0, 1, 0], [0, 0, 0, 0, 0]], float),
              "a_max_height": np.asarray(max_height, float)}
    return summary, curves


def test_outcome_of_a_cell():
    s, c = cell([True, False], [[0.26, 0.30, 0.33, 0.35, 0.27], [0.25, 0.25, 0.26, 0.25, 0.25]],
                {"1": [1, 2], "2": [3, None], "3": [None, None]})
    o = outcome(s, c, "a")
    assert (o["runs"], o["stood"], o["stood_any_trial"]) == (2, 1, 1)
    assert o["stood_last_tenth"] == 0.0  # the last tenth of 5 trials is the last trial
    assert o["max_height_best"] == pytest.approx((0.35 + 0.26) / 2)
    assert o["max_height_last_tenth"] == pytest.approx((0.27 + 0.25) / 2)
    assert o["stages"] == {1: 2, 2: 1, 3: 0}
    assert (o["n_actor"], o["steps_last_tenth"], o["total_steps"], o["wall_s"]) == (20.0, 200.0, 4000, 180.0)
    s["methods"]["a"]["wall_time_s"] = [60.0, None]  # a run resumed from a checkpoint without its time
    assert outcome(s, c, "a")["wall_s"] is None


def test_map_summary_in_words():
    s, c = cell([False, False], [[0.26] * 5, [0.25, 0.30, 0.25, 0.25, 0.25]], {"1": [1, 1], "2": [None, 2], "3": [None, None]})
    flat = {"name": "flat", "outcomes": {"a": outcome(s, c, "a")}}
    s2, c2 = cell([True, False], [[0.35] * 5, [0.26] * 5], {"1": [None, 1], "2": [1, None], "3": [4, None]})
    up = {"name": "up", "outcomes": {"a": outcome(s2, c2, "a")}}
    assert map_summary([flat, up]) == (
        "Over all 2 cells, 1 of 4 runs stand after training and 2 stood in some training trial. The highest breast "
        "height, as a mean over a cell's runs of each run's best trial, is 0.305 m (up, A-GSBFN); stage ii (rose, "
        "then fell forward) appears in 2 cells (flat, up).")


def test_unit_spread_counts_allocations_by_stage(tmp_path):
    """On packed runs (data/: their centres' percentiles in run.json, pipeline/data.py)."""
    rng = np.random.default_rng(0)
    for seed in (1, 2):
        d = tmp_path / f"seed{seed}"
        d.mkdir()
        pct = np.percentile(rng.normal(size=(20, 8)) + seed, [5, 50, 95], axis=0).tolist()
        (d / "run.json").write_text(json.dumps({"method": "a", "seed": seed, "actor_centre_percentiles": pct}))
        rows = ["trial,stage,alloc_actor", "1,1,5", "2,2,3", "3,2,1", "4,0,0"]
        (d / "trials.csv").write_text("\n".join(rows) + "\n")
    out = unit_spread([tmp_path / "seed1", tmp_path / "seed2"])["a"]
    assert out["runs"] == 2 and out["trials"] == 8 and out["alloc"] == 18
    assert out["stage_trials"] == [2, 2, 4, 0] and out["stage_alloc"] == [0, 10, 8, 0]
    p = np.array(out["centre_percentiles"])
    assert p.shape == (3, 8) and np.all(p[0] < p[1]) and np.all(p[1] < p[2])


def test_humanoid_map_config_errors_name_the_cell():
    with pytest.raises(C.ConfigError, match=r"humanoid_map.cells\[0\] \(x\).set: humanoid.env.reward_scale"):
        C.resolve({"humanoid_map": {"cells": [{"name": "x", "set": {"env": {"reward_scale": "weird"}}}]}})
    with pytest.raises(C.ConfigError, match="humanoid_map.protocol: 'nope' is not a cell"):
        C.resolve({"humanoid_map": {"protocol": ["nope"]}})
    with pytest.raises(C.ConfigError, match="names must be unique"):
        C.resolve({"humanoid_map": {"cells": [{"name": "x", "set": {}}, {"name": "x", "set": {}}]}})
    cfg = C.resolve({"humanoid_map": {"seeds": 2, "trials": 7, "cells": [
        {"name": "x", "set": {}}, {"name": "y", "set": {"trials": 3, "agent": {"gamma_per": "second"}}}],
        "protocol": ["y"]}})
    hm = {v["cell"]: v for v in C.humanoid_map_variants(cfg)}
    assert hm["x"]["set"] == {"trials": 7} and hm["y"]["set"]["trials"] == 3 and hm["x"]["seeds"] == [1, 2]
    (prot,) = C.humanoid_protocol_variants(cfg)
    assert prot["name"] == "hprot-y" and prot["methods"] == ["a", "ae"] and prot["seeds"] == list(range(1, 21))
    assert "trials" not in prot["set"]  # the paper's protocol: humanoid.trials
    assert C.variant_task_config(cfg, "hmap-y")["humanoid"]["agent"]["gamma_per"] == "second"
    # A protocol reading equal to a humanoid sensitivity variant is that variant's runs.
    pitch = {"network": {"shape": [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 1.0, 0.3]}}
    cfg = C.resolve({"humanoid_map": {"cells": [{"name": "p", "set": {"trials": 5, **pitch}}], "protocol": ["p"]}})
    (prot,) = C.humanoid_protocol_variants(cfg)
    assert prot["name"] == "pitch-m-small" and prot["cell"] == "p" and prot["set"] == pitch
    assert [v["name"] for v in C.all_variants(cfg)].count("pitch-m-small") == 1


def test_the_positive_control_covers_a_protocol_reading_that_changes_only_the_learner():
    """A protocol reading that changes only GSBFN's networks (M's pitch pair) has PPO's main runs as
    its control; one that changes the reward's scale has none unless a PPO reading matches it."""
    from gsbfn.pipeline.positive_control.spec import map_protocol_note

    pitch = {"network": {"shape": [2.0, 0.57] * 3 + [1.0, 0.3]}}
    rate = {"env": {"reward_scale": "rate"}, "agent": {"gamma_per": "second"}}
    cells = [{"name": "p", "set": pitch}, {"name": "r", "set": rate}]
    main_only = {"readings": [{"name": "main", "set": {}}], "runs": [{"learner": "ppo", "reading": "main"}]}
    note = map_protocol_note(C.resolve({"humanoid_map": {"cells": cells, "protocol": ["p", "r"]},
                                        "positive_control": main_only}))
    assert "`p` changes only the GSBFN learner (the env and γ per control step are those of reading `main`)" in note
    assert "`r` changes the env or the discount, and no reading of `positive_control.readings` matches it" in note
    covered = C.resolve({"humanoid_map": {"cells": cells, "protocol": ["r"]},
                         "positive_control": {"readings": [{"name": "main", "set": {}}, {"name": "rs", "set": rate}]}})
    assert "`r` changes only the GSBFN learner" in map_protocol_note(covered) and "reading `rs`" in map_protocol_note(covered)
    assert map_protocol_note(C.resolve({"humanoid_map": {"cells": cells, "protocol": []}})) is None
    # config.yaml's own readings include a rate reading (rate-gl-s-dmax: gamma per second too), which covers r
    assert "`r` changes only the GSBFN learner" in map_protocol_note(
        C.resolve({"humanoid_map": {"cells": cells, "protocol": ["r"]}}))
