"""The ladder: the tuning choice, the summary's measures and the stated test on hand-made runs, and
`snakemake ladder` for real on the small configuration (the MuJoCo rungs when the `mujoco` extra is
installed, our PPO when the `control` extra is)."""

import importlib.util
import json
import subprocess

import numpy as np
import pytest
import yaml

from conftest import subprocess_env
from gsbfn.core import config as C
from gsbfn.core.stats import difference_interval
from gsbfn.pipeline.ladder.report import (NO_EVIDENCE, baseline, combined_verdict, ladder_claim_row, learns, learns_table,
                                          reference, returns_table, rung_verdict, where_it_stops)
from gsbfn.pipeline.ladder.summary import _check_selected, binned, first_reaching, seconds_at
from gsbfn.pipeline.ladder.tuning import select


def _tuning_run(d, cfg, seed, final, n_actor=10):
    d.mkdir(parents=True)
    run = {"env": "Pendulum-v1", "method": "a", "seed": seed, "config": cfg, "wall_time_s": 1.0,
           "summary": {"eval_return": final, "n_actor": n_actor, "n_critic": n_actor + 1, "total_steps": 100}}
    (d / "run.json").write_text(json.dumps(run))
    return d


def test_select_takes_the_cell_with_the_best_mean_over_the_tuning_seeds(tmp_path):
    base = C.resolve({})
    cells = C.ladder_cells(base, "a")[:3]
    finals = {cells[0]["name"]: (-300, -100), cells[1]["name"]: (-250, -160), cells[2]["name"]: (-190, -210)}
    dirs = []
    for c in cells:
        cfg = C.resolve(C.ladder_cell_config(base, "a", c["name"]))
        for seed, f in zip((1001, 1002), finals[c["name"]]):
            dirs.append(_tuning_run(tmp_path / c["name"] / f"seed{seed}", cfg, seed, f))
    chosen, table = select(dirs)
    # means: -200, -205, -200: the first of the two best
    assert table["selected"] == cells[0]["name"]
    assert [c["mean_final_return"] for c in table["cells"]] == [-200, -205, -200]
    assert chosen["ladder"]["learner"] == C.resolve(C.ladder_cell_config(base, "a", cells[0]["name"]))["ladder"]["learner"]
    assert table["cells"][1]["values"] == {"shape_scale": 0.5, "agent.noise.sigma": 0.3, "agent.gamma": 0.99,
                                           "network.delta_max": 0.5, "network.T_erase": 100}
    with pytest.raises(ValueError, match="a run of Pendulum-v1/ae"):
        other = _tuning_run(tmp_path / "x" / "seed1", C.resolve({}), 1, 0.0)
        run = json.loads((other / "run.json").read_text())
        (other / "run.json").write_text(json.dumps({**run, "method": "ae"}))
        select(dirs + [other])


def test_an_evaluation_run_of_another_cell_than_the_selected_one_is_refused(tmp_path):
    # A fresh clone trains a rung's missing evaluation runs with the cell its packed tuning records
    # select, and keeps those in data/: the aggregate refuses any that ran another cell.
    base = C.resolve({})
    cells = C.ladder_cells(base, "a")[:2]
    dirs = [_tuning_run(tmp_path / c["name"] / "seed1001", C.resolve(C.ladder_cell_config(base, "a", c["name"])),
                        1001, f) for c, f in zip(cells, (-100, -300))]
    _, table = select(dirs)
    ran = [{"seed": s, "config": C.resolve(C.ladder_cell_config(base, "a", cells[0]["name"]))} for s in (1, 2)]
    _check_selected(table, ran, tmp_path)
    ran[1]["config"] = C.resolve(C.ladder_cell_config(base, "a", cells[1]["name"]))
    with pytest.raises(ValueError, match=f"seed2: trained with .* but the tuning selects {cells[0]['name']}"):
        _check_selected(table, ran, tmp_path)


