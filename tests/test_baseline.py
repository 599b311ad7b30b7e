"""The fixed-grid baseline (method "grid"): the covering grid, the grid runs, their report."""

import math

import numpy as np
import pytest

from gsbfn.core import config as C
from gsbfn.learner.grid import CoveringGrid, covering_grid, max_activation
from gsbfn.run.spec import humanoid_grid, make_run_spec, maze_grid, run_spec
from gsbfn.run.train import train
from gsbfn.run.trial import NoiseSource, make_agent, make_task, run_trial
from gsbfn.tasks.maze.compiled import run_maze_trial


# ---------------------------------------------------------------------- the grid
def test_maze_grid_by_hand():
    # 1/2 * 2 * (4 h / 2)^2 = ln(1/0.4)  ->  h = sqrt(ln 2.5) / 2 = 0.4786; 7 / h = 14.63 -> 15 cells.
    g = covering_grid((0.0, 0.0), (7.0, 7.0), (4.0, 4.0), 0.4)
    assert g.shape == (15, 15) and g.count == 225
    assert g.spacing == pytest.approx((7 / 15, 7 / 15), abs=1e-15)
    assert g.axes[0][0] == pytest.approx(7 / 30) and g.axes[0][-1] == pytest.approx(7 - 7 / 30)
    c = g.centres()
    assert c.shape == (225, 2) and np.array_equal(c[1], [7 / 30, 7 / 30 + 7 / 15])  # last axis fastest
    assert maze_grid(C.resolve({})["maze"]).count == 225


def test_grid_count_in_8d_by_hand():
    # d = 8, a_min = e^-2: m_j h_j / 2 = sqrt(2 * 2 / 8) = 1/sqrt(2), so h_j = sqrt(2) / m_j.
    m = np.array([1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0])
    low, high = np.zeros(8), np.full(8, 3.0)
    g = covering_grid(low, high, m, math.exp(-2.0))
    # 3 / sqrt(2) = 2.12 -> 3 cells; 3 / (sqrt(2) / 2) = 4.24 -> 5 cells.
    assert g.shape == (3, 5) * 4 and g.count == 15**4


def test_humanoid_count_from_the_config():
    cfg = C.resolve({})
    g = humanoid_grid(cfg)
    # angles with m = 2: h <= 0.957 / 2 rad; rates with m = 0.57: h <= 0.957 / 0.57 = 1.68 rad/s.
    assert g.shape == (7, 11, 5, 11, 5, 11, 7, 11) and g.count == 17_935_225
    narrow = C.resolve({"baseline": {"humanoid_box": [[-0.1, 0.1]] * 8}})
    assert humanoid_grid(narrow).count == 1


def test_default_box_is_the_models_limits_and_the_commanded_speed():
    from gsbfn.tasks.humanoid.model import HOAP1

    cfg = C.resolve({})
    box = cfg["baseline"]["humanoid_box"]
    speed = cfg["humanoid"]["env"]["u_max"] / cfg["humanoid"]["env"]["dt"]
    for i, lim in ((0, HOAP1.lim_hip_pitch), (2, HOAP1.lim_knee), (4, HOAP1.lim_ankle_pitch)):
        assert box[i] == pytest.approx(list(lim), abs=1e-12)
    for i in (1, 3, 5, 7):
        assert box[i] == pytest.approx([-speed, speed], abs=1e-12)
    assert box[6] == pytest.approx([-math.pi / 2, math.pi / 2])


@pytest.mark.parametrize("dim,a_min", [(1, 0.4), (2, 0.4), (3, 0.6), (4, 0.4)])
def test_every_state_is_covered_and_a_coarser_grid_is_not(dim, a_min):
    rng = np.random.default_rng(dim)
    m = rng.uniform(0.5, 4.0, dim)
    low = rng.uniform(-2.0, 0.0, dim)
    high = low + rng.uniform(1.0, 4.0, dim)
    g = covering_grid(low, high, m, a_min)
    pts = rng.uniform(low, high, (4000, dim))
    corners = np.array(np.meshgrid(*[[lo, hi] for lo, hi in zip(low, high)], indexing="ij")).reshape(dim, -1).T
    assert np.all(max_activation(g.centres(), np.vstack([pts, corners]), m) >= a_min * (1 - 1e-12))
    # One cell fewer along every dimension: each spacing exceeds the bound, so the corner shared by
    # the first cells is left below a_min.
    coarse_axes, corner = [], []
    for lo, hi, n in zip(low, high, g.shape):
        if n == 1:
            pytest.skip("a dimension with one cell cannot be made coarser")
        step = (hi - lo) / (n - 1)
        coarse_axes.append(lo + step * (np.arange(n - 1) + 0.5))
        corner.append(lo + step)
    coarse = CoveringGrid(tuple(coarse_axes), ())
    assert max_activation(coarse.centres(), np.array([corner]), m)[0] < a_min


