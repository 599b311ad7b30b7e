"""One model object for A-GSBFN, AE-GSBFN and the fixed grid, in Stable-Baselines3's conventions,
on the same run spec, compiled learner and trial loop as `gsbfn train` (run/spec.py's
make_run_spec, run/trial.py's start_learning and Learning.trial). A walk-through:
docs/tutorial.md. `import gsbfn` loads neither numba nor DART; this module is imported
when `gsbfn.GSBFN` is first used.

    from gsbfn import GSBFN
    model = GSBFN("Pendulum-v1", method="ae", seed=1, gamma=0.99)
    model.learn(20_000, progress_bar=True)
    action, _ = model.predict(obs, deterministic=True)
    model.save("pendulum-ae.zip"); model = GSBFN.load("pendulum-ae.zip")

The keywords are keys of the configuration (KEYWORDS: each a key of the run's section of
config.yaml, validated by the same schema as the file). A model learns whole episodes: `learn`
stops at the first episode end at or past its budget, so that a model is always at an episode
boundary when `learn` returns, which is where `save` is exact.
"""

from __future__ import annotations

import io
import json
import sys
import zipfile
from pathlib import Path
from typing import Callable

import numpy as np

from ..core import config as C
from ..core.errors import ConfigError, EnvError
from ..core.files import atomic_write_bytes, npz_bytes
from ..learner.agent import g
from ..learner.network import Features
from ..tasks import HUMANOID_ID, MAZE_ID
from ..tasks.external import Calibration
from ..tasks.maze import ContinuousMaze
from . import progress
from .spec import GYM, make_run_spec
from .train import History, trials_csv_bytes
from .trial import GRID_PLACED, compile_notice, start_learning, trial_columns, unit_events

KEYWORDS = {
    # the actor-critic (Eqs. 1-6)
    "gamma": "agent.gamma", "gamma_per": "agent.gamma_per", "beta": "agent.beta", "alpha": "agent.alpha",
    "lambda_": "agent.lambda", "lambda_per": "agent.lambda_per", "noise_model": "agent.noise.model",
    "noise_sigma": "agent.noise.sigma", "noise_correlation": "agent.noise.correlation",
    "goal_value": "agent.goal_value", "reset_activation_trace": "agent.reset_activation_trace",
    "actor_trace": "agent.actor_trace", "actor_lambda": "agent.actor_lambda",  # (beyond the paper)
    # the basis networks (Eqs. 8-13)
    "shape": "network.shape", "delta_max": "network.delta_max", "a_min": "network.a_min",
    "allocation_test": "network.allocation_test", "T_add": "network.T_add", "kappa": "network.kappa",
    "eps_max": "network.eps_max", "T_erase": "network.T_erase", "elimination_rule": "network.elimination_rule",
    "eta_initial": "network.eta_initial", "initial_capacity": "network.initial_capacity",
    "growth_block": "network.growth_block", "max_units": "network.max_units",
    "backend": "backend", "progress_every": "progress_every",
    # a Gymnasium env's rule for M and the reward's scale (ladder.learner only)
    "shape_scale": "shape_scale", "reward_rms": "reward_rms", "calibration_episodes": "calibration.episodes",
    "calibration_seed": "calibration.seed", "grid_width": "grid_width",
}
"""The model's keywords -> the key of the run's section they set (ladder.learner for a Gymnasium
env, maze or humanoid for the project's tasks); `lambda_` because lambda is Python's."""

SAVE_FORMAT = 1
LOADED = "present when the model was loaded"  # (a recording's event for a loaded model's units)
_PREDICT_STREAM = 1  # the spawn key of predict's own generator (deterministic=False)


def section_of(task: str) -> tuple[str, ...]:
    """Where a run of this task reads its parameters in the configuration."""
    return ("ladder", "learner") if task == GYM else (task,)