def test_cells_a_method_cannot_tell_apart_are_one_run_and_a_grid_is_a_list_of_axes():
    cfg = C.resolve({"ladder": {"tuning": {"grid": [{"key": "agent.gamma", "values": [0.9, 0.99]},
                                                    {"key": "network.T_erase", "values": [100, 1000]},
                                                    {"key": "network.delta_max", "values": [0.1, 0.5]}]}}})
    assert [len(C.ladder_cells(cfg, m)) for m in ("a", "ae", "grid")] == [4, 8, 2]
    assert [c["name"] for c in C.ladder_cells(cfg, "grid")] == ["gamma-0-9", "gamma-0-99"]
    assert C.ladder_cell_config(cfg, "ae", "gamma-0-99-t-erase-1000-delta-max-0-1")["ladder"]["learner"]["network"][
        "T_erase"] == 1000
    # A configfile's grid replaces the default one (it is a list): Snakemake merges mappings key by key.
    assert C.grid_axes({"a.b": [1]}) == [("a.b", [1])]
    with pytest.raises(C.ConfigError, match="ladder.tuning.grid: 'agent.gama' is not a key"):
        C.resolve({"ladder": {"tuning": {"grid": [{"key": "agent.gama", "values": [0.9]}]}}})


def test_the_threshold_is_reached_where_the_last_ten_episodes_average_it():
    returns = np.array([0.0] * 12 + [10.0] * 10 + [0.0])
    ends = np.arange(1, 24) * 5
    # the mean of the last 10 reaches 10 at episode 22 (episodes 13..22)
    assert first_reaching(returns, ends, 10.0) == (22, 110)
    assert first_reaching(returns, ends, 9.0) == (21, 105)
    assert first_reaching(returns, ends, 11.0) == (None, None)
    assert first_reaching(np.array([5.0, 5.0]), np.array([3, 6]), 5.0) == (1, 3)  # fewer than 10 at the start
    assert seconds_at([[10, 50, 2.0], [20, 100, 6.0]], 15) == 4.0 and seconds_at([[10, 50, 2.0]], 5) == 1.0
    assert seconds_at([[10, 50, None]], 5) is None


def test_learning_curves_are_binned_by_the_episodes_ends():
    ends = np.array([10, 29, 30, 95])  # bins of 2 env steps: (8, 10], (28, 30], ..., (94, 96]
    vals = np.array([1.0, 2.0, 4.0, 8.0])
    from gsbfn.pipeline.ladder import summary as S

    out = binned(ends, vals, 100)
    assert len(out) == S.CURVE_BINS
    assert out[4] == 1.0 and out[14] == 3.0 and out[15] == 3.0 and out[47] == 8.0 and np.isnan(out[0])
    assert binned(ends, vals, 100, last=True)[14] == 4.0


def _rung(final, random, anchors=(), ppo=None):
    r = {"env": "X-v0", "dim": 3, "anchors": [{"algorithm": "TD3", "score": s} for s in anchors],
         "random": {"returns": list(random)}, "methods": {"a": {"final_return": list(final)}}}
    if ppo is not None:
        r["methods"]["ppo"] = {"final_return": list(ppo)}
    return r


def test_learns_when_the_interval_of_the_gain_clears_the_margin():
    rand = [0.0] * 100
    assert reference(_rung([0], rand, anchors=(100, 50), ppo=[120, 140]))[0] == 130  # our PPO's mean beats the Zoo's
    at = learns(_rung([10.0] * 5, rand, anchors=(100,)), "a", 0.1)
    assert at["need"] == 10.0 and at["gain"].low == 10.0 and not at["learns"]  # must exceed, not equal
    above = learns(_rung([11.0] * 5, rand, anchors=(100,)), "a", 0.1)
    assert above["learns"] and above["fraction"] == pytest.approx(0.11)
    spread = _rung([0, 40, 5, 30, 2, 25], rand, anchors=(100,))
    t = learns(spread, "a", 0.1)
    assert t["gain"].low == difference_interval([0, 40, 5, 30, 2, 25], rand).low and t["learns"] == (t["gain"].low > 10)



