"""Elementary functions of the kernels whose last bits matter: exp on (-708, 0] within one ulp of
the C library's and branch-free (so that a loop of it vectorizes), and a correctly rounded hypot
(the reference maze uses Python's math.hypot)."""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import types
from numba.extending import intrinsic


@intrinsic
def _bits_as_float(typingctx, bits):
    """The float64 whose bit pattern is the int64 `bits` (no instruction)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # ln 2 split so that k * _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.90821492927058770002e-10
_C = [1.0 / math.factorial(k) for k in range(14)]
_C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9, _C10, _C11, _C12, _C13 = _C[2:]


@njit(cache=True, inline="always")
def exp_nonpos(x):
    """exp(x) for -708 <= x <= 0, at most one ulp from the C library's; branch-free so that a loop
    of it vectorizes. exp(x) = 2^k exp(r), |r| <= ln2 / 2, exp(r) by its Taylor series to r^13
    (truncation < 1e-17)."""
    kf = np.floor(x * _LOG2E + 0.5)
    r = (x - kf * _LN2_HI) - kf * _LN2_LO
    p = _C13
    p = p * r + _C12
    p = p * r + _C11
    p = p * r + _C10
    p = p * r + _C9
    p = p * r + _C8
    p = p * r + _C7
    p = p * r + _C6
    p = p * r + _C5
    p = p * r + _C4
    p = p * r + _C3
    p = p * r + _C2
    p = p * r + 1.0
    p = p * r + 1.0
    return p * _bits_as_float((np.int64(kf) + 1023) << 52)  # times 2^k, k >= -1022: a normal double


@njit(cache=True, inline="always")
def _two_prod(a, b):
    """a * b = p + err exactly (Veltkamp split; |a|, |b| < 2^996)."""
    p = a * b
    t = 134217729.0 * a
    ah = t - (t - a)
    al = a - ah
    t = 134217729.0 * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2), correctly rounded except in astronomically rare cases, so that it agrees
    with Python's math.hypot (which the reference maze uses) where the C library's does not."""
    ax, ay = abs(x), abs(y)
    big = max(ax, ay)
    if big == 0.0 or not math.isfinite(big) or math.isnan(ax + ay):
        return math.hypot(x, y)
    _, ex = math.frexp(big)
    ax = math.ldexp(ax, -ex)  # scaled so that the squares neither overflow nor underflow
    ay = math.ldexp(ay, -ex)
    p1, e1 = _two_prod(ax, ax)
    p2, e2 = _two_prod(ay, ay)
    s = p1 + p2  # s + lo = ax^2 + ay^2 (to ~2^-100)
    bb = s - p1
    lo = (((p1 - (s - bb)) + (p2 - bb)) + e1) + e2
    h = math.sqrt(s + lo)
    hh, he = _two_prod(h, h)
    h += (((s - hh) - he) + lo) / (2.0 * h)  # one Newton step on the exact residual
    return math.ldexp(h, ex)
