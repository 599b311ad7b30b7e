"""The actor eligibility trace (agent.actor_trace, beyond the paper). Absent (the default) it is
Eq. (4) as printed and every run is what it was; on, z_ij <- gamma lambda_a z_ij + n_j b_i(s(t))
and omega_ij += beta delta z_ij, in the reference and in the compiled learner alike. The trace
restarts with each trial, a unit's entries are allocated at zero, eliminated and grown with it,
and a resumed run equals an unbroken one to the byte.

With the trace on, the maze's closed loop amplifies the last-bit differences between the
reference and the compiled learner faster than without it (measured: the states of a 600-step AE
trial drift from 1e-15 to 2e-3 between the two, where without the trace they stay within 1e-9), so
the trajectories compared here are short (3 trials of at most 150 steps, 'stop' walls: at most
3e-10 measured, tolerance 1e-6), and the step learner is compared on the reference's own
transitions, as test_kernels.py does for the humanoid.
"""

import io
import json
import tracemalloc

import numpy as np
import pytest

from conftest import discrete, maze_learner
from gsbfn.core import config as C
from gsbfn.learner.agent import ActorCritic, AgentParams
from gsbfn.learner.compiled import session as KS
from gsbfn.learner.compiled import units as KU
from gsbfn.learner.network import BasisNetwork, Features, NetworkParams
from gsbfn.run import spec as RS
from gsbfn.run.train import train
from gsbfn.run.trial import NoiseSource, make_agent, make_task, run_trial
from gsbfn.tasks.maze import compiled as MC

SAME = ("trials.csv", "network.npz", "motions.npz")
TOL = 1e-6


def maze(method="ae", seed=1, max_steps=150, trace=True, **agent):
    return maze_learner(method, seed=seed, max_steps=max_steps, agent={"actor_trace": trace, **agent})


def net_params(**kw):
    base = dict(shape=(4.0, 4.0), delta_max=0.5, a_min=0.4, eliminate=True, t_add=100, kappa=0.9,
                eps_max=5.0, t_erase=100, initial_capacity=4, growth_block=4)
    return NetworkParams(**{**base, **kw})


def close(x, want, tol=TOL):
    return np.all(np.abs(np.asarray(x) - want) <= tol * np.maximum(1.0, np.abs(want)))


# ---------------------------------------------------------------------- off: as before
def test_absent_is_off_and_leaves_the_resolved_configuration_as_it_was():
    cfg = C.resolve({})
    for section in (cfg["maze"], cfg["humanoid"], cfg["ladder"]["learner"]):
        assert "actor_trace" not in section["agent"] and "actor_lambda" not in section["agent"]
    p = RS.run_spec(cfg, "maze", "ae", 1).agent
    assert (p.actor_trace, p.actor_lam) == (False, 0.0)
    # on: lambda_a is the critic's lambda unless given, in the unit of lambda_per (per second: ^dt)
    on = C.resolve({"maze": {"agent": {"actor_trace": True}},
                    "humanoid": {"agent": {"actor_trace": True, "actor_lambda": 0.5, "lambda_per": "second"}}})
    assert RS.run_spec(on, "maze", "ae", 1).agent.actor_lam == 0.6
    assert RS.run_spec(on, "humanoid", "a", 1).agent.actor_lam == pytest.approx(0.5 ** 0.01, rel=1e-15)
    with pytest.raises(C.ConfigError, match="maze.agent.actor_lambda"):
        C.resolve({"maze": {"agent": {"actor_lambda": 1.5}}})


def test_off_keeps_the_committed_maze_fingerprint(root):
    """Every committed maze run was made before the option existed: the default configuration's
    short runs still give their fingerprint (data/fingerprints/maze.json)."""
    from gsbfn.run.fingerprint import fingerprint

    committed = json.loads((root / "data" / "fingerprints" / "maze.json").read_text())["fingerprints"]
    assert fingerprint("maze") == committed


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_lambda_a_zero_is_eq4_and_the_trace_changes_the_run(tmp_path, backend):
    """off, explicitly off, and on with lambda_a = 0 (z = n b: Eq. 4 again) train the same
    trials to the byte; on with lambda_a = lambda does not."""
    runs = {}
    for name, agent in [("absent", {}), ("off", {"actor_trace": False}), ("zero", {"actor_trace": True, "actor_lambda": 0.0}),
                        ("on", {"actor_trace": True})]:
        cfg = C.resolve({"maze": {"trials": 6, "backend": backend, "agent": agent}})
        train(RS.make_run_spec(cfg, "maze", "ae", 2), tmp_path / name, progress=None, record=False)
        with np.load(tmp_path / name / "network.npz") as z:
            runs[name] = ((tmp_path / name / "trials.csv").read_bytes(), {k: z[k] for k in z.files})
    assert (tmp_path / "absent" / "network.npz").read_bytes() == (tmp_path / "off" / "network.npz").read_bytes()
    for name in ("off", "zero"):
        assert runs[name][0] == runs["absent"][0]
        for key, val in runs["absent"][1].items():
            assert np.array_equal(runs[name][1][key], val), (name, key)
    assert "actor_output_trace" in runs["zero"][1] and "actor_output_trace" not in runs["off"][1]
    assert runs["on"][0] != runs["absent"][0]