def test_a_policy_that_keeps_still_does_not_learn_where_random_does_worse():
    """MountainCarContinuous's case: random -33, doing nothing 0 (no action, no cost), a learner that
    ends near 0 has learned to keep still. Against random alone it would "learn"; against the better
    of random and do-nothing it does not."""
    still = _rung([-0.01, -0.02, 0.0, -0.01, -0.03], [-33.0] * 100, anchors=(90.0,))
    assert learns(still, "a", 0.1)["learns"]  # the old rule: 33 over random clears 0.1 x 123
    still["idle"] = {"returns": [0.0] * 10}
    assert baseline(still)[0] == "idle"
    t = learns(still, "a", 0.1)
    assert t["baseline"] == "idle" and t["need"] == pytest.approx(9.0) and not t["learns"]
    assert t["gain"].value == pytest.approx(-0.014) and t["fraction"] == pytest.approx(-0.014 / 90)
    # The do-nothing policy is one constant on the runs' own episodes: only the runs are resampled.
    moving = _rung([12.0, 15.0, 11.0, 14.0, 13.0], [-33.0] * 100, anchors=(90.0,))
    moving["idle"] = {"returns": [1.0, 3.0] * 5}
    t = learns(moving, "a", 0.1)
    assert t["learns"] and t["need"] == pytest.approx(0.1 * (90 - 2)) and t["gain"].value == pytest.approx(11.0)
    # Where random does better than keeping still, random stays the baseline.
    moving["idle"] = {"returns": [-50.0] * 10}
    assert learns(moving, "a", 0.1)["baseline"] == "random"


def test_a_difference_between_two_failures_is_no_evidence_and_partly_has_one_meaning():
    summary = _summary([("Low-v0", 2, [50.0, 52.0, 48.0, 51.0], [60.0, 62.0, 61.0, 59.0]),
                        ("Big-v0", 8, [1.0, 2.0, 1.5, 1.0], [4.0, 5.0, 4.5, 4.0])])
    _, verdicts = learns_table(summary)
    assert verdicts["a"] == {"Low-v0": True, "Big-v0": False} and verdicts["ae"] == {"Low-v0": True, "Big-v0": False}
    rows = {line.split(" | ")[0][2:]: line.split(" | ")[-1] for line in returns_table(summary)[2:]}
    assert rows == {"Low-v0": "**reproduced** |", "Big-v0": f"**{NO_EVIDENCE}** |"}  # AE above A on both
    from gsbfn.core.stats import Estimate
    up = Estimate(3.0, 1.0, 5.0)
    assert rung_verdict("Big-v0", up, verdicts) == NO_EVIDENCE and rung_verdict("Low-v0", up, verdicts) == "reproduced"
    assert rung_verdict("Big-v0", up, {"a": {"Big-v0": False}, "ae": {"Big-v0": True}}) == "reproduced"
    assert combined_verdict([NO_EVIDENCE, "reproduced"]) == "reproduced"
    assert combined_verdict(["reproduced", "partly"]) == "partly"
    assert combined_verdict(["partly", "not reproduced"]) == "not reproduced"
    assert combined_verdict([NO_EVIDENCE, NO_EVIDENCE]) == NO_EVIDENCE

def _summary(rungs):
    """A ladder summary of hand-made rungs: name, state dim, A's and AE's final returns."""
    out = []
    for env, dim, a, ae in rungs:
        out.append({"env": env, "dim": dim, "budget": 1000, "anchors": [{"algorithm": "TD3", "score": 100.0}],
                    "random": {"returns": [0.0] * 100, "mean_return": 0.0},
                    "methods": {"a": {"final_return": a, "seeds": list(range(1, len(a) + 1))},
                                "ae": {"final_return": ae, "seeds": list(range(1, len(ae) + 1))}}})
    return {"rungs": out, "learns": {"margin": 0.1}}


def test_an_interval_quoted_in_the_headline_is_the_one_of_ladder_md(tmp_path):
    """AE − A on an 8-D rung: the main report's headline row and ladder.md's table give one
    bootstrap interval, whatever the rung's position among the rungs; and the row says whether the
    methods learn there at all."""
    rng = np.random.default_rng(3)
    summary = _summary([("Low-v0", 2, list(rng.normal(50, 10, 8)), list(rng.normal(60, 10, 8))),
                        ("Big-v0", 8, list(rng.normal(2, 1, 8)), list(rng.normal(4, 1, 8)))])
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(summary))
    row = ladder_claim_row(path)
    table_row = next(line for line in returns_table(summary) if line.startswith("| Big-v0 |"))
    interval = table_row.split(" | ")[-2]
    assert f"Big-v0 (8-D) AE − A {interval}: " in row
    assert "(neither learns there within its budget)" in row  # 2-4 of the way to 100: below the margin


