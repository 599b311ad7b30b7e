"""Any registered Gymnasium environment with a flat Box observation and a Box action, as a task
of the learner (what `gsbfn train --env ID` trains), and the random-policy rollouts that tell the
run spec the task's scales (run/spec.py turns them into M of Eq. (9) and the reward's scale).

`make_box_env(env_id)` builds the env with `gymnasium.make` and refuses, with one line naming
what is wrong and what is allowed, an unknown id, a Discrete or image observation or action
space, an env without a time limit, and a missing optional dependency (naming the extra that
installs it). `BoxTask` is the env as the trial loop steps it: float64 states, the agent's
symmetric action u in (-u_max, u_max) moved to the centre of the env's action box, the episode
length from the env's own TimeLimit, and the env's random generator readable and settable (a
checkpoint carries it: these envs draw their start states from it).

Like the maze and the humanoid, nothing here knows the learner.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import gymnasium
import numpy as np
from gymnasium import spaces

from ..core.errors import EnvError

# A missing module that an env needs -> the project's optional extra that installs it.
EXTRAS = {"mujoco": "mujoco", "imageio": "mujoco"}
EXTRA_INSTALL = {"mujoco": "pip install -r requirements/ladder.txt (or pip install -e '.[mujoco]')"}


@dataclass(frozen=True)
class GymParams:
    """A Gymnasium env as a run's task (what RunSpec.env holds for it)."""

    env_id: str
    """Its registered id, e.g. Pendulum-v1."""


def make_box_env(env_id: str) -> "BoxTask":
    """gymnasium.make(env_id) as a BoxTask, or EnvError saying why it cannot be one."""
    if env_id not in gymnasium.registry:
        near = difflib.get_close_matches(env_id, list(gymnasium.registry), n=3)
        hint = f" (did you mean {', '.join(near)}?)" if near else ""
        raise EnvError(f"--env {env_id}: not a registered Gymnasium environment{hint}")
    try:
        env = gymnasium.make(env_id)
    except gymnasium.error.DependencyNotInstalled as exc:
        raise EnvError(f"--env {env_id}: {missing_dependency(str(exc))}") from None
    except ModuleNotFoundError as exc:
        raise EnvError(f"--env {env_id}: {missing_dependency(f'the module {exc.name!r} is not installed')}") from None
    try:
        return box_task(env, f"--env {env_id}")
    except EnvError:
        env.close()
        raise


def box_task(env: gymnasium.Env, what: str) -> "BoxTask":
    """An env made elsewhere (gymnasium.make, or by a user) as a BoxTask, or EnvError beginning
    with `what` saying why it cannot be one."""
    name = what.removeprefix("--env ")
    try:
        check_spaces(name, env.observation_space, env.action_space)
    except EnvError as exc:
        raise EnvError(str(exc).replace(f"--env {name}", what, 1)) from None
    if env.spec is None or env.spec.max_episode_steps is None:
        raise EnvError(f"{what}: the environment has no time limit (max_episode_steps); "
                       "register it with one, or make it with gymnasium.make(..., max_episode_steps=N)")
    return BoxTask(env)


def box_env_like(env: gymnasium.Env) -> "BoxTask":
    """A second env like `env`, as a BoxTask, so that the random-policy rollouts do not run on the
    env a run learns on: made anew from its spec (its id, keyword arguments and wrappers), or, where
    a wrapper cannot be made again from the spec (one without recorded arguments), a deep copy."""
    try:
        other = gymnasium.make(env.spec)
    except (ValueError, TypeError, gymnasium.error.Error):
        import copy

        try:
            other = copy.deepcopy(env)
        except Exception as exc:  # (what a copy of an arbitrary env raises is the env's own)
            raise EnvError(f"the env {env.spec.id}: no second env like it can be made for the random-policy "
                           f"rollouts (neither from its spec nor by a copy: {exc}); pass its id instead") from None
    return box_task(other, f"the env {env.spec.id}")


def missing_dependency(message: str) -> str:
    """Gymnasium's message for a missing dependency, with this project's extra where one installs it."""
    low = message.lower()
    extra = next((x for mod, x in EXTRAS.items() if mod in low), None)
    if extra is None:
        return f"a dependency is missing: {message}"
    return f"a dependency is missing ({message}): install the optional '{extra}' extra: {EXTRA_INSTALL[extra]}"


def check_spaces(env_id: str, obs_space, act_space) -> None:
    """The learner's state is a vector and its action a bounded vector (Eqs. 1 and 9)."""
    for what, space in (("observation", obs_space), ("action", act_space)):
        if not isinstance(space, spaces.Box):
            raise EnvError(f"--env {env_id}: the {what} space is {space}; GSBFN needs a Box ({what}s as a flat "
                           "vector of floats): Discrete, MultiDiscrete, Dict and Tuple spaces are not supported")
        if len(space.shape) != 1:
            kind = "an image" if len(space.shape) >= 2 else "a scalar"
            raise EnvError(f"--env {env_id}: the {what} space is {kind} Box of shape {space.shape}; GSBFN needs a "
                           f"flat vector (shape (n,))")
    if not (np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))):
        raise EnvError(f"--env {env_id}: the action space {act_space} is unbounded; u_max of Eq. (1) needs finite "
                       "bounds")