# ---------------------------------------------------------------------- the rule
def test_eq4_with_the_trace_two_steps_by_hand():
    ap = AgentParams(gamma=0.9, beta=0.1, alpha=0.02, lam=0.6, u_max=(0.5, 0.5), actor_trace=True, actor_lam=0.8)
    ag = ActorCritic(2, ap, net_params(eliminate=False), net_params(eliminate=False))
    for net in (ag.actor, ag.critic):
        net.allocate(np.array([0.0, 0.0]))
        net.allocate(np.array([0.5, 0.0]))
    ag.actor.w[:2] = [[0.2, -0.4], [1.0, 0.3]]
    ag.critic.w[:2, 0] = [-1.0, -2.0]

    def b(x):
        a = np.exp(-0.5 * (4.0 * (x - np.array([0.0, 0.5]))) ** 2)
        return a / a.sum()

    s, s2 = np.array([0.1, 0.0]), np.array([0.3, 0.0])
    n1, n2 = np.array([0.7, -0.2]), np.array([-0.3, 0.5])
    ag.begin_trial(s)
    w0 = ag.actor.w[:2].copy()
    ag.act(s, n1)
    ag.learn(s, -1.0, s2, terminated=False)
    d1 = ag.last_delta
    z1 = np.outer(b(s[0]), n1)  # z from 0: n_j b_i(s(t))
    assert ag.actor.z[:2] == pytest.approx(z1)
    assert ag.actor.w[:2] == pytest.approx(w0 + 0.1 * d1 * z1)  # the first step is Eq. (4) as printed
    ag.act(s2, n2)
    ag.learn(s2, -1.0, s, terminated=True)
    d2 = ag.last_delta
    z2 = 0.9 * 0.8 * z1 + np.outer(b(s2[0]), n2)  # z_ij <- gamma lambda_a z_ij + n_j b_i(s(t))
    assert ag.actor.z[:2] == pytest.approx(z2)
    assert ag.actor.w[:2] == pytest.approx(w0 + 0.1 * d1 * z1 + 0.1 * d2 * z2)  # omega_ij += beta delta z_ij
    ag.begin_trial(s)  # a new trial: the trace restarts, as e_i does
    assert not ag.actor.z[:2].any() and not ag.critic.e[:2].any()


# ---------------------------------------------------------------------- the units' rows
def test_allocation_elimination_and_growth_carry_each_unit_s_trace():
    net = BasisNetwork(2, 2, net_params(initial_capacity=2, growth_block=2, eps_max=0.1, t_erase=0),
                       output_trace=True)
    plain = BasisNetwork(2, 2, net_params())
    assert plain.z.shape == (4, 0) and "output_trace" not in plain.state_dict()
    for i in range(3):  # the third grows the blocks: the first two rows are kept
        net.allocate(np.array([float(i), 0.0]))
        net.z[i] = [10.0 * i + 1, 10.0 * i + 2]
    assert len(net.c) == 4 and net.z[:3].tolist() == [[1, 2], [11, 12], [21, 22]] and not net.z[3].any()
    f = net.features(np.array([1.0, 0.0]), Features())
    removed = net.update_traces_and_eliminate(f)  # the unit at s alone meets Eq. (13)
    assert [uid for uid, _ in removed] == [1] and net.n == 2
    assert net.ids[:2].tolist() == [0, 2] and net.z[:2].tolist() == [[1, 2], [21, 22]]  # the last row moved in
    net.allocate(np.array([5.0, 0.0]))  # into the row the moved unit left, which still holds its trace
    assert net.z[2].tolist() == [0.0, 0.0]
    other = BasisNetwork(2, 2, net_params(), output_trace=True)
    other.load_state_dict(net.state_dict())
    assert other.z[:3].tolist() == net.z[:3].tolist()


