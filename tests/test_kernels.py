"""The compiled backend (learner/compiled/, tasks/maze/compiled.py) against the numpy reference, and against itself.

Where nothing is approximated the agreement is bit for bit: the maze physics, hypot, and the
compiled trial with itself however it is interrupted, resumed and grown, and whether its trace
updates visit all rows or only the active ones. Against the reference
learner the agreement is to a tolerance, because the reference's last bits come from numpy's
AVX-512 exp / tanh and OpenBLAS's FMA-blocked dot products, which differ from the C library's by
an ulp now and then; the learning dynamics amplify such differences (near a wall in 'slide' mode,
where the agent sits CLEARANCE = 1e-6 from it, the wall test loses ~10 digits to cancellation).
Tolerances, from an empty network (initial capacity 8, so the arrays grow):
  * two trials ('stop'; 2 x 300 steps when eps_i carries over) or one ('slide'): the same steps,
    successes, allocation / elimination counts and event sequence (step, network, kind, unit id,
    detail text), the same integer arrays (ids, ages, eta, next_id); every float (returns,
    rewards, path, event centres, weights, traces) within TOL max(1, |x|), TOL = 1e-6 ('stop') or
    1e-4 ('slide'). Measured on the development machine: at most 2.4e-8 ('stop'), 1.3e-6
    ('slide'); the greedy rollout from identical networks: at most 6e-12;
  * features of one state: a_i, b_i within 1e-13 relative (+ 1e-300) of the reference for the
    rows kept; 'numba' drops exactly the rows with a_i < e^-CUTOFF_LOG max_k a_k (b_i < 2.3e-16).
"""

import math

import numpy as np
import pytest
from numba import njit

from conftest import discrete
from conftest import maze_learner as make
from gsbfn.core import config as C
from gsbfn.core.errors import NumericalFault
from gsbfn.learner.compiled import arrays as KA
from gsbfn.learner.compiled import elementary as KE
from gsbfn.learner.compiled import features as KF
from gsbfn.learner.compiled import session as KS
from gsbfn.learner.network import Features
from gsbfn.run.spec import run_spec
from gsbfn.run.trial import NoiseSource, make_agent, make_task, run_trial, run_trial_compiled, trial_runner
from gsbfn.tasks.maze import ContinuousMaze, all_walls
from gsbfn.tasks.maze import compiled as MC

def assert_same_state(a, b):
    da, db = a.state_dict(), b.state_dict()
    assert da.keys() == db.keys()
    for key in da:
        assert da[key].dtype == db[key].dtype and np.array_equal(da[key], db[key]), key


# ---------------------------------------------------------------------- elementary functions
@njit
def _exp_all(x, out):
    for i in range(x.size):
        out[i] = KE.exp_nonpos(x[i])


def test_exp_is_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(0)
    x = np.concatenate([np.maximum(-rng.exponential(30.0, 100_000), -708.0),
                        rng.uniform(-708.0, 0.0, 100_000),
                        [0.0, -0.0, -1e-300, -1e-17, -0.5 * math.log(2), -708.0, -36.0]])
    got = np.empty_like(x)
    _exp_all(x, got)
    want = np.array([math.exp(v) for v in x])
    assert np.all(np.abs(got - want) <= np.spacing(want))
    assert got[-7] == 1.0  # exp(0) exactly: the nearest unit's a_i / max a is 1


def test_hypot_is_pythons():
    rng = np.random.default_rng(1)
    x = rng.normal(0, 3, 50_000) * np.exp(rng.normal(0, 4, 50_000))
    y = rng.normal(0, 3, 50_000)
    for a, b in zip(x.tolist() + [0.0, 3.0, 1e-310], y.tolist() + [0.0, 4.0, 1e-310]):
        assert KE.hypot(a, b) == math.hypot(a, b)


@pytest.mark.parametrize("wall", ["stop", "slide"])
def test_maze_physics_is_bit_for_bit(wall):
    tk, _, _ = make(wall=wall)
    env: ContinuousMaze = tk.env
    walls = np.ascontiguousarray(all_walls(env.params))
    rng = np.random.default_rng(2)
    hits = 0
    for _ in range(20_000):
        x, y = rng.uniform(0.001, 6.999, 2)
        dx, dy = rng.uniform(-1.5, 1.5, 2)
        hits += env.first_hit(x, y, dx, dy)[1] >= 0
        assert MC.move(walls, wall == "slide", x, y, dx, dy) == env.move(x, y, dx, dy)
    # Into a corner and along a wall, exactly.
    for x, y, dx, dy in [(1.5, 3.5, 1.0, 1.0), (4.5, 3.9, 0.3, 0.0), (2.0 - 1e-6, 3.5, 0.0, 0.4)]:
        assert MC.move(walls, wall == "slide", x, y, dx, dy) == env.move(x, y, dx, dy)
    assert hits > 1000


