"""What one trial leaves: the result type every trial runner returns (the reference loop in
run/trial.py and the maze's compiled trial alike)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TrialResult:
    steps: int
    ret: float
    success: bool
    info: dict  # the last step's info
    max_y: float  # highest info["y"] of the trial (humanoid breast height); nan if none
    counts: dict = field(default_factory=dict)  # allocations / eliminations per network
    path: np.ndarray | None = None  # the pose after reset and after each step
    rewards: np.ndarray | None = None  # r(t) of each step
    events: list = field(default_factory=list)  # (step in trial, network, kind, unit id, centre, detail)
    terminated: bool = False  # the last step reached a terminal state (not a time limit)


def tenth_size(n: int) -> int:
    """How many of n trials (or episodes) make "the last tenth" that every run summary and page
    averages over: n // 10, and at least one."""
    return max(1, int(n) // 10)


def last_tenth(seq):
    """The last tenth of a run's trials or episodes (a list, or an array along its first axis)."""
    return seq[-tenth_size(len(seq)):]
