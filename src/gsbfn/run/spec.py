"""The run spec: a validated configuration turned, once, into the typed parameters one
(task, method, seed) run uses. Every key of a task's section becomes a value here and nowhere
else: the network's (Eqs. 9-13), the agent's (Eqs. 1-6, with gamma and lambda per control step),
the task's env, the exploration noise, the trial counts, the recording and the success criterion.
A run on any Gymnasium env (`gsbfn train --env ID`) gets its spec from ladder.learner and the
env's calibration (gym_run_spec: the one rule for a task the paper never saw). make_run_spec is
the one door from a configuration to a spec: the CLI (and so the Snakemake rules) and the Python
API build every run's spec through it, and nothing past the spec reads the configuration.
The Gymnasium entry points (gsbfn/ContinuousMaze-v0, gsbfn/HumanoidStandUp-v0) are here too: they
build an env from a partial configuration the same way."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Union

import numpy as np

from ..core import config as C
from ..core.errors import ConfigError
from ..learner.agent import AgentParams
from ..learner.grid import CoveringGrid, covering_grid
from ..learner.network import NetworkParams
from ..tasks.external import Calibration, GymParams, calibrate, make_box_env
from ..tasks.maze import ContinuousMaze, MazeParams

if TYPE_CHECKING:  # the humanoid's env imports DART, which a maze run does without
    from ..tasks.humanoid.env import HumanoidParams, HumanoidStandUpEnv

NOISE_MODELS = ("gaussian", "lowpass")
SUCCESS_KEYS = {"greedy_rollout": "success_greedy_rollout", "final_trial": "success_final_trial",
                "last_tenth": "success_last_tenth"}
"""The success criteria (task.success.criterion) and the run summary's entry each one reads."""


@dataclass(frozen=True)
class NoiseSpec:
    """n_j(t) of Eq. (1): white N(0, sigma^2) per step, or first-order low-pass filtered with the
    same stationary sigma (n(t) = rho n(t-1) + sqrt(1 - rho^2) sigma xi(t))."""

    model: str
    sigma: float
    rho: float

    def __post_init__(self):
        if self.model not in NOISE_MODELS:
            raise ConfigError(f"agent.noise.model: {self.model!r}; allowed: {', '.join(NOISE_MODELS)}")


@dataclass(frozen=True)
class RunSpec:
    """Everything one training run reads from the configuration, typed."""

    task: str  # maze | humanoid | gym (a Gymnasium env: env is its GymParams)
    method: str
    seed: int
    trials: int | None  # None: the run ends after env_steps steps
    checkpoint_every: int
    progress_every: int
    backend: str  # numpy | numba | numba-full (the learner's, and the maze trial's, implementation)
    env: Union[MazeParams, "HumanoidParams", GymParams]
    u_max: tuple[float, ...]  # u_j^max of Eq. (1), one per action dimension
    dt: float  # the control step Delta t [s] (the maze: 1 step)
    network: NetworkParams  # the same for the actor and the critic
    agent: AgentParams
    noise: NoiseSpec
    path_every: int  # a trial's motion is kept every this many trials (and see run/train.py)
    frame_stride: int  # of a kept motion, every this many steps
    success_criterion: str  # a key of SUCCESS_KEYS
    rise_height: float | None  # the humanoid's Fig. 10 stage ii height [m]; None for the maze
    grid: CoveringGrid | None  # method 'grid': the units placed before training
    # The resolved configuration the spec was made from (canonical JSON): run.json's record of it.
    # The run reads the typed fields, never this (other tasks' sections are in it too).
    configuration: str
    env_steps: int | None = None  # gym: the budget of env steps (the last episode is cut there)
    reward_gain: float = 1.0  # the learner sees r(t) x reward_gain (gym: the calibration's scale)
    eval_episodes: int = 1  # after training, noise-free episodes (gym: reset with eval_seed + k)
    eval_seed: int | None = None
    calibration: Calibration | None = None  # gym: the random-policy rollouts M and reward_gain come from

    def finished(self, trials_done: int, steps_done: int) -> bool:
        """The run's budget is spent: its trials, or its env steps."""
        if self.env_steps is not None:
            return steps_done >= self.env_steps
        return trials_done >= self.trials

    def step_limit(self, steps_done: int) -> int | None:
        """The most steps the next trial may take (None: the env's own limit)."""
        return None if self.env_steps is None else self.env_steps - steps_done


