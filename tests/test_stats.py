"""The report's statistics on inputs with known answers."""

import pytest

from gsbfn.core.stats import Estimate, difference_interval, fisher_two_sided, mean_interval, success_interval, verdict


def test_fisher_on_the_papers_counts():
    # AE 18/20 vs A 9/20: the two-sided p of Fisher's exact test is about 0.006.
    assert fisher_two_sided(18, 20, 9, 20) == pytest.approx(0.00573, abs=5e-5)  # summed hypergeometric tail
    assert fisher_two_sided(10, 20, 10, 20) == pytest.approx(1.0)


def test_wilson_interval():
    e = success_interval(18, 20)
    assert e.value == 0.9
    assert e.low == pytest.approx(0.699, abs=1e-3) and e.high == pytest.approx(0.972, abs=1e-3)
    z = success_interval(0, 20)
    assert z.low == 0.0 and z.high == pytest.approx(0.161, abs=1e-3)


def test_bootstrap_intervals_cover_and_are_repeatable():
    x = [1.0, 2.0, 3.0, 4.0, 5.0]
    e = mean_interval(x, seed=1)
    assert e.value == 3.0 and 1.0 <= e.low < 3.0 < e.high <= 5.0
    assert mean_interval(x, seed=1) == e
    d = difference_interval([10.0, 11.0, 12.0], [1.0, 2.0, 3.0], seed=1)
    assert d.value == 9.0 and d.low > 0
    assert mean_interval([2.0, 2.0]) == Estimate(2.0, 2.0, 2.0)


@pytest.mark.parametrize("est,better_is_ae,expected", [
    (Estimate(5, 1, 9), True, "reproduced"),
    (Estimate(-5, -9, -1), True, "not reproduced"),
    (Estimate(2, -1, 5), True, "partly"),
    (Estimate(-2, -5, 1), True, "not reproduced"),
    (Estimate(-5, -9, -1), False, "reproduced"),   # fewer steps is better
])
def test_verdict_rule(est, better_is_ae, expected):
    assert verdict(better_is_ae, est) == expected
