"""The fixed-grid baseline: the "grid allocation" the paper argues against (Sec. 1).

A grid GSBFN places its units on a regular grid over the state box before learning starts and
never allocates or eliminates. Its resolution is the one A-GSBFN's allocation test guarantees:
Eq. (10) adds a unit wherever max_i a_i(s) < a_min, so after allocation every visited state has
max_i a_i(s) >= a_min, with a_i(s) = exp(-1/2 ||M (s - c_i)||^2) (Eq. 9). The grid gives every
state of the box that coverage, and so answers two questions with one function: how many units
the maze's 2-D arena needs (its runs then learn with them), and how many the humanoid's 8-D state
of Eq. (15) would need (the curse of dimensionality, as a number).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CoveringGrid:
    """Unit centres on a regular grid: the product of one axis of centre coordinates per dimension."""

    axes: tuple[np.ndarray, ...]
    """Centre coordinates along each dimension (cell midpoints)."""
    spacing: tuple[float, ...]
    """Distance between neighbouring centres along each dimension."""

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(ax) for ax in self.axes)

    @property
    def count(self) -> int:
        """Number of units (an exact Python integer: an 8-D count does not fit in memory as centres)."""
        return math.prod(self.shape)

    def centres(self) -> np.ndarray:
        """Every centre, (count, dim), the first dimension varying slowest (a fixed order, so the
        units' ids and the runs are deterministic)."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([g.ravel() for g in mesh], axis=1)


def covering_grid(low, high, shape, a_min: float) -> CoveringGrid:
    """The coarsest regular grid (by this construction) over the box [low, high] on which every
    state s of the box has max_i a_i(s) >= a_min for the shape matrix M = diag(shape).

    The state farthest from every centre is a corner of its grid cell, at the cell's
    half-diagonal: a_i there is exp(-1/2 sum_j (m_j h_j / 2)^2) for spacings h_j. Requiring it to be
    at least a_min gives 1/2 sum_j (m_j h_j / 2)^2 <= ln(1/a_min). The budget is split equally over
    the dimensions, m_j h_j / 2 = sqrt(2 ln(1/a_min) / d): for a box much larger than a cell this
    minimises the count prod_j L_j / h_j under the constraint (by the AM-GM inequality), and it is
    what a grid laid out in M's own units looks like. Each dimension then gets n_j = ceil(L_j / h_j)
    cells of width L_j / n_j <= h_j, with a unit at each cell's midpoint.
    """
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    m = np.asarray(shape, dtype=np.float64)
    if not (low.ndim == 1 and low.shape == high.shape == m.shape and len(m) >= 1):
        raise ValueError(f"low, high and shape need one entry per dimension each, got {low.shape}, {high.shape}, {m.shape}")
    if not np.all(high > low):
        raise ValueError(f"the box needs low < high in every dimension, got low {low.tolist()}, high {high.tolist()}")
    if not np.all(m > 0):
        raise ValueError(f"shape entries must be positive, got {m.tolist()}")
    if not 0.0 < a_min < 1.0:
        raise ValueError(f"a_min must lie in (0, 1), got {a_min}")
    half = math.sqrt(2.0 * math.log(1.0 / a_min) / len(m))  # m_j h_j / 2 in every dimension
    h_max = 2.0 * half / m
    axes, spacing = [], []
    for lo, hi, h in zip(low, high, h_max):
        n = max(1, math.ceil((hi - lo) / h))
        step = (hi - lo) / n
        axes.append(lo + step * (np.arange(n) + 0.5))
        spacing.append(float(step))
    return CoveringGrid(tuple(axes), tuple(spacing))


def max_activation(grid_centres: np.ndarray, points: np.ndarray, shape) -> np.ndarray:
    """max_i a_i(s) (Eq. 9) of the given centres at each of the points (rows)."""
    m = np.asarray(shape, dtype=np.float64)
    d = (points[:, None, :] - grid_centres[None, :, :]) * m
    return np.exp(-0.5 * np.min(np.einsum("pij,pij->pi", d, d), axis=1))