def make_run_spec(cfg: dict, task: str, method: str, seed: int, *, trials: int | None = None,
                  checkpoint_every: int | None = None, env_id: str | None = None, env_steps: int | None = None,
                  make_env=None, calibration: Calibration | None = None) -> RunSpec:
    """The spec of one run from a resolved configuration (core.config.resolve, after the door's
    overrides): a task's (run_spec), or for task "gym" the Gymnasium env env_id's, calibrated by
    random-policy rollouts (ladder.learner.calibration) on an env of its own (make_env(env_id);
    default make_box_env), so that the env a run learns on is not used up by them. calibration:
    one made before (a loaded model's), then the env is only read for its action and observation
    boxes. trials, checkpoint_every and env_steps override the configuration's."""
    if task != GYM:
        if env_id is not None or env_steps is not None:
            raise ConfigError(f"env_id and env_steps are for task {GYM!r}, not {task!r}")
        return run_spec(cfg, task, method, seed, trials, checkpoint_every)
    if trials is not None:
        raise ConfigError("trials: a run on a Gymnasium env is measured in env steps")
    cal_cfg = cfg["ladder"]["learner"]["calibration"]
    env = (make_env or make_box_env)(env_id)
    try:
        if calibration is None:
            calibration = calibrate(env, int(cal_cfg["episodes"]), int(cal_cfg["seed"]))
        u_max, obs_box = tuple(env.u_max), (env.observation_space.low, env.observation_space.high)
    finally:
        env.close()
    return gym_run_spec(cfg, env_id, method, seed, calibration, u_max, obs_box, env_steps, checkpoint_every)


def run_spec(cfg: dict, task: str, method: str, seed: int, trials: int | None = None,
             checkpoint_every: int | None = None) -> RunSpec:
    """The spec of one run from a resolved configuration (core.config.resolve); trials and
    checkpoint_every override the section's."""
    if task not in C.TASKS:
        raise ConfigError(f"task {task!r}; allowed: {', '.join(C.TASKS)}")
    tc = cfg[task]  # (a bad method: network_params says so)
    if task == "maze":
        env = maze_params(tc)
        u_max = (env.u_max, env.u_max)
    else:
        env = humanoid_params(tc)
        u_max = (env.u_max,) * 3
    dt = task_dt(tc)
    grid = None
    if method == "grid":
        if task not in C.GRID_TASKS:
            raise ConfigError(f"method 'grid' is defined for the {', '.join(C.GRID_TASKS)} only: the {task}'s "
                              f"grid would need {humanoid_grid(cfg).count:,} units (baseline.humanoid_box)")
        grid = maze_grid(tc)
    noise = tc["agent"]["noise"]
    rec = tc["recording"]
    return RunSpec(
        task=task, method=method, seed=int(seed),
        trials=int(trials if trials is not None else tc["trials"]),
        checkpoint_every=int(checkpoint_every if checkpoint_every is not None else tc["checkpoint_every"]),
        progress_every=int(tc["progress_every"]),
        backend=tc.get("backend", "numpy"),
        env=env, u_max=tuple(float(v) for v in u_max), dt=dt,
        network=network_params(tc, method, dt),
        agent=agent_params(tc, u_max),
        noise=NoiseSpec(noise["model"], float(noise["sigma"]), float(noise["correlation"])),
        path_every=int(rec["path_every"]), frame_stride=int(rec.get("frame_stride", 1)),
        success_criterion=tc["success"]["criterion"],
        rise_height=float(tc["env"]["rise_height"]) if task == "humanoid" else None,
        grid=grid, configuration=C.canonical(cfg),
    )


# ---------------------------------------------------------------------- a section's parts, typed
def task_dt(task_cfg: dict) -> float:
    """Delta t of a task's section: the control step [s] (humanoid) or 1 step (maze)."""
    return float(task_cfg["env"]["dt"])


def per_step(value: float, per: str, dt: float) -> float:
    """A decay factor given per control step or per second, as the factor of one control step
    of dt seconds: value, or value^dt."""
    if per == "control_step":
        return float(value)
    if per == "second":
        return float(value) ** dt
    raise ConfigError(f"time unit {per!r}; allowed: control_step, second")


def step_discount(task_cfg: dict) -> float:
    """gamma of Eq. (2) as the discount of one control step, under agent.gamma_per."""
    a = task_cfg["agent"]
    return per_step(a["gamma"], a["gamma_per"], task_dt(task_cfg))


def network_params(task_cfg: dict, method: str, dt: float) -> NetworkParams:
    """The network parameters of one task and method; times converted to control steps."""
    if method not in C.METHODS:
        raise ConfigError(f"method {method!r}; allowed: {', '.join(C.METHODS)}")
    n = task_cfg["network"]
    return NetworkParams(
        shape=tuple(float(v) for v in n["shape"]),
        delta_max=float(n["delta_max"]),
        # The grid baseline's units are placed before training (run/trial.py's make_agent) and must stay
        # as they are: with a_min = 0 the allocation test of Eq. (10), max_i a_i(s) < a_min, can
        # never hold, so neither the reference nor the compiled learner ever adds a unit, and
        # without elimination none is removed. (The grid's spacing uses the configured a_min.)
        a_min=0.0 if method == "grid" else float(n["a_min"]),
        eliminate=(method == "ae"),
        t_add=int(round(n["T_add"] / dt)),
        kappa=float(n["kappa"]),
        eps_max=float(n["eps_max"]),
        t_erase=int(round(n["T_erase"] / dt)),
        elimination_rule=n["elimination_rule"],
        allocation_test=n["allocation_test"],
        eta_start_open=(n["eta_initial"] == "open"),
        initial_capacity=int(n["initial_capacity"]),
        growth_block=int(n["growth_block"]),
        max_units=int(n["max_units"]),
    )