# ---------------------------------------------------------------------- features, Eqs. (8)-(9)
@pytest.mark.parametrize("backend", ["numba", "numba-full"])
@pytest.mark.parametrize("n", [1, 40, 400])
def test_features_agree_with_the_reference(backend, n):
    tk, agent, _ = make(initial_capacity=512)
    net = agent.critic
    rng = np.random.default_rng(n)
    for c in rng.uniform(0.0, 7.0, (n, 2)):
        net.allocate(c)
    side = KS.NetSide(net, tk.env.params.arena, use_grid=backend == "numba")
    arrays, index, buf, _ = side.built()
    ref = Features(len(net.c))
    for s in list(rng.uniform(0.0, 7.0, (50, 2))) + [np.array([60.0, -40.0])]:  # the last: far from all
        net.features(s, ref)
        KF.features(arrays, side.const, index, buf, s)
        rows = buf.rows[: buf.kept[0]]
        assert buf.scal[0] == pytest.approx(ref.a_max, rel=1e-15, abs=1e-300)
        kept = np.zeros(n, bool)
        kept[rows] = True
        assert len(rows) == kept.sum()  # no row twice
        np.testing.assert_allclose(buf.a[:n][kept], ref.a[kept], rtol=1e-13, atol=1e-300)
        np.testing.assert_allclose(buf.b[:n][kept], ref.b[kept], rtol=1e-13, atol=1e-300)
        assert not buf.a[:n][~kept].any() and not buf.b[:n][~kept].any()
        rel = ref.b / ref.b.max()
        cut = side.const.cut
        if cut == KA.FULL_CUTOFF_LOG:
            assert kept[rel > 1e-300].all()
        else:  # exactly the rows above e^-cut, up to the rounding of the comparison
            assert kept[rel > math.exp(-cut) * (1 + 1e-9)].all()
            assert not kept[rel < math.exp(-cut) * (1 - 1e-9)].any()
        KF.clear_features(buf)
        assert not buf.a.any() and not buf.b.any()


# ---------------------------------------------------------------------- whole trials
CASES = [("a", "stop", "most_active", True), ("a", "slide", "most_active", True),
         ("ae", "stop", "most_active", True), ("ae", "stop", "all", True), ("ae", "stop", "all", False),
         ("ae", "slide", "most_active", True), ("ae", "slide", "all", True)]


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
@pytest.mark.parametrize("method,wall,rule,reset_eps", CASES)
def test_trials_agree_with_the_reference(method, wall, rule, reset_eps, backend):
    steps = 600 if reset_eps else 300  # eps_i carried over: a second, shorter trial starts with it
    t_ref, ref, noise_ref = make(method, wall, rule, reset_eps=reset_eps, max_steps=steps)
    t_fast, fast, noise_fast = make(method, wall, rule, reset_eps=reset_eps, max_steps=steps)
    n_events = {"allocate": 0, "eliminate": 0}
    tol = 1e-6 if wall == "stop" else 1e-4

    def close(x, want):
        return np.all(np.abs(np.asarray(x) - want) <= tol * np.maximum(1.0, np.abs(want)))

    for trial in range(1, 3 if wall == "stop" else 2):
        z = noise_ref.trial()
        assert np.array_equal(z, noise_fast.trial())
        a = run_trial(t_ref, ref, z, True, trial=trial)
        b = MC.run_maze_trial(t_fast, fast, z, True, trial=trial, backend=backend)
        assert (a.steps, a.success, a.counts) == (b.steps, b.success, b.counts)
        assert discrete(a.events) == discrete(b.events)
        for ea, eb in zip(a.events, b.events):
            assert close(eb[4], ea[4])
            n_events[ea[2]] += 1
        assert close(b.ret, a.ret) and close(b.info["distance"], a.info["distance"])
        assert b.info.keys() == a.info.keys() and b.info["success"] == a.info["success"]
        assert b.path.shape == a.path.shape and b.rewards.shape == a.rewards.shape
        assert close(b.path, a.path) and close(b.rewards, a.rewards)
        assert np.isnan(b.max_y) and np.isnan(a.max_y)
    da, db = ref.state_dict(), fast.state_dict()
    for key in da:
        assert da[key].shape == db[key].shape, key
        if da[key].dtype.kind == "f":
            assert close(db[key], da[key]), key
        else:
            assert np.array_equal(da[key], db[key]), key
    assert fast.actor.n > 8 and len(fast.actor.c) > 8  # grew past the initial capacity
    assert n_events["allocate"] > 20
    if method == "ae":
        assert n_events["eliminate"] > 5
    assert close(fast.last_delta, ref.last_delta) and close(fast.last_value, ref.last_value)
    # The greedy rollout (no noise, no learning) from the very same networks.
    fast.load_state_dict(ref.state_dict())
    ga = run_trial(t_ref, ref, None, False)
    gb = MC.run_maze_trial(t_fast, fast, None, False, backend=backend)
    assert (ga.steps, ga.success, gb.events, gb.counts) == (gb.steps, gb.success, [], dict.fromkeys(ga.counts, 0))
    assert close(gb.ret, ga.ret) and close(gb.path, ga.path)


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
@pytest.mark.parametrize("method,rule,reset_eps,agent", [("a", "most_active", True, {}), ("ae", "most_active", True, {}),
                                                         ("ae", "all", True, {}), ("ae", "all", False, {}),
                                                         ("a", "most_active", True, {"actor_trace": True}),
                                                         ("ae", "most_active", True, {"actor_trace": True})])
