"""Eqs. (1)-(13) against hand computations on tiny networks."""

import math

import numpy as np
import pytest

from gsbfn.learner.agent import ActorCritic, AgentParams, g
from gsbfn.core.errors import UnitCapError
from gsbfn.learner.network import BasisNetwork, Features, NetworkParams


def params(**kw):
    base = dict(shape=(4.0, 4.0), delta_max=0.5, a_min=0.4, eliminate=False, t_add=100, kappa=0.9,
                eps_max=5.0, t_erase=100, initial_capacity=4, growth_block=4)
    base.update(kw)
    return NetworkParams(**base)


def net_with(centres, weights=None, **kw):
    net = BasisNetwork(2, 1, params(**kw))
    for i, c in enumerate(centres):
        net.allocate(np.array(c, float))
        if weights is not None:
            net.w[i, 0] = weights[i]
    return net


def test_eq9_eq8_features_by_hand():
    net = net_with([(0.0, 0.0), (0.5, 0.0), (0.0, 1.0)])
    s = np.array([0.1, 0.2])
    f = net.features(s, Features())
    m = 4.0
    a = [math.exp(-0.5 * ((m * (0.1 - cx)) ** 2 + (m * (0.2 - cy)) ** 2)) for cx, cy in net.centres()]
    assert f.a == pytest.approx(a, rel=1e-12)  # Eq. (9)
    assert f.b == pytest.approx(np.array(a) / sum(a), rel=1e-12)  # Eq. (8)
    assert f.a_max == pytest.approx(max(a), rel=1e-12)


def test_eq8_is_stable_far_from_every_unit():
    net = net_with([(0.0, 0.0), (1.0, 0.0)])
    f = net.features(np.array([60.0, 0.0]), Features())  # every a_i underflows to 0
    assert f.a_max == 0.0
    assert np.isfinite(f.b).all() and f.b.sum() == pytest.approx(1.0)
    assert f.b[1] == pytest.approx(1.0)  # the nearer unit takes all the weight


def test_allocation_test_on_b_reads_the_normalized_activations():
    """Eq. (10) with max_i b_i in place of max_i a_i (allocation_test = 'b'): by hand on two
    units; a lone unit has b = 1 everywhere, so it is never joined by a second."""
    two = net_with([(0.0, 0.0), (0.25, 0.0)], allocation_test="b")
    s = np.array([0.125, 2.0])  # far from both (a_max tiny), halfway between them (b = 1/2 each)
    f = two.features(s, Features())
    a = [math.exp(-0.5 * ((4.0 * 0.125) ** 2 + (4.0 * 2.0) ** 2))] * 2
    assert f.a_max == pytest.approx(a[0], rel=1e-12) and f.b_max == pytest.approx(0.5, rel=1e-12)
    assert not two.allocation_due(1.0, f)  # max b = 0.5 >= a_min = 0.4
    assert net_with([(0.0, 0.0), (0.25, 0.0)]).allocation_due(1.0, f)  # as printed: max a < a_min
    three = net_with([(0.0, 0.0), (0.25, 0.0), (0.125, 0.2165)], allocation_test="b")
    f3 = three.features(np.array([0.125, 0.0722]), Features())  # the centroid: b = 1/3 each
    assert f3.b_max == pytest.approx(1.0 / 3.0, rel=1e-3) and three.allocation_due(1.0, f3)
    lone = net_with([(0.0, 0.0)], allocation_test="b")
    for far in (0.0, 1.0, 100.0):
        f1 = lone.features(np.array([far, far]), Features())
        assert f1.b_max == 1.0 and not lone.allocation_due(10.0, f1)
    empty = BasisNetwork(2, 1, params(allocation_test="b"))
    assert empty.allocation_due(1.0, empty.features(np.zeros(2), Features()))
    with pytest.raises(ValueError, match="allocation_test='c'; allowed: a, b"):
        params(allocation_test="c")


def test_eq3_output_and_empty_network():
    net = net_with([(0.0, 0.0), (1.0, 0.0)], weights=[2.0, -1.0])
    f = net.features(np.array([0.5, 0.0]), Features())
    assert net.output(f)[0] == pytest.approx(0.5 * 2.0 + 0.5 * -1.0)
    empty = BasisNetwork(2, 1, params())
    f0 = empty.features(np.zeros(2), Features())
    assert f0.n == 0 and f0.a_max == 0.0 and empty.output(f0)[0] == 0.0