def agent_params(task_cfg: dict, u_max: tuple[float, ...]) -> AgentParams:
    a = task_cfg["agent"]
    dt = task_dt(task_cfg)
    actor_trace = bool(a.get("actor_trace", False))  # (no schema default: absent is off)
    return AgentParams(
        gamma=step_discount(task_cfg),  # Eq. (2), per control step
        beta=float(a["beta"]),
        alpha=float(a["alpha"]),
        lam=per_step(a["lambda"], a["lambda_per"], dt),  # Eq. (6), per control step
        u_max=tuple(float(v) for v in u_max),
        terminal_value_zero=(a["goal_value"] == "zero"),
        reset_activation_trace=bool(a["reset_activation_trace"]),
        actor_trace=actor_trace,
        # lambda_a of the actor trace, per control step; absent: the critic's lambda
        actor_lam=per_step(a.get("actor_lambda", a["lambda"]), a["lambda_per"], dt) if actor_trace else 0.0,
    )


def maze_params(task_cfg: dict) -> MazeParams:
    lay, env = task_cfg["layout"], task_cfg["env"]
    return MazeParams(
        arena=tuple(float(v) for v in lay["arena"]),
        start=tuple(float(v) for v in lay["start"]),
        goal=tuple(float(v) for v in lay["goal"]),
        goal_radius=float(lay["goal_radius"]),
        walls=tuple(tuple(float(v) for v in w) for w in lay["walls"]),
        u_max=float(env["u_max"]),
        dt=float(env["dt"]),
        max_steps=int(env["max_steps"]),
        wall_contact=env["wall_contact"],
        reward_sign=env["reward_sign"],
    )




def humanoid_params(task_cfg: dict) -> HumanoidParams:
    from ..tasks.humanoid.env import HumanoidParams  # DART: imported by the humanoid's runs only

    e = task_cfg["env"]
    return HumanoidParams(
        dt=float(e["dt"]),
        physics_dt=float(e["physics_dt"]),
        t_total=float(e["t_total"]),
        l_stand=float(e["l_stand"]),
        l_down=float(e["l_down"]),
        u_max=float(e["u_max"]),
        u_max_per=e["u_max_per"],
        reward_reading=e["reward_reading"],
        reward_gain=float(e["reward_gain"]),
        reward_scale=e["reward_scale"],
        failure_weight=float(e["failure_weight"]),
        torque_limits=tuple(float(v) for v in e["torque_limit"]),
        actuation=e["actuation"],
        collision_detector=e["collision_detector"],
        success_tol=float(e["success_tol"]),
    )


# ---------------------------------------------------------------------- a Gymnasium env (ladder.learner)
GYM = "gym"
"""The task name of a run on a Gymnasium env (`gsbfn train --env ID`)."""


def gym_shape(learner_cfg: dict, calibration: Calibration) -> tuple[float, ...]:
    """M of Eq. (9) for a task the paper never saw: diag(C / spread_i), 0 where the random policy
    never moved entry i (ladder.learner.shape_scale is C)."""
    c = float(learner_cfg["shape_scale"])
    return tuple(c / s if s > 0.0 else 0.0 for s in calibration.spread)


def gym_reward_gain(learner_cfg: dict, calibration: Calibration) -> float:
    """What the learner's rewards are multiplied by: the random policy's per-step rewards then
    have the root mean square ladder.learner.reward_rms (1 where they are all 0)."""
    rms = calibration.reward_rms
    return float(learner_cfg["reward_rms"]) / rms if rms > 0.0 else 1.0


