"""What the positive control's runs record of their episodes, shared by the Stable-Baselines3
learners (train.py) and the open-loop search (open_loop.py): the tally of finished episodes, the
env wrapper that writes a row per episode (and keeps what a resumed run replays). Nothing here
imports torch."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class Tally:
    """The finished episodes of all of a run's envs, in the order they finished, and the env
    steps taken (the vectorized env steps its envs one after the other)."""

    def __init__(self):
        self.rows: list[dict] = []
        self.env_steps = 0


class EpisodeLog(gym.Wrapper):
    """Directly around one env: a row per finished episode into the run's Tally (the env's own
    rewards, not PPO's normalized ones), and the actions of the episode under way, which a resumed
    run replays on a fresh env to rebuild its state (equal actions give bit-identical
    trajectories). A Gymnasium env draws its start from its generator: the generator's state
    before each reset (or the reset's seed) is kept too, so that the replay starts where the
    episode did."""

    def __init__(self, env: gym.Env, tally: Tally, random_start: bool = False):
        super().__init__(env)
        self.tally = tally
        self.random_start = random_start
        self.start = None
        self._begin()

    def _begin(self) -> None:
        self.actions: list[np.ndarray] = []
        self.ret = 0.0

    def reset(self, **kwargs):
        if self.random_start:
            gen = self.env.unwrapped._np_random
            self.start = {"seed": kwargs.get("seed"), "rng": None if gen is None else gen.bit_generator.state}
        out = self.env.reset(**kwargs)
        self._begin()
        return out

    def step(self, action):
        u = np.array(action, dtype=np.float64)
        obs, r, terminated, truncated, info = self.env.step(u)
        self.actions.append(u)
        self.ret += r
        self.observe(info)
        t = self.tally
        t.env_steps += 1
        if terminated or truncated:
            t.rows.append(self.row(len(t.rows) + 1, t.env_steps, info, terminated))
        return obs, r, terminated, truncated, info

    def observe(self, info: dict) -> None:
        """What a step's info adds to the episode's row (nothing here)."""

    def row(self, n: int, env_steps: int, info: dict, terminated: bool) -> dict:
        """A finished episode as a row of episodes.csv."""
        return {"episode": n, "env_steps": env_steps, "steps": len(self.actions), "return": float(self.ret),
                "terminated": int(terminated)}

    def state(self) -> dict:
        k = self.action_space.shape[0]
        return {"actions": np.array(self.actions).reshape(-1, k), "ret": self.ret, "start": self.start,
                **self.extra_state()}

    def extra_state(self) -> dict:
        return {}

    def restore(self, state: dict) -> np.ndarray:
        """Rebuild the episode under way from its start and actions (on the env itself, past the
        tally); the observation it reaches."""
        start = state.get("start")
        if start is not None and start["seed"] is None and start["rng"] is not None:
            self.env.unwrapped.np_random.bit_generator.state = start["rng"]
        obs, _ = self.env.reset(seed=None if start is None else start["seed"])
        self.start = start
        for u in state["actions"]:
            obs, *_ = self.env.step(u)
        self.actions = [np.array(u) for u in state["actions"]]
        self.ret = state["ret"]
        self.restore_extra(state)
        return obs

    def restore_extra(self, state: dict) -> None:
        pass


class HumanoidEpisodeLog(EpisodeLog):
    """The humanoid's rows: the measures of trials.csv (breast height, pitch, fall, Fig. 10's stage)."""

    def __init__(self, env: gym.Env, rise_height: float, tally: Tally):
        self.rise_height = float(rise_height)
        super().__init__(env, tally)

    def _begin(self) -> None:
        super()._begin()
        self.max_y = -np.inf

    def observe(self, info: dict) -> None:
        self.max_y = max(self.max_y, info["y"])

    def row(self, n: int, env_steps: int, info: dict, terminated: bool) -> dict:
        return episode_row(n, env_steps, len(self.actions), self.ret, info, self.max_y, self.rise_height)

    def extra_state(self) -> dict:
        return {"max_y": self.max_y}

    def restore_extra(self, state: dict) -> None:
        self.max_y = state["max_y"]


def episode_row(n: int, env_steps: int, steps: int, ret: float, info: dict, max_y: float, rise_height: float) -> dict:
    """A finished episode as a row of episodes.csv (the same measures as trials.csv's)."""
    from ...tasks.humanoid.env import trial_stage

    fell, success, pitch = bool(info["fell"]), bool(info["success"]), float(info["pitch"])
    return {"episode": n, "env_steps": env_steps, "steps": steps, "return": float(ret), "success": int(success),
            "fell": int(fell), "max_height": float(max_y), "final_height": float(info["y"]), "final_pitch": pitch,
            "stage": trial_stage(fell, pitch, float(max_y), success, rise_height)}