def test_the_compiled_kernels_allocate_and_eliminate_the_same_rows():
    net = BasisNetwork(2, 2, net_params(initial_capacity=8), output_trace=True)
    for i in range(4):
        net.allocate(np.array([float(i), 0.0]))
        net.z[i] = [10.0 * i + 1, 10.0 * i + 2]
    side = KS.NetSide(net, None, False)
    arrays, index, _, _ = side.built()
    KU.activity_begin(arrays, index)
    assert sorted(index.act[: index.meta[0]].tolist()) == [0, 1, 2, 3]  # rows with a trace are visited
    KU.remove(arrays, index, 1)
    assert KU.allocate(arrays, side.const, index, np.array([7.0, 0.0])) == 3  # row 3 held unit 3's trace
    KU.activity_end(arrays, index)
    side.write_back()
    assert net.n == 4 and net.ids[:4].tolist() == [0, 3, 2, 4]
    assert net.z[:4].tolist() == [[1, 2], [31, 32], [21, 22], [0, 0]]


# ---------------------------------------------------------------------- reference == compiled
@pytest.mark.parametrize("backend", ["numba", "numba-full"])
@pytest.mark.parametrize("method", ["a", "ae"])
def test_maze_trials_with_the_trace_agree_with_the_reference(method, backend):
    t_ref, ref, noise_ref = maze(method)
    t_fast, fast, noise_fast = maze(method)
    kinds = set()
    for trial in range(1, 4):
        z = noise_ref.trial()
        noise_fast.trial()
        a = run_trial(t_ref, ref, z, True, trial=trial)
        b = MC.run_maze_trial(t_fast, fast, z, True, trial=trial, backend=backend)
        assert (a.steps, a.success, a.counts) == (b.steps, b.success, b.counts)
        assert discrete(a.events) == discrete(b.events)
        assert close(b.ret, a.ret) and close(b.path, a.path) and close(b.rewards, a.rewards)
        kinds.update(e[2] for e in a.events)
    da, db = ref.state_dict(), fast.state_dict()
    assert da.keys() == db.keys() and "actor_output_trace" in da and np.abs(da["actor_output_trace"]).max() > 0.1
    for key in da:
        if da[key].dtype.kind == "f":
            assert da[key].shape == db[key].shape and close(db[key], da[key]), key
        else:
            assert np.array_equal(da[key], db[key]), key
    assert len(fast.actor.c) > 8 and kinds == ({"allocate", "eliminate"} if method == "ae" else {"allocate"})


def gym_pair(backend, seed=1):
    """A reference agent with the trace and a second one driven by its compiled twin, on Pendulum-v1."""
    cfg = C.resolve({"ladder": {"learner": {"agent": {"actor_trace": True, "actor_lambda": 0.9, "gamma": 0.99},
                                            "network": {"initial_capacity": 4, "growth_block": 4, "eps_max": 5.0,
                                                        "T_erase": 50, "T_add": 5}}}})
    spec = RS.make_run_spec(cfg, RS.GYM, "ae", seed, env_id="Pendulum-v1")
    tk = make_task(spec)
    ref, other = (make_agent(spec, 3) for _ in range(2))
    noise = NoiseSource(spec.noise, tk.env.max_episode_steps, ref.k, np.random.default_rng(seed))
    return tk, ref, other, KS.compiled_agent(other, backend), noise


@pytest.mark.parametrize("backend", ["numba", "numba-full"])
def test_the_step_learner_with_the_trace_agrees_with_the_reference_on_a_gym_task(backend):
    """Fed the same transitions, the compiled step learner gives the reference's actions, TD errors
    and events step by step, and its networks (traces included) after each episode."""
    tk, ref, other, fast, noise = gym_pair(backend)
    tk.env.reset(seed=1)
    kinds = set()
    for episode in range(3):
        n = noise.trial()
        s, _ = tk.env.reset()
        ref.begin_trial(s)
        fast.begin_trial(s)
        for t in range(tk.env.max_episode_steps):
            u = ref.act(s, n[t]).copy()
            np.testing.assert_allclose(fast.act(s, n[t]), u, rtol=1e-9, atol=1e-12)
            s_next, r, terminated, truncated, _ = tk.env.step(u)
            ev_ref = ref.learn(s, r * tk.reward_gain, s_next, terminated)
            ev_fast = fast.learn(s, r * tk.reward_gain, s_next, terminated)
            assert fast.last_delta == pytest.approx(ref.last_delta, rel=1e-9, abs=1e-9)
            assert [e[:3] for e in ev_fast] == [e[:3] for e in ev_ref], (episode, t)
            kinds.update(e[1] for e in ev_ref)
            s = s_next
            if terminated or truncated:
                break
        ref.end_trial()
        fast.end_trial()
        sr, sf = ref.state_dict(), other.state_dict()
        assert sr.keys() == sf.keys() and "actor_output_trace" in sr
        for key in sr:
            if sr[key].dtype.kind in "iu":
                assert np.array_equal(sf[key], sr[key]), key
            else:
                np.testing.assert_allclose(sf[key], sr[key], rtol=1e-9, atol=1e-12, err_msg=key)
    assert kinds == {"allocate", "eliminate"} and len(other.actor.c) > 4 and len(other.critic.c) > 4
    assert np.abs(ref.actor.z[: ref.actor.n]).max() > 0.01