def test_interrupted_grown_runs_are_bit_identical(method, rule, reset_eps, agent, backend):
    """Resuming after a stop (the active rows rebuilt from e, eps and the actor trace z), growing the
    arrays and the grid between calls: no difference at all."""
    t1, whole, noise1 = make(method, rule=rule, reset_eps=reset_eps, agent=agent, initial_capacity=512, growth_block=512)
    t2, parts, noise2 = make(method, rule=rule, reset_eps=reset_eps, agent=agent, initial_capacity=8, growth_block=8)
    rng = np.random.default_rng(3)
    for trial in range(1, 9):
        z = noise1.trial()
        noise2.trial()
        r = MC.run_maze_trial(t1, whole, z, True, trial=trial, backend=backend)
        ses = MC.maze_session(t2.env, parts, backend)
        s, _ = t2.env.reset()
        parts.actor.reset_trial_traces(reset_eps)
        parts.critic.reset_trial_traces(reset_eps)
        ses.start(s)
        events, steps = [], 0
        while not ses.done:
            steps, ev = ses.run(z, True, trial, t_stop=steps + int(rng.integers(1, 40)))
            events += ev
        assert steps == r.steps and ses.trial_f[KA.TF_RET] == r.ret
        assert np.array_equal(ses.path[: steps + 1], r.path) and np.array_equal(ses.rewards[:steps], r.rewards)
        assert discrete(events) == discrete(r.events)
        assert all(np.array_equal(a[4], b[4]) for a, b in zip(events, r.events))
        assert_same_state(whole, parts)
        for side in (ses.actor, ses.critic):  # the grid kept in step equals one built afresh
            arrays, index, _, _ = side.views()
            count, rows = index.count.copy(), index.cell_rows.copy()
            assert KF.grid_build(arrays, index)
            assert np.array_equal(count, index.count)
            assert all(np.array_equal(rows[c, :k], index.cell_rows[c, :k]) for c, k in enumerate(count))
    assert len(whole.actor.c) == 512 and len(parts.actor.c) < 512
    if agent:  # the trace was at work, not all zeros
        assert np.abs(whole.actor.z[: whole.actor.n]).max() > 0.1


@pytest.mark.parametrize("method,reset_eps", [("a", True), ("ae", True), ("ae", False)])
def test_active_rows_skip_nothing(method, reset_eps):
    """The trace updates visit only rows with a nonzero trace, or all rows: the same bits."""
    runs = []
    for all_rows_at in (KA.ALL_ROWS_AT, 0.0, 2.0):  # switching as it goes, always all rows, never
        tk, agent, noise = make(method, reset_eps=reset_eps)
        ses = MC.maze_session(tk.env, agent)
        for side in (ses.actor, ses.critic):
            side.const = side.const._replace(all_rows_at=all_rows_at)
        runs.append((tk, agent, noise))
    for _ in range(8):
        results = [MC.run_maze_trial(tk, agent, noise.trial(), True) for tk, agent, noise in runs]
        assert all(np.array_equal(r.path, results[0].path) for r in results)
        for _, agent, _ in runs[1:]:
            assert_same_state(runs[0][1], agent)