def gym_run_spec(cfg: dict, env_id: str, method: str, seed: int, calibration: Calibration, u_max, obs_box,
                 env_steps: int | None = None, checkpoint_every: int | None = None) -> RunSpec:
    """The spec of a run on a Gymnasium env: ladder.learner's parameters (times in env steps, as
    the maze's), M and the reward's scale from the env's calibration, u_max half the action box
    (u_max), the budget from env_steps, else the env's rung, else ladder.learner.env_steps.
    obs_box: the observation space's (low, high), which bounds the grid baseline's box."""
    lc = cfg["ladder"]["learner"]
    shape = gym_shape(lc, calibration)
    net = network_params({**lc, "network": {**lc["network"], "shape": shape}}, method, 1.0)
    grid = None
    if method == "grid":
        grid = gym_grid(lc, calibration, shape, obs_box)
        limit = cfg["ladder"]["grid_max_dim"]
        if len(shape) > limit:
            raise ConfigError(f"method 'grid' is run on states of at most ladder.grid_max_dim = {limit} entries: "
                              f"{env_id}'s {len(shape)}-entry state would need {grid.count:,} units")
    rung = C.ladder_rung(cfg, env_id)
    C.check_rung_dim(rung, len(shape))
    budget = env_steps if env_steps is not None else (rung["budget"] if rung else lc["env_steps"])
    noise = lc["agent"]["noise"]
    ev = lc["evaluation"]
    return RunSpec(
        task=GYM, method=method, seed=int(seed), trials=None,
        checkpoint_every=int(checkpoint_every if checkpoint_every is not None else lc["checkpoint_every"]),
        progress_every=int(lc["progress_every"]), backend=lc["backend"],
        env=GymParams(env_id), u_max=tuple(float(v) for v in u_max), dt=1.0,
        network=net, agent=agent_params({**lc, "env": {"dt": 1.0}}, u_max),
        noise=NoiseSpec(noise["model"], float(noise["sigma"]), float(noise["correlation"])),
        path_every=int(lc["recording"]["path_every"]), frame_stride=1,
        success_criterion="greedy_rollout", rise_height=None, grid=grid, configuration=C.canonical(cfg),
        env_steps=int(budget), reward_gain=gym_reward_gain(lc, calibration),
        eval_episodes=int(ev["episodes"]), eval_seed=int(ev["seed"]), calibration=calibration,
    )


def gym_grid(learner_cfg: dict, calibration: Calibration, shape, obs_box) -> CoveringGrid:
    """The grid baseline's grid on a Gymnasium env: mean_i +- grid_width x spread_i within the
    observation box, covered at the network's a_min for M = shape; an entry with M_i = 0 (it did
    not vary) gets the single coordinate of its mean."""
    w = float(learner_cfg["grid_width"])
    mean, spread = np.asarray(calibration.mean), np.asarray(calibration.spread)
    low = np.maximum(mean - w * spread, np.asarray(obs_box[0], dtype=np.float64))
    high = np.minimum(mean + w * spread, np.asarray(obs_box[1], dtype=np.float64))
    m = np.asarray(shape)
    live = m > 0
    part = covering_grid(low[live], high[live], m[live], float(learner_cfg["network"]["a_min"]))
    axes = iter(part.axes)
    spacing = iter(part.spacing)
    full_axes = tuple(next(axes) if on else np.array([mean[i]]) for i, on in enumerate(live))
    full_spacing = tuple(next(spacing) if on else 0.0 for on in live)
    return CoveringGrid(full_axes, full_spacing)


# ---------------------------------------------------------------------- the grid baseline's grids
def maze_grid(task_cfg: dict) -> CoveringGrid:
    """The maze's fixed grid: the arena with the maze network's M and (configured) a_min."""
    x0, y0, x1, y1 = task_cfg["layout"]["arena"]
    n = task_cfg["network"]
    return covering_grid((x0, y0), (x1, y1), n["shape"], float(n["a_min"]))


def humanoid_grid(cfg: dict) -> CoveringGrid:
    """The grid the humanoid's 8-D state (Eq. 15) would need over baseline.humanoid_box, with the
    humanoid network's M and a_min (never trained: it is only counted)."""
    box = np.asarray(cfg["baseline"]["humanoid_box"], dtype=np.float64)
    n = cfg["humanoid"]["network"]
    return covering_grid(box[:, 0], box[:, 1], n["shape"], float(n["a_min"]))


# ---------------------------------------------------------------------- Gymnasium entry points
def maze_env(config: dict | None = None) -> ContinuousMaze:
    """The maze of the default configuration, `config` (a partial configuration of the shape of
    config.yaml) laid over it: what gymnasium.make("gsbfn/ContinuousMaze-v0") builds. A bad value
    raises ConfigError naming its key."""
    return ContinuousMaze(maze_params(C.resolve(config or {})["maze"]))


def humanoid_env(config: dict | None = None, render_mode: str | None = None) -> HumanoidStandUpEnv:
    """The stand-up env of the default configuration, `config` laid over it: what
    gymnasium.make("gsbfn/HumanoidStandUp-v0") builds. A bad value raises ConfigError naming its key."""
    from ..tasks.humanoid.env import HumanoidStandUpEnv  # DART: imported by the humanoid's runs only

    return HumanoidStandUpEnv(humanoid_params(C.resolve(config or {})["humanoid"]), render_mode=render_mode)