def test_g_is_the_papers_sigmoid():
    x = np.linspace(-30, 30, 121)
    assert g(x.copy()) == pytest.approx(2.0 / (1.0 + np.exp(-x)) - 1.0, abs=1e-12)


@pytest.mark.parametrize("h,a_far,expected", [
    (0.5, 3.0, False),   # |h| = delta_max: not larger
    (0.51, 3.0, True),   # |h| > delta_max and far from the unit
    (0.9, 0.0, False),   # on top of the unit: max a = 1 >= a_min
])
def test_eq10_allocation_thresholds(h, a_far, expected):
    net = net_with([(0.0, 0.0)])
    f = net.features(np.array([a_far, 0.0]), Features())
    assert net.allocation_due(h, f) is expected


def test_eq10_activation_threshold_exactly():
    net = net_with([(0.0, 0.0)])
    # a = exp(-1/2 (4 d)^2) = a_min at d = sqrt(-2 ln a_min) / 4
    d = math.sqrt(-2 * math.log(0.4)) / 4.0
    inside = net.features(np.array([d * 0.999, 0.0]), Features())
    outside = net.features(np.array([d * 1.001, 0.0]), Features())
    assert not net.allocation_due(1.0, inside)
    assert net.allocation_due(1.0, outside)


def test_eq11_eta_gates_allocation_after_elimination():
    net = net_with([(0.0, 0.0)], eliminate=True, t_add=3, t_erase=0, eps_max=0.5)
    far = np.array([3.0, 0.0])
    f = net.features(np.zeros(2), Features())
    removed = net.update_traces_and_eliminate(f)  # eps = 1 > 0.5, tau = 1 > 0: eliminated
    assert len(removed) == 1 and net.n == 0 and net.eta == 0
    for step in range(4):  # eta = 0, 1, 2, 3 <= T_add: no allocation
        fe = net.features(far, Features())
        assert not net.allocation_due(1.0, fe), step
        net.update_traces_and_eliminate(fe)
    assert net.eta == 4
    assert net.allocation_due(1.0, net.features(far, Features()))


def test_eta_start_open_or_closed():
    assert BasisNetwork(2, 1, params(eliminate=True)).eta > 100
    assert BasisNetwork(2, 1, params(eliminate=True, eta_start_open=False)).eta == 0


def test_eq12_activation_trace_and_eq13_thresholds():
    net = net_with([(0.0, 0.0), (2.0, 0.0)], eliminate=True, kappa=0.5, eps_max=1.9, t_erase=3)
    s = np.zeros(2)
    expected = 0.0
    for step in range(1, 5):
        f = net.features(s, Features())
        a0 = f.a[0]
        removed = net.update_traces_and_eliminate(f)
        expected = 0.5 * expected + a0  # Eq. (12) with a_0 = 1
        if step < 4:
            assert removed == [] and net.eps[0] == pytest.approx(expected)
    # Step 4: eps_0 = 1.875 < 1.9 -- still kept; tau_0 = 4 > 3.
    assert net.n == 2
    f = net.features(s, Features())
    removed = net.update_traces_and_eliminate(f)  # eps_0 = 1.9375 > 1.9 and tau = 5 > 3
    assert [uid for uid, _ in removed] == [0] and net.n == 1
    assert net.centres()[0] == pytest.approx([2.0, 0.0])


def test_eq13_young_units_are_kept():
    net = net_with([(0.0, 0.0)], eliminate=True, eps_max=0.1, t_erase=5)
    for _ in range(5):  # tau = 1..5, never > 5
        assert net.update_traces_and_eliminate(net.features(np.zeros(2), Features())) == []
    assert len(net.update_traces_and_eliminate(net.features(np.zeros(2), Features()))) == 1


@pytest.mark.parametrize("rule,n_left", [("most_active", 2), ("all", 0)])
def test_elimination_rules(rule, n_left):
    net = net_with([(0.0, 0.0), (0.1, 0.0), (0.2, 0.0)], eliminate=True, eps_max=0.1, t_erase=0,
                   elimination_rule=rule)
    f = net.features(np.array([0.11, 0.0]), Features())
    removed = net.update_traces_and_eliminate(f)
    assert net.n == n_left
    if rule == "most_active":
        assert [uid for uid, _ in removed] == [1]  # the unit nearest s(t)


def test_a_gsbfn_never_eliminates():
    net = net_with([(0.0, 0.0)], eliminate=False, eps_max=0.0, t_erase=0)
    for _ in range(10):
        assert net.update_traces_and_eliminate(net.features(np.zeros(2), Features())) == []
    assert net.n == 1