def test_session_follows_arrays_replaced_outside():
    """After the reference grew the arrays (or load_state_dict), the fast path uses the new ones."""
    t1, a1, noise1 = make("ae")
    t2, a2, noise2 = make("ae")
    z = noise1.trial()
    noise2.trial()
    MC.run_maze_trial(t1, a1, z, True)
    MC.run_maze_trial(t2, a2, z, True)
    a1.actor.reserve(len(a1.actor.c) + 1)  # new arrays under an existing session
    a1.critic.reserve(len(a1.critic.c) + 1)
    a2.load_state_dict(a1.state_dict())
    z = noise1.trial()
    noise2.trial()
    r1 = MC.run_maze_trial(t1, a1, z, True)
    r2 = MC.run_maze_trial(t2, a2, z, True)
    assert (r1.steps, r1.ret) == (r2.steps, r2.ret)
    assert_same_state(a1, a2)


def test_numpy_backend_is_the_reference_and_bad_names_fail():
    t1, a1, noise1 = make("ae")
    t2, a2, noise2 = make("ae")
    z = noise1.trial()
    noise2.trial()
    r1 = run_trial(t1, a1, z, True)
    r2 = trial_runner("numpy")(t2, a2, z, True)
    assert (r1.steps, r1.ret, discrete(r1.events)) == (r2.steps, r2.ret, discrete(r2.events))
    assert_same_state(a1, a2)
    with pytest.raises(ValueError, match="backend='cuda'; allowed: numpy, numba, numba-full"):
        trial_runner("cuda")
    with pytest.raises(ValueError, match="backend='numpy'; the compiled maze trial runs on numba, numba-full"):
        MC.run_maze_trial(t2, a2, z, True, backend="numpy")


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
def test_allocation_on_b_stops_at_one_unit_in_every_backend(backend):
    """allocation_test = 'b': both learners allocate one unit per network, at the start state,
    and never a second (max_i b_i = 1 with one unit)."""
    runs = []
    for runner in (run_trial, lambda *a, **k: MC.run_maze_trial(*a, **k, backend=backend)):
        tk, agent, noise = make("a", allocation_test="b")
        for trial in (1, 2):
            res = runner(tk, agent, noise.trial(), True, trial=trial)
        runs.append((agent.actor.n, agent.critic.n, agent.actor.next_id, agent.critic.next_id, res.counts))
    assert runs[0] == runs[1] == (1, 1, 1, 1, {"alloc_actor": 0, "alloc_critic": 0, "elim_actor": 0, "elim_critic": 0})


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
def test_faults_are_the_references(backend):
    """The unit cap and a non-finite TD error stop the trial with the reference's message."""
    messages = []
    for runner in (run_trial, lambda *a, **k: MC.run_maze_trial(*a, **k, backend=backend)):
        tk, agent, noise = make("a", max_units=5)
        with pytest.raises(NumericalFault) as exc:
            runner(tk, agent, noise.trial(), True, trial=3)
        messages.append(str(exc.value))
        tk, agent, noise = make("a")
        agent.critic.allocate(np.array(tk.env.params.start))
        agent.critic.w[0, 0] = np.nan
        with pytest.raises(NumericalFault) as exc:
            runner(tk, agent, noise.trial(), True, trial=4)
        messages.append(str(exc.value))
    assert messages[0] == messages[2] and "max_units=5" in messages[0]
    assert messages[1] == messages[3] and "TD error is nan" in messages[1]