def test_bad_grid_inputs_are_refused():
    with pytest.raises(ValueError, match="low < high"):
        covering_grid((0.0, 1.0), (1.0, 1.0), (1.0, 1.0), 0.4)
    with pytest.raises(ValueError, match="a_min"):
        covering_grid((0.0,), (1.0,), (1.0,), 1.0)
    with pytest.raises(ValueError, match="one entry per dimension"):
        covering_grid((0.0,), (1.0,), (1.0, 2.0), 0.4)


# ---------------------------------------------------------------------- the configuration
def test_bad_baseline_config_names_the_key():
    with pytest.raises(C.ConfigError, match=r"baseline.humanoid_box\[2\]: \[1.0, 0.5\] must have low < high"):
        C.resolve({"baseline": {"humanoid_box": [[0, 1]] * 2 + [[1.0, 0.5]] + [[0, 1]] * 5}})
    with pytest.raises(C.ConfigError, match="baseline.humanoid_box"):
        C.resolve({"baseline": {"humanoid_box": [[0, 1]] * 7}})
    with pytest.raises(C.ConfigError, match="baseline.humanoid_box.0"):
        C.resolve({"baseline": {"humanoid_box": [[0, 1, 2]] + [[0, 1]] * 7}})
    with pytest.raises(C.ConfigError, match="baseline: Additional properties are not allowed .'box'"):
        C.resolve({"baseline": {"box": 1}})


def test_grid_method_is_refused_for_the_humanoid():
    cfg = C.resolve({})
    with pytest.raises(C.ConfigError, match="method 'grid' is defined for the maze only: the humanoid's grid "
                                            "would need 17,935,225 units"):
        run_spec(cfg, "humanoid", "grid", 1)


# ---------------------------------------------------------------------- grid runs
def _grid(backend_cap=8):
    cfg = C.resolve({"maze": {"network": {"initial_capacity": backend_cap, "growth_block": backend_cap}}})
    spec = run_spec(cfg, "maze", "grid", 1)
    tk = make_task(spec)
    agent = make_agent(spec, 2)
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, agent.k, np.random.default_rng(3))
    return cfg, tk, agent, noise


def test_grid_agent_starts_on_the_grid_and_never_changes_its_units():
    cfg, tk, agent, noise = _grid()
    want = maze_grid(cfg["maze"]).centres()
    for net in (agent.actor, agent.critic):
        assert net.n == 225 and np.array_equal(net.centres(), want) and not net.weights().any()
        assert net.params.a_min == 0.0 and not net.params.eliminate
    for trial in (1, 2, 3):
        res = run_trial(tk, agent, noise.trial(), True, trial=trial)
        assert res.events == [] and set(res.counts.values()) == {0}
    for net in (agent.actor, agent.critic):
        assert net.n == 225 and np.array_equal(net.centres(), want) and list(net.ids[:225]) == list(range(225))
    assert np.abs(agent.actor.weights()).max() > 0 and np.abs(agent.critic.weights()).max() > 0  # it learned


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
def test_compiled_grid_trials_agree_with_the_reference(backend):
    """The tolerance of tests/test_kernels.py ('stop' walls): TOL = 1e-6 max(1, |x|)."""
    _, t_ref, ref, noise_ref = _grid()
    _, t_fast, fast, noise_fast = _grid()

    def close(x, want):
        return np.all(np.abs(np.asarray(x) - want) <= 1e-6 * np.maximum(1.0, np.abs(want)))

    for trial in (1, 2):
        z = noise_ref.trial()
        assert np.array_equal(z, noise_fast.trial())
        a = run_trial(t_ref, ref, z, True, trial=trial)
        b = run_maze_trial(t_fast, fast, z, True, trial=trial, backend=backend)
        assert (a.steps, a.success, a.counts, a.events) == (b.steps, b.success, b.counts, b.events) and a.steps > 100
        assert close(b.ret, a.ret) and close(b.path, a.path) and close(b.rewards, a.rewards)
    da, db = ref.state_dict(), fast.state_dict()
    for key in da:
        assert da[key].shape == db[key].shape, key
        assert close(db[key], da[key]) if da[key].dtype.kind == "f" else np.array_equal(da[key], db[key]), key
    assert fast.actor.n == fast.critic.n == 225


