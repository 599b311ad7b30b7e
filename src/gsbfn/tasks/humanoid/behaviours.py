"""Three scripted behaviours of the stand-up task and what each earns under a reading of Eq. (17).

Before training on a reading of the paper, check what it makes optimal: if sitting still or
falling at once earns more than standing up, a learner that maximizes the return should not
stand, whatever its function approximator. The three behaviours:

* ``sit``: all joint commands 0 for the whole trial (the robot stays on the chair);
* ``fall``: the hips open at full speed (u = (+u_max, 0, 0)): the trunk is thrown back and the
  robot falls backward off the chair within about 0.25 s (Fig. 10's stage i, at once);
* ``stand``: the scripted open-loop stand-up of :func:`env.stand_up_actions` (up by 1.9 s, then
  held until t_total: a success).

Each is simulated once per environment configuration; its rewards are those the env returns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .env import HumanoidParams, HumanoidStandUpEnv, stand_up_actions

BEHAVIOURS = ("sit", "fall", "stand")


def behaviour_actions(name: str, params: HumanoidParams) -> np.ndarray:
    """The open-loop actions (n_steps, 3) of one behaviour."""
    n = int(round(params.t_total / params.dt))
    if name == "sit":
        return np.zeros((n, 3))
    if name == "fall":
        return np.tile([params.u_max, 0.0, 0.0], (n, 1))
    if name == "stand":
        return stand_up_actions(params)
    raise ValueError(f"behaviour {name!r}; allowed: {', '.join(BEHAVIOURS)}")


@dataclass(frozen=True)
class Rollout:
    """One behaviour's trial: its per-step rewards and how it ended."""

    name: str
    rewards: np.ndarray  # r(t) of each control step
    fell: bool
    success: bool
    max_height: float  # highest breast height [m]

    @property
    def steps(self) -> int:
        return len(self.rewards)

    def undiscounted(self) -> float:
        return float(np.sum(self.rewards))

    def discounted(self, gamma: float) -> float:
        """sum_t gamma^t r(t) from the start of the trial (gamma per control step); gamma = 1 (ARS's
        undiscounted objective) is the plain sum, to the bit, not a dot product rounded another way."""
        if gamma == 1.0:
            return self.undiscounted()
        return float(np.dot(gamma ** np.arange(self.steps), self.rewards))


def rollout(name: str, params: HumanoidParams) -> Rollout:
    """Simulate one behaviour from the sitting start."""
    env = HumanoidStandUpEnv(params)
    env.reset()
    rewards, fell, success, max_y = [], False, False, -np.inf
    for u in behaviour_actions(name, params):
        _, r, terminated, truncated, info = env.step(u)
        rewards.append(r)
        max_y = max(max_y, info["y"])
        if terminated or truncated:
            fell, success = bool(info["fell"]), bool(info["success"])
            break
    env.close()
    return Rollout(name, np.array(rewards), fell, success, float(max_y))


def returns_table(params: HumanoidParams, gamma: float) -> dict:
    """Each behaviour's steps, outcome and returns (undiscounted; discounted from t = 0 with the
    per-step gamma), the behaviour the discounted return ranks first, and the reward of the
    first step of sitting (the TD error of an untrained critic, V = 0, at the start)."""
    rolls = {name: rollout(name, params) for name in BEHAVIOURS}
    out = {name: {"steps": ro.steps, "fell": ro.fell, "success": ro.success, "max_height": ro.max_height,
                  "return": ro.undiscounted(), "discounted": ro.discounted(gamma)}
           for name, ro in rolls.items()}
    best = max(BEHAVIOURS, key=lambda b: out[b]["discounted"])
    return {"gamma_per_step": gamma, "behaviours": out, "best_discounted": best,
            "sit_first_reward": float(rolls["sit"].rewards[0])}