# ---------------------------------------------------------------------- the per-step learner
def humanoid_pair(backend, seed=1, **net):
    """A reference agent and a second agent driven by its compiled twin, same parameters."""
    cfg = C.resolve({"humanoid": {"network": {"initial_capacity": 8, "growth_block": 8, **net}}})
    spec = run_spec(cfg, "humanoid", "ae", seed)
    tk = make_task(spec)
    ref, other = (make_agent(spec, 8) for _ in range(2))
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, ref.k, np.random.default_rng(seed))
    return tk, ref, other, KS.compiled_agent(other, backend), noise


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
def test_step_learner_agrees_with_the_reference(backend):
    """Fed the same transitions, the compiled learner gives the same actions, TD errors and
    events step by step as the reference, and the same networks after each trial (arrays grown
    from 8 rows; eliminations happen with the eps_max below). The compiled learner's actions
    drive DART: its bits do not depend on the CPU (test_cpu_independence.py), the reference's
    do (numpy's exp and tanh kernels differ between AVX-512 and AVX2), and a trajectory driven
    by those would allocate a CPU-dependent number of units."""
    tk, ref, other, fast, noise = humanoid_pair(backend, eps_max=0.5, T_erase=5, T_add=5)
    kinds = set()
    for trial in range(3):
        n = noise.trial()
        s, _ = tk.env.reset()
        ref.begin_trial(s)
        fast.begin_trial(s)
        for t in range(300):
            u = fast.act(s, n[t]).copy()
            np.testing.assert_allclose(ref.act(s, n[t]), u, rtol=1e-9, atol=1e-12)
            s_next, r, terminated, truncated, _ = tk.env.step(u)
            ev_ref = ref.learn(s, r, s_next, terminated)
            ev_fast = fast.learn(s, r, s_next, terminated)
            assert fast.last_delta == pytest.approx(ref.last_delta, rel=1e-9, abs=1e-9)
            assert [e[:3] for e in ev_fast] == [e[:3] for e in ev_ref], (trial, t)
            for a, b in zip(ev_fast, ev_ref):
                np.testing.assert_allclose(a[3], b[3], rtol=1e-12)
            kinds.update(e[1] for e in ev_ref)
            s = s_next
            if terminated or truncated:
                break
        ref.end_trial()
        fast.end_trial()
        for net_ref, net_fast in ((ref.actor, other.actor), (ref.critic, other.critic)):
            assert (net_fast.n, net_fast.next_id, net_fast.eta) == (net_ref.n, net_ref.next_id, net_ref.eta)
            sr, sf = net_ref.state_dict(), net_fast.state_dict()
            for key in sr:
                if sr[key].dtype.kind in "iu":
                    assert np.array_equal(sf[key], sr[key]), key  # ids, ages
                else:
                    np.testing.assert_allclose(sf[key], sr[key], rtol=1e-9, atol=1e-12, err_msg=key)
    assert kinds == {"allocate", "eliminate"}
    for net in (other.actor, other.critic):
        assert len(net.c) > 8 and net.next_id > 8  # the arrays grew past their 8 initial rows


def test_step_learner_runs_are_deterministic_and_fail_like_the_reference():
    """Two compiled humanoid trials from equal agents are bit-identical; the unit cap stops the
    trial with the reference's message."""
    results = []
    for _ in range(2):
        tk, _, other, fast, noise = humanoid_pair("numba")
        r = run_trial_compiled(tk, other, noise.trial(), True, trial=1)
        results.append((r.steps, r.ret, r.path.tobytes(), other.actor.w[: other.actor.n].tobytes(),
                        [e[:4] for e in r.events]))
    assert results[0] == results[1]
    messages = []
    for backend in ("numpy", "numba"):
        tk, _, other, _, noise = humanoid_pair(backend, max_units=5)
        with pytest.raises(NumericalFault) as exc:
            trial_runner(backend)(tk, other, noise.trial(), True, trial=2)
        messages.append(str(exc.value))
    assert messages[0] == messages[1] and "max_units=5" in messages[0]


def test_stale_caches_drop_every_compiled_module_s_cache_when_any_source_changed(tmp_path):
    """numba keys a cached kernel by its own file only; an edit of one compiled module must drop
    the caches of all of them (their kernels inline each other's)."""
    from gsbfn.learner.compiled import stale_caches

    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stamp = cache / "stamp"

    def caches():
        for name in ("a.f-1.py311.nbi", "a.f-1.py311.0.nbc", "b.g-3.py311.nbi", "c.h-1.py311.nbi"):
            (cache / name).write_bytes(b"")

    caches()
    assert stale_caches((a, b), stamp) == 3  # no stamp yet: a's and b's, not c's
    assert sorted(p.name for p in cache.iterdir()) == ["c.h-1.py311.nbi", "stamp"]
    caches()
    assert stale_caches((a, b), stamp) == 0  # unchanged sources: the caches stay
    b.write_text("y = 3\n")
    assert stale_caches((a, b), stamp) == 3  # b changed: a's go too