def test_grid_run_files_and_determinism(tmp_path):
    cfg = C.resolve({"maze": {"trials": 5}})
    runs = [train(make_run_spec(cfg, "maze", "grid", 4), tmp_path / f"r{i}", progress=None, record=False) for i in (1, 2)]
    s = runs[0]["summary"]
    assert (s["n_actor"], s["n_critic"]) == (225, 225)
    for name in ("trials.csv", "network.npz", "motions.npz"):
        assert (tmp_path / "r1" / name).read_bytes() == (tmp_path / "r2" / name).read_bytes(), name
    rows = (tmp_path / "r1" / "trials.csv").read_text().splitlines()[1:]
    assert len(rows) == 5 and all(r.split(",")[4:10] == ["225", "225", "0", "0", "0", "0"] for r in rows)


# ---------------------------------------------------------------------- the report's part
def _summary(methods: dict) -> dict:
    """A summary.json of the aggregate's shape: method -> (successes of 20, actor units, critic units)."""
    out = {}
    for x, (k, na, nc) in methods.items():
        ok = [True] * k + [False] * (20 - k)
        out[x] = {"seeds": list(range(1, 21)), "trials": 1000, "criterion": "greedy_rollout", "success": ok,
                  "success_greedy_rollout": ok, "success_final_trial": [True] * (k // 2) + [False] * (20 - k // 2), "success_last_tenth": [True] * 20,
                  "n_actor": [na] * 20, "n_critic": [nc] * 20}
    return {"task": "maze", "methods": out}


def test_baseline_table_values():
    from scipy import stats

    from gsbfn.pipeline.baseline import baseline_section

    cfg = C.resolve({})
    main = _summary({"a": (18, 285, 286), "ae": (13, 245, 242)})
    grid = _summary({"grid": (20, 225, 225)})
    text = "\n".join(baseline_section(cfg, main, grid, "../figures"))
    p_a = stats.fisher_exact([[20, 0], [18, 2]]).pvalue
    p_ae = stats.fisher_exact([[20, 0], [13, 7]]).pvalue
    lo, hi = stats.binomtest(20, 20).proportion_ci(method="wilson")
    assert f"| fixed grid | 225 ± 0 / 225 ± 0 | 20/20 [{lo:.2f}, {hi:.2f}] | {p_a:.3f} | {p_ae:.3f} |" in text
    p = stats.fisher_exact([[18, 2], [13, 7]]).pvalue
    assert f"| A-GSBFN | 285 ± 0 / 286 ± 0 | 18/20 [" in text and f"| — | {p:.3f} |" in text
    assert "start with 225 units (15 × 15, spacing 0.467 × 0.467)" in text
    assert "**17,935,225 units per network** (7 × 11 × 5 × 11 × 5 × 11 × 7 × 11)" in text
    assert "| θ_W [rad] | -2.01 | 1.22 | 7 | 0.461 |" in text and "| θ_K [rad] | 0 | 2.09 | 5 | 0.419 |" in text
    assert "![fixed grid vs A-GSBFN and AE-GSBFN](../figures/baseline.png)" in text


def _rows_by_topic(lines: list[str]) -> dict[str, str]:
    """A ledger's table rows by their first cell (the ambiguity)."""
    return {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| ")}


def test_ledger_measured_effects(tmp_path):
    import json

    from gsbfn.pipeline.report import ledger_section

    cfg = C.resolve({})
    main = _summary({"a": (18, 285, 286), "ae": (13, 245, 242)})
    slide = tmp_path / "slide.json"
    slide.write_text(json.dumps(_summary({"a": (17, 300, 301), "ae": (9, 250, 251)})))
    lines = ledger_section(cfg, ["maze", "humanoid"], {"maze": main}, {"wall-slide": slide})
    row = _rows_by_topic(lines)
    assert row["Walls"].endswith("| `wall-slide` (moves slide along walls instead of stopping): success AE 9/20, "
                                 "A 17/20 (main: AE 13/20, A 18/20); actor units AE 250, A 300 (main: AE 245, A 285) |")
    # A variant not given (not run) is a link, never a number; no variant: "not measured".
    assert row["Reward sign, Eq. (14)"].endswith("| `reward-as-printed`: see [sensitivity.md](sensitivity.md) "
                                                 "(`snakemake -j2 sensitivity`) |")
    assert row["Traces at trial start"].endswith("| not measured |")
    assert row["'Achieved G' (18/20 vs 9/20)"].endswith(
        "| `final_trial`: AE 6/20, A 9/20; `last_tenth`: AE 20/20, A 20/20 (the main runs, read otherwise) |")
    assert row["Box of the 8-D grid count (baseline)"].startswith(
        "| Box of the 8-D grid count (baseline) | 'grid or incremental allocation")
    assert "| `baseline.humanoid_box` |" in row["Box of the 8-D grid count (baseline)"]
    assert row["M for an 8-D state"].endswith("`pitch-m-small`: see [sensitivity.md](sensitivity.md) "
                                              "(`snakemake -j2 sensitivity`) |")


def test_ledger_names_every_axis_of_the_humanoid_map():
    """Each reading the map varies is a ledger row with its config key, the choice made and a link to the
    cells that measure the alternative; a cell also run at the paper's protocol links to that table."""
    from gsbfn.pipeline.report import ledger_section

    cfg = C.resolve({})
    lines = ledger_section(cfg, ["humanoid"])
    row = _rows_by_topic(lines)
    link = " of [humanoid_map.md](humanoid_map.md) (`snakemake -j2 humanoid_map`)"
    assert row["Time unit of gamma (and lambda)"].endswith(
        "| `humanoid.agent.gamma_per` | cells `gamma-per-second`, `gl-per-second`, `gl-s-failure-x100`, "
        "`rate-gamma-s`, `rate-gl-s-dmax`, `rate-gl-s-dmax-lowpass`" + link + " |")
    assert "| `control_step`: as printed, per 0.01 s step" in row["Time unit of gamma (and lambda)"]
    assert row["Time unit of the running reward, Eq. (17)"].endswith(
        "| `humanoid.env.reward_scale` | cells `rate-gamma-s`, `rate-gl-s-dmax`, `rate-gl-s-dmax-lowpass`" + link + " |")
    assert row["Weight of the failure term, Eq. (17)"].endswith(
        "| `humanoid.env.failure_weight` | cells `gl-s-failure-x100`" + link + " |")
    assert row["Allocation test, Eq. (10)"].endswith("| `humanoid.network.allocation_test` | cells `a-min-on-b`" + link + " |")
    assert row["Unit of u_max = pi/36 [rad]"].endswith("| `humanoid.env.u_max_per` | cells `u-max-per-second`" + link + " |")
    assert row["Torque limits"].endswith("| `humanoid.env.torque_limit` | cells `torque-6`" + link + " |")
    assert row["Exploration noise"].endswith(
        "| `humanoid.agent.noise` | cells `noise-0-03`, `noise-0-3`, `noise-1`, `noise-lowpass`, "
        "`rate-gl-s-dmax-lowpass`" + link + " |")
    # The map's protocol cell: the map, the protocol re-test, then the sensitivity variant of the same name.
    assert row["M for an 8-D state"].endswith(
        "| `humanoid.network.shape` | cells `pitch-m-small`" + link + "; `pitch-m-small` at the paper's protocol too: "
        "[humanoid_protocol.md](humanoid_protocol.md) (`snakemake -j2 humanoid_protocol`); `pitch-m-small`: see "
        "[sensitivity.md](sensitivity.md) (`snakemake -j2 sensitivity`) |")
    # The link follows humanoid_map.protocol: another cell there moves it to that cell's row.
    other = C.resolve({"humanoid_map": {"protocol": ["torque-6"]}})
    rows = _rows_by_topic(ledger_section(other, ["humanoid"]))
    assert "humanoid_protocol.md" not in rows["M for an 8-D state"]
    assert rows["Torque limits"].endswith("cells `torque-6`" + link + "; `torque-6` at the paper's protocol too: "
                                          "[humanoid_protocol.md](humanoid_protocol.md) (`snakemake -j2 humanoid_protocol`) |")


# ---------------------------------------------------------------------- claim-map axes
def test_claim_map_axes_are_checked_with_the_key_named():
    more = [{"name": "x", "rows": {"key": "network.T_erasee", "values": [1]}, "cols": {"key": "network.kappa", "values": [0.5]}}]
    with pytest.raises(C.ConfigError, match=r"claim_map.more\[0\].rows.key: 'network.T_erasee' is not a key of the maze section"):
        C.resolve({"claim_map": {"more": more}})
    more[0]["rows"] = {"key": "env.wall_contact", "values": ["stop", "glide"]}
    with pytest.raises(C.ConfigError, match=r"claim_map.more\[0\].rows.values: 'glide' is not a valid maze.env.wall_contact"):
        C.resolve({"claim_map": {"more": more}})
    with pytest.raises(C.ConfigError, match=r"claim_map.cols.key: 'layout' is a whole section"):
        C.resolve({"claim_map": {"cols": {"key": "layout", "values": [1]}}})
    with pytest.raises(C.ConfigError, match=r"claim_map.more: names must be unique"):
        C.resolve({"claim_map": {"more": [{"name": "a", "rows": {"key": "network.kappa", "values": [0.5]},
                                           "cols": {"key": "network.eps_max", "values": [1.0]}}] * 2}})


def test_claim_map_cells_reuse_main_and_variant_runs():
    maps = C.claim_maps(C.resolve({}))
    first, t_erase, walls = maps
    cell = {c["cell"]: c for c in first["cells"]}
    assert cell[(1, 2)]["ae"] is None and cell[(1, 2)]["a"] is None  # eps_max 5, kappa 0.9: the main runs
    assert cell[(0, 0)]["ae"]["set"] == {"network": {"eps_max": 2.5, "kappa": 0.5}} and cell[(0, 0)]["a"] is None
    # T_erase = 100 is the main value: that row's cells are the first map's cells.
    assert {c["ae"]["name"] for c in t_erase["cells"] if c["cell"][0] == 1 and c["ae"]} == {"map-ae-eps-max-2-5",
                                                                                            "map-ae-eps-max-20"}
    slide = [c for c in walls["cells"] if c["cell"][1] == 1]
    assert {c["a"]["name"] for c in slide} == {"wall-slide"} and all(c["a"] is None for c in walls["cells"]
                                                                        if c["cell"][1] == 0)
    assert walls["main_values"] == (5.0, "stop")


def test_ladder_ledger_links_the_tuning_table_only_for_what_the_grid_tries():
    """A ladder row's 'measured' cell links the tuning tables only where ladder.tuning.grid tries more than
    one value of the row's key; a fixed value (delta_max's reward scale, the evaluation) is 'not measured'."""
    from gsbfn.pipeline.report import ledger_section

    cfg = C.resolve({})
    row = _rows_by_topic(ledger_section(cfg, [], ladder=True))
    link = "| each rung's tuning table: [ladder.md](ladder.md) |"
    assert row["M of Eq. (9) for a task the paper never saw"].endswith(link)
    assert row["The noise, gamma and T_erase of a task the paper never saw"].endswith(link)
    assert row["delta_max against the task's reward scale"].endswith("| not measured |")
    assert row["The final return of a Gymnasium task"].endswith("| not measured |")
    assert row["The state of a task the paper never saw"].endswith("| not measured |")
    # Trying one value only of C is no measurement of its alternative.
    one = C.resolve({})
    for g in one["ladder"]["tuning"]["grid"]:
        if g["key"] == "shape_scale":
            g["values"] = [1.0]
    assert _rows_by_topic(ledger_section(one, [], ladder=True))[
        "M of Eq. (9) for a task the paper never saw"].endswith("| not measured |")