def test_growth_beyond_capacity_keeps_units_and_cap_is_enforced():
    net = BasisNetwork(2, 3, params(initial_capacity=2, growth_block=2, max_units=5))
    for i in range(5):
        net.allocate(np.array([float(i), 0.0]))
        net.w[i] = i
    assert net.n == 5 and len(net.c) >= 5
    assert net.centres()[:, 0] == pytest.approx(range(5))
    assert net.weights()[:, 0] == pytest.approx(range(5))
    with pytest.raises(UnitCapError, match="max_units=5"):
        net.allocate(np.zeros(2))


def agent_with_units():
    ap = AgentParams(gamma=0.9, beta=0.1, alpha=0.02, lam=0.6, u_max=(0.5, 0.5))
    ag = ActorCritic(2, ap, params(), params())
    for net in (ag.actor, ag.critic):
        net.allocate(np.array([0.0, 0.0]))
        net.allocate(np.array([0.5, 0.0]))
    ag.actor.w[:2] = [[0.2, -0.4], [1.0, 0.3]]
    ag.critic.w[:2, 0] = [-1.0, -2.0]
    return ag


def test_eq1_to_eq6_one_step_by_hand():
    ag = agent_with_units()
    s, s2 = np.array([0.1, 0.0]), np.array([0.3, 0.0])
    ag.begin_trial(s)
    n = np.array([0.7, -0.2])

    def b(x):
        a = np.exp(-0.5 * (4.0 * (x - np.array([0.0, 0.5]))) ** 2)
        return a / a.sum()

    bs, bs2 = b(s[0]), b(s2[0])
    w_before = ag.actor.w[:2].copy()
    u = ag.act(s, n).copy()
    x = bs @ w_before + n
    assert u == pytest.approx(0.5 * (2 / (1 + np.exp(-x)) - 1))  # Eq. (1)

    ag.learn(s, -1.0, s2, terminated=False)
    v = np.array([-1.0, -2.0])
    delta = -1.0 + 0.9 * (bs2 @ v) - bs @ v  # Eqs. (2), (3)
    assert ag.last_delta == pytest.approx(delta)
    assert ag.actor.w[:2] == pytest.approx(w_before + 0.1 * delta * np.outer(bs, n))  # Eq. (4)
    e = bs  # Eq. (6) from e = 0
    assert ag.critic.e[:2] == pytest.approx(e)
    assert ag.critic.w[:2, 0] == pytest.approx(v + 0.02 * delta * e)  # Eq. (5)

    # A second step: the trace decays by gamma * lambda and adds b(s(t)).
    v1 = ag.critic.w[:2, 0].copy()
    ag.act(s2, np.zeros(2))
    ag.learn(s2, -1.0, s, terminated=True)
    delta2 = -1.0 + 0.0 - bs2 @ v1  # terminal: V(s(t+1)) = 0
    assert ag.last_delta == pytest.approx(delta2)
    assert ag.critic.e[:2] == pytest.approx(0.9 * 0.6 * bs + bs2)
    assert ag.critic.w[:2, 0] == pytest.approx(v1 + 0.02 * delta2 * (0.9 * 0.6 * bs + bs2))


def test_allocation_uses_h_per_network():
    """Actor: h = delta * n_j; critic: h = delta (Eq. 10). A new unit sits at c = s(t), w = 0."""
    ap = AgentParams(gamma=0.9, beta=0.1, alpha=0.02, lam=0.6, u_max=(0.5, 0.5))
    ag = ActorCritic(2, ap, params(), params())
    s = np.array([1.0, 2.0])
    ag.begin_trial(s)
    ag.act(s, np.array([0.1, -0.2]))  # |h_actor| = |delta| * 0.2
    events = ag.learn(s, -1.0, s + 0.1, terminated=False)  # delta = -1 on empty networks
    kinds = {(net, kind) for net, kind, *_ in events}
    assert kinds == {("critic", "allocate")}  # |delta| = 1 > 0.5, but |h_actor| = 0.2 < 0.5
    assert ag.critic.centres()[0] == pytest.approx(s) and ag.critic.w[0, 0] == 0.0
    ag.act(s + 5, np.array([0.0, 0.8]))
    events = ag.learn(s + 5, -1.0, s + 5.1, terminated=False)
    assert ("actor", "allocate") in {(net, kind) for net, kind, *_ in events}
    assert ag.actor.centres()[0] == pytest.approx(s + 5) and (ag.actor.w[0] == 0.0).all()