class BoxTask(gymnasium.Wrapper):
    """A Box/Box Gymnasium env as the trial loop steps it.

    ## Action Space
    `Box(-u_max, u_max)` with u_max = (high - low) / 2 of the env's action box: the actor's
    u_j = u_j^max g(...) of Eq. (1); `step` sends (low + high) / 2 + u to the env.

    ## Observation Space
    The env's, as float64: s(t) is the observation itself.

    ## Episode End
    The env's own `terminated` (a terminal state) and `truncated` (its TimeLimit: not a terminal
    state for the critic).
    """

    def __init__(self, env: gymnasium.Env):
        super().__init__(env)
        low = np.asarray(env.action_space.low, dtype=np.float64)
        high = np.asarray(env.action_space.high, dtype=np.float64)
        self.centre = (low + high) / 2.0
        self.u_max = (high - low) / 2.0
        self.action_space = spaces.Box(-self.u_max, self.u_max, dtype=np.float64)
        ob = env.observation_space
        self.observation_space = spaces.Box(np.asarray(ob.low, np.float64), np.asarray(ob.high, np.float64),
                                            dtype=np.float64)
        self.env_id = env.spec.id
        self.max_episode_steps = int(env.spec.max_episode_steps)
        self._action = np.zeros(len(low))

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        return np.array(obs, dtype=np.float64), info

    def step(self, u):
        np.add(self.centre, u, out=self._action)
        obs, r, terminated, truncated, info = self.env.step(self._action)
        return np.array(obs, dtype=np.float64), float(r), bool(terminated), bool(truncated), info

    def rng_state(self) -> dict:
        """The state of the generator the env draws its start states from."""
        return self.env.unwrapped.np_random.bit_generator.state

    def set_rng_state(self, state: dict) -> None:
        self.env.unwrapped.np_random.bit_generator.state = state


@dataclass(frozen=True)
class Calibration:
    """What uniformly random actions show of a task: the scales the run spec's rule reads."""

    episodes: int
    """Random-policy episodes, the k-th reset with seed `seed` + k."""
    seed: int
    spread: tuple[float, ...]
    """Standard deviation of each state entry over every state visited."""
    mean: tuple[float, ...]
    low: tuple[float, ...]
    """Smallest and largest value of each entry seen."""
    high: tuple[float, ...]
    reward_rms: float
    """Root mean square of the per-step rewards."""
    returns: tuple[float, ...]
    """Each episode's return."""
    lengths: tuple[int, ...]

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def random_episodes(env: BoxTask, reset_seeds, action_seed: int):
    """Episodes of actions drawn uniformly from the action box by a generator of their own
    (seeded with action_seed), the k-th from env.reset(seed=reset_seeds[k]): (states, rewards)
    of each, the states including the first."""
    rng = np.random.default_rng(action_seed)
    for seed in reset_seeds:
        s, _ = env.reset(seed=int(seed))
        states, rewards = [s], []
        while True:
            s, r, terminated, truncated, _ = env.step(rng.uniform(-env.u_max, env.u_max))
            states.append(s)
            rewards.append(r)
            if terminated or truncated:
                break
        yield np.array(states), np.array(rewards)


def calibrate(env: BoxTask, episodes: int, seed: int) -> Calibration:
    """`episodes` random-policy episodes (random_episodes), reset with seeds seed, seed + 1, ...,
    the actions drawn from a generator seeded with `seed`."""
    runs = list(random_episodes(env, range(seed, seed + episodes), seed))
    x, r = np.concatenate([s for s, _ in runs]), np.concatenate([r for _, r in runs])
    fl = lambda a: tuple(float(v) for v in a)  # noqa: E731
    return Calibration(episodes, seed, fl(x.std(axis=0)), fl(x.mean(axis=0)), fl(x.min(axis=0)), fl(x.max(axis=0)),
                       float(np.sqrt(np.mean(r * r))), fl(rw.sum() for _, rw in runs), tuple(len(rw) for _, rw in runs))


def random_policy_returns(env: BoxTask, episodes: int, seed: int, action_seed: int = 0) -> list[float]:
    """Returns of the random policy over `episodes` episodes reset with seeds seed, seed + 1, ...
    (a run's evaluation episodes): what "beats a random policy" is measured against."""
    return [float(r.sum()) for _, r in random_episodes(env, range(seed, seed + episodes), action_seed)]


def idle_policy_returns(env: BoxTask, episodes: int, seed: int) -> list[float]:
    """Returns of the do-nothing policy, the centre of the action box at every step (zero torque,
    zero force), over `episodes` episodes reset with seeds seed, seed + 1, ... (a run's evaluation
    episodes): a policy that has learned nothing but to keep still, which "learns" must also beat."""
    out = []
    for k in range(seed, seed + episodes):
        env.reset(seed=int(k))
        total, action = 0.0, np.zeros_like(np.asarray(env.u_max, dtype=float))
        while True:
            _, r, terminated, truncated, _ = env.step(action)
            total += float(r)
            if terminated or truncated:
                break
        out.append(total)
    return out