def test_the_summary_in_words_never_says_not_on_none():
    summary = _summary([("Low-v0", 2, [50.0, 60.0], [55.0, 65.0]), ("Big-v0", 8, [1.0, 2.0], [50.0, 60.0])])
    every = where_it_stops(summary, {"a": {"Low-v0": True, "Big-v0": True}}, {})
    assert every[0] == "- **A-GSBFN** learns on every rung it ran: Low-v0 (2-D), Big-v0 (8-D)."
    none = where_it_stops(summary, {"a": {"Low-v0": False, "Big-v0": False}}, {})
    assert none[0] == "- **A-GSBFN** learns on no rung: not on Low-v0 (2-D), Big-v0 (8-D)."
    assert not any("none" in line for line in every + none)
    mixed = where_it_stops(summary, {"a": {"Low-v0": True, "Big-v0": False}, "ae": {"Low-v0": True, "Big-v0": True}}, {})
    assert mixed[0].endswith("The first rung it fails is 8-D; it learns on no rung above it.")
    assert "Big-v0 (8-D)" in mixed[-1] and "(only AE-GSBFN learns there)" in mixed[-1]


# ---------------------------------------------------------------------- the pipeline, for real
def _have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


@pytest.fixture(scope="module")
def smoke(root, tmp_path_factory):
    """`snakemake -j2 ladder` on configs/small.yaml, without the rungs or PPO whose extra is missing."""
    work = tmp_path_factory.mktemp("ladder")
    small = yaml.safe_load((root / "configs" / "small.yaml").read_text())
    mujoco, control = _have("mujoco") and _have("imageio"), _have("stable_baselines3") and _have("torch")
    lad = small["ladder"]
    lad["rungs"] = [r for r in lad["rungs"] if r.get("extra") != "mujoco" or mujoco]
    # (the ablation's rungs are the ladder's: the configuration refuses any other)
    small["ablation"]["rungs"] = [r for r in small["ablation"]["rungs"] if r["env"] in {x["env"] for x in lad["rungs"]}]
    if not control:
        lad["ppo_seeds"] = 0
    print(f"smoke ladder: MuJoCo rungs {'on' if mujoco else 'off (no mujoco extra)'}, "
          f"PPO {'on' if control else 'off (no control extra)'}")
    cfg = work / "ladder-small.yaml"
    cfg.write_text(yaml.safe_dump(small, sort_keys=False))
    cmd = ["snakemake", "-s", str(root / "Snakefile"), "-d", str(work), "-j2", "ladder", "--configfile", str(cfg)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=subprocess_env(), timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work, C.load(cfg), control


@pytest.mark.slow  # the smoke ladder, with its MuJoCo rungs and PPO when their extras are there
def test_the_smoke_ladder_writes_its_report_from_its_runs(smoke):
    work, cfg, control = smoke
    md = (work / "paper_report-small" / "ladder.md").read_text()
    png = (work / "figures-small" / "ladder.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and "](../figures-small/ladder.png)" in md
    summary = json.loads((work / "results-small" / "ladder" / "summary.json").read_text())
    assert [r["env"] for r in summary["rungs"]] == [r["env"] for r in cfg["ladder"]["rungs"]]
    for r in summary["rungs"]:
        row = next(line for line in md.splitlines() if line.startswith(f"| {r['env']} | {r['dim']} | {r['budget']:,} |"))
        for m in C.ladder_methods(cfg, C.ladder_rung(cfg, r["env"])):
            run = json.loads((work / "results-small" / "ladder" / r["env"] / m / "seed1" / "run.json").read_text())
            assert r["methods"][m]["final_return"] == [run["summary"]["eval_return"]]
            assert run["summary"]["total_steps"] == r["budget"]
            # the evaluation runs read the selected cell's configuration
            table = json.loads((work / "results-small" / "ladder" / r["env"] / m / "tuning.json").read_text())
            best = max(table["cells"], key=lambda c: c["mean_final_return"])
            assert table["selected"] == best["cell"] and C.grid_values(run["config"]) == best["values"]
        a = r["methods"]["a"]["final_return"][0]
        assert f"| {_fmt(a)} [{_fmt(a)}, {_fmt(a)}] (1) |" in row
        assert ("ppo" in r["methods"]) == control
    assert "## Tuning" in md and "## Cost" in md and "## The project's own tasks as rungs" in md


def _fmt(v):
    from gsbfn.pipeline.ladder.report import _n

    return _n(v)