def configuration(task: str, config: dict | str | Path | None, params: dict) -> dict:
    """The resolved configuration of a model: `config` (a partial configuration of the shape of
    config.yaml, or a YAML file) with the keywords laid over the task's section, validated by
    the schema; ConfigError in one line naming the keyword, its key and what is allowed."""
    raw = C.load_raw(config) if isinstance(config, (str, Path)) else dict(config or {})
    section = section_of(task)
    settings = []
    for name, value in params.items():
        if name not in KEYWORDS:
            raise ConfigError(f"GSBFN({name}=...): not a keyword; allowed: {', '.join(KEYWORDS)}")
        key = ".".join(section + (KEYWORDS[name],))
        try:
            C.schema_at(key)
        except ConfigError as exc:
            raise ConfigError(f"GSBFN({name}=...): {exc}") from None
        settings.append((name, key, value))
    for name, key, value in settings:
        node = raw
        *path, leaf = key.split(".")
        for part in path:
            node[part] = node = dict(node.get(part) or {})
        node[leaf] = value
    try:
        return C.resolve(raw)
    except ConfigError as exc:
        shown = ", ".join(f"{n}={v!r}" for n, _, v in settings)
        raise ConfigError(f"GSBFN({shown}): {exc}" if shown else str(exc)) from None


def _task_of(env) -> str:
    """maze, humanoid or gym, for an id or an env instance (DART is not imported to tell)."""
    if isinstance(env, str):
        return {MAZE_ID: "maze", HUMANOID_ID: "humanoid"}.get(env, GYM)
    inner = getattr(env, "unwrapped", env)
    if isinstance(inner, ContinuousMaze):
        return "maze"
    return "humanoid" if type(inner).__name__ == "HumanoidStandUpEnv" else GYM


