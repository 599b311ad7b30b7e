"""Intervals and tests for the report: arrays in, numbers out (scipy.stats underneath).

Every resampling takes an explicit seed, so the report is the same each time it is written.
scipy.stats is imported by the functions that use it (about a second of CPU to import): every figure
and page job imports this module, few of them compute an interval.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Estimate:
    value: float
    low: float
    high: float

    def fmt(self, digits: int = 1) -> str:
        return f"{self.value:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def success_interval(k: int, n: int) -> Estimate:
    """k successes of n runs: the rate with its 95 % Wilson score interval."""
    from scipy import stats

    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return Estimate(k / n, float(ci.low), float(ci.high))


def fisher_two_sided(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p of Fisher's exact test of k1/n1 against k2/n2."""
    from scipy import stats

    return float(stats.fisher_exact([[k1, n1 - k1], [k2, n2 - k2]], alternative="two-sided").pvalue)


def mean_interval(x, seed: int = 0) -> Estimate:
    """Mean of per-run values (shape: runs) with a 95 % percentile-bootstrap interval."""
    x = np.asarray(x, dtype=float)
    if len(x) < 2 or np.all(x == x[0]):
        return Estimate(float(x.mean()), float(x.mean()), float(x.mean()))
    from scipy import stats

    res = stats.bootstrap((x,), np.mean, confidence_level=CONFIDENCE, n_resamples=10_000, method="percentile",
                          rng=np.random.default_rng(seed))
    return Estimate(float(x.mean()), float(res.confidence_interval.low), float(res.confidence_interval.high))


def difference_interval(x, y, seed: int = 0) -> Estimate:
    """mean(x) - mean(y) of two independent groups of runs, with a 95 % bootstrap interval."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    diff = float(x.mean() - y.mean())
    if len(x) < 2 or len(y) < 2 or (np.all(x == x[0]) and np.all(y == y[0])):
        return Estimate(diff, diff, diff)
    from scipy import stats

    res = stats.bootstrap((x, y), lambda a, b: np.mean(a) - np.mean(b), confidence_level=CONFIDENCE,
                          n_resamples=10_000, method="percentile", rng=np.random.default_rng(seed))
    return Estimate(diff, float(res.confidence_interval.low), float(res.confidence_interval.high))


def verdict(better_is_ae: bool, interval: Estimate) -> str:
    """The report's rule for a claim 'AE is better than A' on a difference AE - A (or on a
    difference where better means larger when better_is_ae, smaller otherwise):
    reproduced when the whole 95 % interval lies on the paper's side of 0; not reproduced when
    it lies wholly on the other side; partly when it straddles 0 but the estimate is on the
    paper's side; else not reproduced."""
    sign = 1.0 if better_is_ae else -1.0
    lo, hi, v = sorted((sign * interval.low, sign * interval.high)) + [sign * interval.value]
    if lo > 0:
        return "reproduced"
    if hi < 0:
        return "not reproduced"
    return "partly" if v > 0 else "not reproduced"