# ---------------------------------------------------------------------- resume
def test_a_resumed_maze_run_with_the_trace_equals_an_unbroken_one(tmp_path):
    cfg = C.resolve({"maze": {"trials": 30, "checkpoint_every": 7, "agent": {"actor_trace": True, "actor_lambda": 0.9}}})
    short = C.resolve({**cfg, "maze": {**cfg["maze"], "trials": 18}})
    train(RS.make_run_spec(cfg, "maze", "ae", 5), tmp_path / "whole", progress=None, record=False)
    train(RS.make_run_spec(short, "maze", "ae", 5), tmp_path / "parts", progress=None, record=False)
    run = train(RS.make_run_spec(cfg, "maze", "ae", 5), tmp_path / "parts", progress=None, record=False)
    assert run["resumed_from_trial"] == 18
    assert all((tmp_path / "whole" / f).read_bytes() == (tmp_path / "parts" / f).read_bytes() for f in SAME)
    with np.load(tmp_path / "whole" / "network.npz") as z:
        assert "actor_output_trace" in z.files  # saved with the units (zero: the greedy rollout after the last trial restarts it)


def test_a_saved_and_loaded_model_with_the_trace_learns_on_to_the_bytes_of_an_unbroken_one(tmp_path):
    from gsbfn import GSBFN

    def state(model):
        buf = io.BytesIO()
        model.save(buf)
        return buf.getvalue()

    kw = dict(method="ae", seed=2, gamma=0.99, actor_trace=True)
    unbroken = GSBFN("Pendulum-v1", **kw).learn(600)
    broken = GSBFN("Pendulum-v1", **kw).learn(600)
    broken.save(tmp_path / "m.zip")
    again = GSBFN.load(tmp_path / "m.zip")
    assert state(again) == state(broken)
    unbroken.learn(600)
    again.learn(600)
    assert again.trials_csv() == unbroken.trials_csv() and state(again) == state(unbroken)
    assert GSBFN("Pendulum-v1", method="ae", seed=2, gamma=0.99).learn(1200).trials_csv() != unbroken.trials_csv()


# ---------------------------------------------------------------------- cost
def test_the_reference_step_allocates_no_more_with_the_trace():
    """With 20,000 actor units the trace is 320 kB: one step of learn() with it allocates no more
    than one without it (no temporary of the trace's size; the critic has one unit, so that
    nothing else of learn() scales with N)."""
    peaks = {}
    centres = np.random.default_rng(0).uniform(0.0, 10.0, (20_000, 2))
    for on in (False, True):
        ap = AgentParams(gamma=0.9, beta=0.1, alpha=0.02, lam=0.6, u_max=(0.5, 0.5), actor_trace=on, actor_lam=0.6)
        p = net_params(eliminate=False, delta_max=1e9, initial_capacity=20_480, max_units=30_000)  # nothing added
        ag = ActorCritic(2, ap, p, p)
        for c in centres:
            ag.actor.allocate(c)
        ag.critic.allocate(centres[0])
        s, n = np.array([5.0, 5.0]), np.array([0.3, -0.1])
        ag.begin_trial(s)
        for _ in range(3):
            ag.act(s, n)
            ag.learn(s, -1.0, s + 0.01, False)
        ag.act(s, n)
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        ag.learn(s, -1.0, s + 0.01, False)
        peaks[on] = tracemalloc.get_traced_memory()[1] - base
        tracemalloc.stop()
    assert peaks[True] < peaks[False] + 16_000, peaks  # (an (N, 2) temporary would add 320 kB)