def _read_only(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


class GSBFN:
    """A- or AE-GSBFN (or the fixed grid) on one environment: learn, predict, save, load.

    :param env: a Gymnasium id or an env instance. Any env with a flat Box observation, a bounded
        Box action and a time limit: the run reads ``ladder.learner`` of the configuration, and M
        of Eq. (9) and the reward's scale come from random-policy rollouts
        (``ladder.learner.calibration``) on a second env made like it (from its spec, else a copy),
        never on the instance given. ``gsbfn/ContinuousMaze-v0`` and ``gsbfn/HumanoidStandUp-v0``
        read the ``maze`` and ``humanoid`` sections instead (the maze keeps its whole-trial
        compiled loop); an instance of either must have the configuration's parameters (change
        them through ``config=``).
    :param method: ``"a"`` (A-GSBFN), ``"ae"`` (AE-GSBFN) or ``"grid"`` (the fixed grid).
    :param seed: the run's seed: the exploration noise's generator and the env's first reset.
    :param config: a partial configuration of the shape of config.yaml (a dict), or a YAML file.
    :param verbose: 1: a progress line every ``progress_every`` episodes, on stderr.
    :param params: keys of the run's section by their keyword (the table below), e.g.
        ``gamma=0.99``, validated by config.schema.yaml with the rest; ``shape`` for the maze and
        the humanoid only, ``shape_scale``, ``reward_rms``, ``calibration_episodes``,
        ``calibration_seed`` and ``grid_width`` for a Gymnasium env only.

    A bad value is refused before anything is made, in one line naming the keyword, its key and
    what is allowed:

        ConfigError: GSBFN(gamma=nan): invalid configuration: ladder.learner.agent.gamma: nan is not allowed; allowed: a finite number in [0, 1]

    `gsbfn train` takes the same keys as ``--set KEY=VALUE`` (dotted from the top of
    config.yaml, repeatable, typed by the schema), e.g. ``--set maze.agent.gamma=0.95``.
    ``num_timesteps`` counts the env steps learned so far.
    """

    def __init__(self, env, method: str = "ae", seed: int = 0, config: dict | str | Path | None = None,
                 verbose: int = 0, **params):
        if method not in C.METHODS:
            raise ConfigError(f"GSBFN(method={method!r}): allowed: {', '.join(C.METHODS)}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ConfigError(f"GSBFN(seed={seed!r}): allowed: an integer >= 0")
        self.task = _task_of(env)
        self.method, self.seed, self.verbose = method, int(seed), verbose
        self.config = configuration(self.task, config, params)
        project = {"maze": MAZE_ID, "humanoid": HUMANOID_ID}.get(self.task)
        self.env_id = project or (env if isinstance(env, str) else getattr(getattr(env, "spec", None), "id", None))
        self.calibration: Calibration | None = None
        self._setup(env)

    # ------------------------------------------------------------------ making the run
    def _setup(self, env, calibration: Calibration | None = None):
        """The spec (make_run_spec, as under `gsbfn train`) and the run's task and agent (start_learning).
        calibration: a loaded model's, made before (else the env's is made on an env of its own)."""
        from ..tasks.external import box_env_like, box_task

        own = None  # the env the model learns on, when the user gave one
        if self.task == GYM:
            if not isinstance(env, str):
                own = env if hasattr(env, "u_max") and hasattr(env, "rng_state") else box_task(env, "GSBFN(env)")
            make = (lambda _: box_env_like(env)) if own is not None else None
            self.spec = make_run_spec(self.config, GYM, self.method, self.seed, env_id=self.env_id, make_env=make,
                                      calibration=calibration)
            self.calibration = self.spec.calibration
        else:
            self.spec = make_run_spec(self.config, self.task, self.method, self.seed)
            if not isinstance(env, str):
                own = env.unwrapped  # (the maze's compiled trial steps the maze itself)
                mine = own.params
                if self.task == "humanoid":  # the learner reads neither the soles nor the gyro
                    import dataclasses

                    mine = dataclasses.replace(mine, info_sensors=self.spec.env.info_sensors)
                if mine != self.spec.env:
                    raise ConfigError(f"GSBFN(env): this {type(own).__name__}'s parameters are not those of the "
                                      f"configuration's {self.task} section: give the id {self.env_id!r} and the "
                                      f"changes as config={{'{self.task}': ...}}")
        self._learning = start_learning(self.spec, own)
        env_ = self._learning.task.env
        self.observation_space = env_.observation_space
        self.action_space = getattr(env_, "env", env_).action_space  # the env's own box (a BoxTask's inner env's)
        # predict answers in the env's own action box: the agent's u in (-u_max, u_max) around its centre
        self._centre = np.asarray(getattr(env_, "centre", np.zeros(self._learning.agent.k)), dtype=np.float64)
        self._predict_rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(_PREDICT_STREAM,)))
        self._predict_twin = None
        self._predict_f = Features(1)
        self.num_timesteps = 0
        # What a recording is made of, episode by episode, as gsbfn train keeps it (train.History).
        self._history = History()
        if self.spec.grid is not None:
            self._history.events = unit_events(self._learning.agent, 1, 0, GRID_PLACED)

    @property
    def env(self):
        """The environment the model learns on (a Gymnasium env as the trial loop steps it)."""
        return self._learning.task.env

    def get_env(self):
        """The environment the model learns on (``env``; SB3's name)."""
        return self.env

    # ------------------------------------------------------------------ learning
    def learn(self, total_timesteps: int, callback: Callable | list | None = None, progress_bar: bool = False):
        """Learn whole episodes until at least total_timesteps more env steps are done.

        :param total_timesteps: env steps to learn for (the last episode is finished, not cut: a
            model is always at an episode boundary between calls).
        :param callback: a function ``callback(model, episode)`` (or a list of them) called after
            every episode with that episode's row (the columns of trials.csv); returning False stops.
        :param progress_bar: a progress bar of env steps on stderr (tqdm's where it is installed,
            else a line of text; the bar `gsbfn train` draws on a terminal).
        :return: the model.

        Before the first trial of a checkout whose compiled learner is not in numba's cache, a
        line on stderr says that it is being compiled.
        """
        if isinstance(total_timesteps, bool) or not isinstance(total_timesteps, (int, np.integer)) or total_timesteps < 1:
            raise ConfigError(f"learn(total_timesteps={total_timesteps!r}): allowed: an integer >= 1")
        callbacks = [] if callback is None else list(callback) if isinstance(callback, (list, tuple)) else [callback]
        notice = compile_notice(self.spec)
        if notice is not None:
            print(f"gsbfn: {notice}", file=sys.stderr, flush=True)
        bar = progress.progress_bar(total_timesteps) if progress_bar else None
        run, end = self._learning, self.num_timesteps + int(total_timesteps)
        every = self.spec.progress_every
        try:
            while self.num_timesteps < end:
                trial = len(self._history.rows) + 1
                res, row = run.trial(trial, self.num_timesteps, cut=False)
                self._history.add(trial, res, row, self.spec)
                self.num_timesteps += res.steps
                if bar is not None:
                    bar.update(min(res.steps, end - (self.num_timesteps - res.steps)))
                if self.verbose and trial % every == 0:
                    recent = self._history.rows[-every:]
                    print(f"[{self.env_id or self.task}/{self.method}/seed{self.seed}] episode {trial}, "
                          f"{self.num_timesteps} steps: return (last {len(recent)}) "
                          f"{sum(r['return'] for r in recent) / len(recent):.4g}, units actor {row['n_actor']} "
                          f"critic {row['n_critic']}", file=sys.stderr, flush=True)
                if any(cb(self, dict(row)) is False for cb in callbacks):
                    break
        finally:
            if bar is not None:
                bar.close()
        return self

    # ------------------------------------------------------------------ acting
    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """The action of Eq. (1) at one observation (or a batch, one per row), in the env's own
        action box: u_j = u_j^max g(sum_i omega_ij b_i(s)) (+ n_j, N(0, noise_sigma^2) from a
        generator of predict's own, when not deterministic). Works on buffers of its own, never
        those learning reads, and returns a new array: ``(action, None)``, as SB3's models do, so
        that SB3's ``evaluate_policy(model, env)`` runs on it unchanged and does not change what
        the model learns next."""
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(-1, obs.shape[-1])
        agent = self._learning.agent
        out = np.empty((len(batch), agent.k))
        zero = np.zeros(agent.k)
        for i, s in enumerate(batch):
            noise = zero if deterministic else self._predict_rng.standard_normal(agent.k) * self.spec.noise.sigma
            out[i] = self._policy(np.ascontiguousarray(s), noise)
        out += self._centre
        return (out if obs.ndim > 1 else out[0]), None

    def _policy(self, s: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """u of Eq. (1) on the run's backend: the reference network's features into predict's own
        buffer, or a compiled twin of the agent with buffers of its own."""
        agent = self._learning.agent
        if self.spec.backend == "numpy":
            agent.actor.features(s, self._predict_f)
            x = agent.actor.output(self._predict_f) + noise
            return g(x) * agent.u_max  # Eq. (1)
        if self._predict_twin is None:
            from ..learner.compiled.session import CompiledActorCritic

            self._predict_twin = CompiledActorCritic(agent, self.spec.backend)  # (not the learning one)
        twin = self._predict_twin
        twin._call_begin(s, False)  # its index and feature buffers from the networks as they are
        return twin.act(s, noise).copy()

    # ------------------------------------------------------------------ what a user plots
    def centres(self, network: str = "actor") -> np.ndarray:
        """The units' centres c_i of the actor's or the critic's network, (N, dim), read-only."""
        return _read_only(self._net(network).centres())

    def weights(self, network: str = "actor") -> np.ndarray:
        """The units' output weights (the actor's omega_ij, (N, k); the critic's v_i, (N, 1)), read-only."""
        return _read_only(self._net(network).weights())

    def _net(self, network: str):
        if network not in ("actor", "critic"):
            raise ValueError(f"network={network!r}; allowed: actor, critic")
        return getattr(self._learning.agent, network)

    @property
    def episodes(self) -> dict[str, np.ndarray]:
        """Every episode learned so far, one entry per column of trials.csv (trial, steps, return,
        n_actor, n_critic: the unit counts after it, alloc_*/elim_*, ...), as read-only arrays."""
        cols = trial_columns(self.task)
        return {c: _read_only(np.array([r[c] for r in self._history.rows])) for c in cols}

    def trials_csv(self) -> bytes:
        """The episodes as `gsbfn train` writes them to trials.csv (the same bytes for the same
        configuration, seed and episodes: tests/test_api.py)."""
        return trials_csv_bytes(self.task, self._history.rows)

    def save_recording(self, path) -> None:
        """A Rerun recording of the episodes learned so far (`rerun FILE` replays it), as
        `gsbfn train` records a run (run/recording.py): every allocation and elimination with the
        live units' centres, the unit counts, returns and lengths per episode, and the paths of the
        episodes gsbfn train keeps (the first, every path_every-th, the first success, the last).
        Without gsbfn train's noise-free rollout after training, which would draw from the env the
        model learns on. A loaded model's recording starts at the load: the episodes before it as
        counts, returns and lengths, its units as they were loaded."""
        from .recording import write_recording  # Rerun: imported when a recording is written

        if not self._history.rows:
            raise ValueError("save_recording: nothing learned yet (call learn first)")
        write_recording(self.task, self.method, self.seed, self.env, self._history.rows, self._history.events,
                        self._history.kept_motions(), None, self.spec.frame_stride, Path(path))

    # ------------------------------------------------------------------ save and load
    def save(self, path) -> None:
        """One zip (a path or a file object): ``model.json`` (the configuration, method, seed, env
        id and a Gymnasium env's calibration: what the spec is rebuilt from), ``networks.npz``
        (centres, weights, traces, ages, ids), ``generators.json`` (the noise's, the env's start
        states' and predict's generator states) and ``episodes.npz``. Nothing is pickled, and the
        env is not saved. Exact: learning after a load gives the same bytes as learning without
        the break (tests/test_api.py)."""
        run = self._learning
        env = run.task.env
        meta = {"format": SAVE_FORMAT, "task": self.task, "method": self.method, "seed": self.seed,
                "env_id": self.env_id, "config": self.config, "num_timesteps": self.num_timesteps,
                "calibration": None if self.calibration is None else self.calibration.as_dict(),
                "observation_shape": list(self.observation_space.shape),
                "action_low": self.action_space.low.tolist(), "action_high": self.action_space.high.tolist()}
        generators = {"noise": run.rng.bit_generator.state, "predict": self._predict_rng.bit_generator.state,
                      "env": env.rng_state() if self.task == GYM else None}
        cols = trial_columns(self.task)
        parts = {"model.json": json.dumps(meta, sort_keys=True, indent=1).encode(),
                 "generators.json": json.dumps(generators, sort_keys=True).encode(),
                 "networks.npz": npz_bytes(run.agent.state_dict()),
                 "episodes.npz": npz_bytes({c: np.array([r[c] for r in self._history.rows]) for c in cols})}
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in parts.items():  # fixed dates: the same model, the same bytes
                z.writestr(zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0)), data,
                           compress_type=zipfile.ZIP_DEFLATED)
        if hasattr(path, "write"):  # a file object, as SB3's save takes
            path.write(buf.getvalue())
        else:
            atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path, env=None, verbose: int = 0) -> "GSBFN":
        """A saved model (a class method), on `env` (an instance of the same spaces) or on a new
        env of its id; an env whose spaces are not the saved ones is refused in one line."""
        with zipfile.ZipFile(path) as z:
            meta = json.loads(z.read("model.json"))
            generators = json.loads(z.read("generators.json"))
            networks = dict(np.load(io.BytesIO(z.read("networks.npz"))))
            episodes = dict(np.load(io.BytesIO(z.read("episodes.npz"))))
        if meta.get("format") != SAVE_FORMAT:
            raise ConfigError(f"{path}: a saved model of format {meta.get('format')}; this code reads {SAVE_FORMAT}")
        if env is not None and not isinstance(env, str):
            shape, act = list(env.observation_space.shape), env.action_space
            low, high = np.asarray(getattr(act, "low", np.nan)).tolist(), np.asarray(getattr(act, "high", np.nan)).tolist()
            if shape != meta["observation_shape"] or low != meta["action_low"] or high != meta["action_high"]:
                raise EnvError(f"GSBFN.load(env=...): the env's spaces (observation {tuple(shape)}, action "
                               f"[{low}, {high}]) are not the saved model's (observation "
                               f"{tuple(meta['observation_shape'])}, action [{meta['action_low']}, {meta['action_high']}])")
        model = cls.__new__(cls)
        model.task, model.method, model.seed, model.verbose = meta["task"], meta["method"], meta["seed"], verbose
        model.config, model.env_id = meta["config"], meta["env_id"]
        model.calibration = None
        cal = meta["calibration"]
        if cal is not None:
            cal = Calibration(**{k: tuple(v) if isinstance(v, list) else v for k, v in cal.items()})
        model._setup(env if env is not None else model.env_id, cal)
        run = model._learning
        run.agent.load_state_dict(networks)
        run.rng.bit_generator.state = generators["noise"]
        model._predict_rng.bit_generator.state = generators["predict"]
        if generators["env"] is not None:
            run.task.env.set_rng_state(generators["env"])
        model.num_timesteps = int(meta["num_timesteps"])
        n = len(episodes["trial"]) if "trial" in episodes else 0
        hist = model._history
        hist.rows = [{c: episodes[c][i].item() for c in trial_columns(model.task)} for i in range(n)]
        hist.global_step = model.num_timesteps
        hist.events = unit_events(run.agent, n + 1, model.num_timesteps, LOADED)
        return model

