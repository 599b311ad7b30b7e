"""One positive-control run: a learner of spec.LEARNERS (Stable-Baselines3's PPO or SAC, or
sb3-contrib's ARS) on the humanoid stand-up environment of the GSBFN runs (the same class, built
from the same validated section, sensors off as in training), with checkpoints, an evaluation of
the trained deterministic policy, and its output files. The
same machinery trains PPO on a ladder rung (a Gymnasium env as `gymnasium.make` gives it, the
RL Zoo's hyper-parameters, evaluated on the GSBFN runs' evaluation episodes): a spec with an
`env_id` (spec.ladder_spec) is such a run. Every run reads a typed spec (spec.ControlSpec) and
keeps its folder as the GSBFN runs do (run/folder.py).

Needs the optional `control` extra (torch, Stable-Baselines3, sb3-contrib): nothing else imports
this module at module level.
"""

from __future__ import annotations

import io
import pickle
import random
import sys
from importlib.metadata import version
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from ...core.files import atomic_write_bytes, atomic_write_json, npz_bytes, read_pickle, rows_csv_bytes
from ...core.provenance import cpu_label
from ...run.folder import CHECKPOINT, RunFolder, Sittings, provenance
from ...run.spec import humanoid_params
from ...run.trial import task_env
from .episodes import EpisodeLog, HumanoidEpisodeLog, Tally
from .spec import ControlSpec
from .summary import EPISODE_COLUMNS, GYM_EPISODE_COLUMNS, gym_training_summary, training_summary

OUTPUTS = ("episodes.csv", "evaluation.json", "evaluation.npz", "model.zip", "vecnormalize.pkl", "run.json")
"""A run's files (vecnormalize.pkl only where the learner normalizes: PPO and ARS as configured)."""
OBS_CLIP = 10.0  # VecNormalize's defaults: normalized observations and rewards clipped to +-10
REWARD_CLIP = 10.0


class RestoreError(RuntimeError):
    """A checkpoint's environment state could not be rebuilt exactly."""


def normalized(venv, obs):
    """An observation as the policy sees it (VecNormalize's running statistics, if any)."""
    return venv.normalize_obs(obs) if isinstance(venv, VecNormalize) else obs


def make_env(spec: ControlSpec, tally: Tally) -> tuple[gym.Env, EpisodeLog]:
    """The humanoid: the GSBFN runs' environment (run/trial.py's task_env) with its action rescaled
    to [-1, 1]. A rung: the Gymnasium env as it is (as the RL Zoo trains it)."""
    if spec.is_ladder:
        from ...tasks.external import make_box_env

        log = EpisodeLog(make_box_env(spec.env_id).env, tally, random_start=True)
        return log, log
    env = task_env("humanoid", humanoid_params(spec.as_dict()["humanoid"]))
    log = HumanoidEpisodeLog(env, spec.humanoid["env"]["rise_height"], tally)
    return gym.wrappers.RescaleAction(log, -1.0, 1.0), log


def build(spec: ControlSpec):
    """A fresh learner of spec.algorithm seeded with the run's seed, on its (vectorized,
    normalized as configured) env; the run's Tally and each env's EpisodeLog."""
    return {"ppo": _build_ppo, "sac": _build_sac, "ars": _build_ars}[spec.algorithm](spec)


def _normalized_venv(envs: list, spec: ControlSpec, norm_obs: bool, norm_reward: bool):
    venv = DummyVecEnv([lambda e=e: e for e, _ in envs])
    if not (norm_obs or norm_reward):
        return venv
    return VecNormalize(venv, norm_obs=norm_obs, norm_reward=norm_reward, clip_obs=OBS_CLIP, clip_reward=REWARD_CLIP,
                        gamma=spec.gamma)


def _build_sac(spec: ControlSpec):
    """SAC on one env (one gradient step per env step as configured), raw rewards as the RL Zoo's
    MuJoCo SAC; the policy samples in [-1, 1]."""
    p = spec.params
    tally = Tally()
    envs = [make_env(spec, tally)]
    venv = _normalized_venv(envs, spec, False, False)
    model = SAC("MlpPolicy", venv, learning_rate=p["learning_rate"], buffer_size=p["buffer_size"],
                learning_starts=p["learning_starts"], batch_size=p["batch_size"], tau=p["tau"], gamma=spec.gamma,
                train_freq=p["train_freq"], gradient_steps=p["gradient_steps"], ent_coef=p["ent_coef"],
                target_update_interval=p["target_update_interval"],
                policy_kwargs={"net_arch": list(p["net_arch"]), "log_std_init": p["log_std_init"]},
                seed=spec.seed, device="cpu", verbose=0)
    return model, venv, tally, [log for _, log in envs]


def _build_ars(spec: ControlSpec):
    """ARS (sb3-contrib) with its linear policy on one env, observations normalized as configured;
    each candidate's episode return is the env's own, undiscounted."""
    p = spec.params
    tally = Tally()
    envs = [make_env(spec, tally)]
    venv = _normalized_venv(envs, spec, p["normalize_observation"], False)
    model = _ars_class()("LinearPolicy", venv, n_delta=p["n_delta"], n_top=p["n_top"], learning_rate=p["learning_rate"],
                         delta_std=p["delta_std"], zero_policy=p["zero_policy"],
                         alive_bonus_offset=p["alive_bonus_offset"], n_eval_episodes=p["n_eval_episodes"],
                         seed=spec.seed, device="cpu", verbose=0)
    return model, venv, tally, [log for _, log in envs]


def _ars_class():
    """sb3-contrib's ARS with a hook before each iteration (its deltas are drawn at the iteration's
    start, before any callback of the iteration runs): the checkpoint is taken there."""
    from sb3_contrib import ARS

    class CheckpointedARS(ARS):
        before_update = None

        def _do_one_update(self, callback, async_eval) -> None:
            if self.before_update is not None:
                self.before_update()
            super()._do_one_update(callback, async_eval)

    return CheckpointedARS


def _build_ppo(spec: ControlSpec):
    """The vectorized (ppo.n_envs copies, stepped one after the other), normalized env and a
    fresh PPO."""
    p = spec.params
    tally = Tally()
    envs = [make_env(spec, tally) for _ in range(p["n_envs"])]
    # (a rung's `normalize` is the RL Zoo's: observations and rewards; without it, no VecNormalize)
    norm_obs = p.get("normalize_observation", p.get("normalize", False))
    norm_reward = p.get("normalize_reward", p.get("normalize", False))
    venv = DummyVecEnv([lambda e=e: e for e, _ in envs])
    if norm_obs or norm_reward or not spec.is_ladder:
        venv = VecNormalize(venv, norm_obs=norm_obs, norm_reward=norm_reward, clip_obs=OBS_CLIP,
                            clip_reward=REWARD_CLIP, gamma=spec.gamma)
    arch = list(p["net_arch"])
    policy_kwargs = {"net_arch": {"pi": arch, "vf": arch}, "log_std_init": p["log_std_init"]}
    if "ortho_init" in p:
        policy_kwargs["ortho_init"] = p["ortho_init"]
    sde = {"use_sde": True, "sde_sample_freq": p.get("sde_sample_freq", -1)} if p.get("use_sde") else {}
    model = PPO("MlpPolicy", venv, learning_rate=p["learning_rate"], n_steps=p["n_steps"],
                batch_size=p["batch_size"], n_epochs=p["n_epochs"], gamma=spec.gamma, gae_lambda=p["gae_lambda"],
                clip_range=p["clip_range"], ent_coef=p["ent_coef"], vf_coef=p["vf_coef"],
                max_grad_norm=p["max_grad_norm"], policy_kwargs=policy_kwargs, **sde,
                seed=spec.seed, device="cpu", verbose=0)
    return model, venv, tally, [log for _, log in envs]


def deterministic_torch() -> None:
    """One thread (2-core machine, jobs side by side) and deterministic kernels."""
    torch.set_num_threads(1)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:  # only allowed before the first parallel work of the process
        pass
    torch.use_deterministic_algorithms(True)


# ---------------------------------------------------------------------- checkpoints
def _state(model, venv: VecNormalize, tally: Tally, logs: list[EpisodeLog], key: str, wall_s: float,
           rollout_start: bool = True) -> dict:
    """Everything the rest of the run depends on, taken between two rollouts (PPO, SAC) or two
    iterations (ARS)."""
    return {
        "key": key,
        "num_timesteps": model.num_timesteps,
        "n_updates": model._n_updates,
        "episode_num": getattr(model, "_episode_num", 0),
        "progress_remaining": model._current_progress_remaining,
        "policy": model.policy.state_dict(),
        "learner": _learner_state(model),
        "last_obs": None if model._last_obs is None else np.array(model._last_obs),
        "last_episode_starts": None if model._last_episode_starts is None else np.array(model._last_episode_starts),
        "vecnormalize": None if not isinstance(venv, VecNormalize) else {
            "obs_rms": venv.obs_rms, "ret_rms": venv.ret_rms, "returns": np.array(venv.returns),
            "old_obs": np.array(venv.old_obs), "old_reward": np.array(venv.old_reward)},
        "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()},
        "rows": list(tally.rows),
        "env_steps": tally.env_steps,
        "episodes_under_way": [log.state() for log in logs],
        # gSDE's matrices of the rollout starting now (None at the end of a run: the next rollout draws its own)
        "sde": _sde_state(model) if rollout_start and isinstance(model, PPO) else None,
        "wall_s": wall_s,
    }


def _learner_state(model) -> dict:
    """What a learner keeps beyond its policy's parameters: optimizers, SAC's entropy coefficient
    and the filled part of its replay buffer, ARS's weights."""
    if isinstance(model, PPO):
        return {"optimizer": model.policy.optimizer.state_dict()}
    if isinstance(model, SAC):
        rb, n = model.replay_buffer, model.replay_buffer.size()
        return {"actor_optimizer": model.actor.optimizer.state_dict(),
                "critic_optimizer": model.critic.optimizer.state_dict(),
                "log_ent_coef": None if model.ent_coef_optimizer is None else model.log_ent_coef.detach().clone(),
                "ent_coef_optimizer": None if model.ent_coef_optimizer is None else model.ent_coef_optimizer.state_dict(),
                "last_original_obs": None if model._last_original_obs is None else np.array(model._last_original_obs),
                # (the warm-up's uniform actions come from the action space's own generator)
                "action_space_rng": model.action_space.np_random.bit_generator.state,
                "buffer": {"pos": rb.pos, "full": rb.full, **{name: np.array(getattr(rb, name)[:n]) for name in
                                                              ("observations", "next_observations", "actions",
                                                               "rewards", "dones", "timeouts")}}}
    return {"weights": model.weights.clone(), "old_count": model.old_count}


def _restore_learner(model, state: dict) -> None:
    ls = state.get("learner") or {"optimizer": state["optimizer"]}  # (PPO's checkpoints before SAC and ARS)
    if isinstance(model, PPO):
        model.policy.optimizer.load_state_dict(ls["optimizer"])
    elif isinstance(model, SAC):
        model.actor.optimizer.load_state_dict(ls["actor_optimizer"])
        model.critic.optimizer.load_state_dict(ls["critic_optimizer"])
        if ls["log_ent_coef"] is not None:
            with torch.no_grad():
                model.log_ent_coef.copy_(ls["log_ent_coef"])
            model.ent_coef_optimizer.load_state_dict(ls["ent_coef_optimizer"])
        model._last_original_obs = ls["last_original_obs"]
        model.action_space.np_random.bit_generator.state = ls["action_space_rng"]
        rb, b = model.replay_buffer, ls["buffer"]
        for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
            getattr(rb, name)[:len(b[name])] = b[name]
        rb.pos, rb.full = b["pos"], b["full"]
    else:
        model.weights = ls["weights"].clone()
        model.policy.load_from_vector(model.weights.cpu())
        model.old_count = ls["old_count"]


def _sde_state(model) -> dict | None:
    """gSDE's noise matrices, drawn at the start of the rollout the checkpoint is taken at."""
    if not model.use_sde:
        return None
    ad = model.policy.action_dist
    return {"mat": ad.exploration_mat.clone(), "mats": ad.exploration_matrices.clone(), "dist": ad.weights_dist}


def resume_rollout(model, state: dict) -> None:
    """At the first rollout of a sitting resumed from a checkpoint taken at a rollout's start, with
    gSDE: SB3 has just drawn new noise matrices (with the generator as the checkpoint left it, so
    not the checkpoint's); put back the checkpoint's matrices and the generator's state after they
    were drawn, as an uninterrupted run has them here. (A run's end state holds none: the rollout
    after it draws its own, as it does here.)"""
    sde = state.get("sde")
    if sde is None:
        return
    ad = model.policy.action_dist
    ad.exploration_mat, ad.exploration_matrices, ad.weights_dist = sde["mat"], sde["mats"], sde["dist"]
    torch.set_rng_state(state["rng"]["torch"])


def resumes(spec: ControlSpec):
    """Whether a checkpoint's state resumes this run: made for the same learning specification and
    not beyond the budget, or the end state of a run of this very budget (PPO and ARS overshoot it
    by the rest of a rollout or an iteration: a kill after the end state was saved only evaluates
    again)."""
    key, budget = spec.key, spec.env_steps

    def check(state: dict) -> bool:
        if state.get("key") != key:
            return False
        return state.get("num_timesteps", budget + 1) <= budget or state.get("end_of_budget") == budget
    return check


def restore(model, venv: VecNormalize, tally: Tally, logs: list[EpisodeLog], state: dict) -> float:
    """Put a freshly built run into the checkpoint's state (the RNGs last). Returns how far the
    replayed envs' observations are from the checkpoint's (the largest absolute difference).

    With one env the replay is exact, and the resumed run's files equal an uninterrupted run's.
    With several, DART worlds stepped in turn in one process do not evolve independently in the
    last bits (an env stepped beside another drifts ~1e-13 from the same env stepped alone), so
    an env replayed alone reaches a state a little off the checkpoint's, contacts may amplify it,
    and the resumed run is a valid run but not byte-identical to an uninterrupted one (which is
    deterministic: its interleaving is always the same)."""
    model.policy.load_state_dict(state["policy"])
    _restore_learner(model, state)
    model.num_timesteps = state["num_timesteps"]
    model._n_updates = state["n_updates"]
    model._episode_num = state["episode_num"]
    model._current_progress_remaining = state["progress_remaining"]
    model._last_obs = None if state["last_obs"] is None else np.array(state["last_obs"])
    model._last_episode_starts = (None if state["last_episode_starts"] is None
                                  else np.array(state["last_episode_starts"]))
    vn = state["vecnormalize"]
    if vn is not None:
        venv.obs_rms, venv.ret_rms = vn["obs_rms"], vn["ret_rms"]
        venv.returns, venv.old_obs, venv.old_reward = vn["returns"], vn["old_obs"], vn["old_reward"]
    raw_obs = venv.old_obs if vn is not None else model._last_obs  # the envs' own observations
    replayed = np.array([log.restore(under_way) for log, under_way in zip(logs, state["episodes_under_way"],
                                                                           strict=True)])
    deviation = float(np.max(np.abs(replayed - raw_obs)))
    if deviation and len(logs) == 1:  # one env alone in the process replays bit-identically
        raise RestoreError(f"replaying the episode under way did not rebuild the env's state (observation off "
                           f"by {deviation:.3g}): delete {CHECKPOINT} to start the run over")
    if deviation:  # the policy's next input is where the envs are now
        if vn is not None:
            venv.old_obs = replayed
        model._last_obs = normalized(venv, replayed)
    tally.rows, tally.env_steps = list(state["rows"]), state["env_steps"]
    torch.set_rng_state(state["rng"]["torch"])
    np.random.set_state(state["rng"]["numpy"])
    random.setstate(state["rng"]["python"])
    return deviation


class _Checkpoints(BaseCallback):
    """Saves the state at the start of the first rollout past each multiple of `every` env steps
    (the previous rollout trained on, the buffer empty), and prints a progress line. ARS: at the
    start of the first iteration past it instead (`tick` from the learner's hook; its rollouts
    start after the iteration has drawn its directions)."""

    def __init__(self, every: int, save, progress, first=None, on_rollouts: bool = True):
        super().__init__()
        self.every, self.save, self.progress, self.first = every, save, progress, first
        self.on_rollouts = on_rollouts
        self.next_at = None

    def _on_rollout_start(self) -> None:
        if self.on_rollouts:
            self.tick()

    def tick(self) -> None:
        n = self.model.num_timesteps
        if self.next_at is None:  # the first rollout of this sitting: nothing new to save
            self.next_at = (n // self.every + 1) * self.every
            if self.first is not None:
                self.first()
            return
        if n >= self.next_at:
            self.next_at = (n // self.every + 1) * self.every
            self.progress()
            self.save()

    def _on_step(self) -> bool:
        return True


# ---------------------------------------------------------------------- evaluation
def evaluate(model, venv: VecNormalize, spec: ControlSpec) -> tuple[dict, dict]:
    """The trained policy without exploration (its mean action) on a fresh env. The humanoid: one
    episode from the fixed start, what it reaches and its trajectory (breast height, reward,
    action). A rung: the GSBFN runs' evaluation episodes (the k-th reset with seed + k), their
    returns and lengths."""
    if spec.is_ladder:
        return _evaluate_episodes(model, venv, spec), {}
    tally = Tally()
    env, log = make_env(spec, tally)
    obs, _ = env.reset()
    ys, rewards, actions, pitches = [], [], [], []
    terminated = truncated = False
    info: dict = {}
    while not (terminated or truncated):
        a, _ = model.predict(normalized(venv, obs), deterministic=True)
        obs, r, terminated, truncated, info = env.step(a)
        ys.append(info["y"])
        rewards.append(r)
        actions.append(log.actions[-1])
        pitches.append(info["pitch"])
    row = tally.rows[-1]
    result = {k: row[k] for k in ("steps", "return", "success", "fell", "max_height", "final_height", "final_pitch",
                                  "stage")}
    result["success"], result["fell"] = bool(result["success"]), bool(result["fell"])
    traj = {"y": np.array(ys), "reward": np.array(rewards), "action": np.array(actions), "pitch": np.array(pitches)}
    return result, traj


def _evaluate_episodes(model, venv: VecNormalize, spec: ControlSpec) -> dict:
    ev = spec.evaluation
    tally = Tally()
    env, _ = make_env(spec, tally)
    for k in range(ev["episodes"]):
        obs, _ = env.reset(seed=ev["seed"] + k)
        terminated = truncated = False
        while not (terminated or truncated):
            a, _ = model.predict(normalized(venv, obs), deterministic=True)
            obs, _, terminated, truncated, _ = env.step(a)
    returns = [r["return"] for r in tally.rows]
    return {"returns": returns, "steps": [r["steps"] for r in tally.rows], "mean_return": float(np.mean(returns))}


# ---------------------------------------------------------------------- the run
def _provenance(spec: ControlSpec) -> dict:
    """run.json's versions (torch and the RL libraries too), code revision and machine."""
    extra = {"torch": torch.__version__, "stable-baselines3": version("stable-baselines3")}
    if spec.algorithm == "ars":
        extra["sb3-contrib"] = version("sb3-contrib")
    return provenance(extra, cpu_label)


def train_control(spec: ControlSpec, out: Path, progress=sys.stderr) -> dict:
    """Train one (reading, seed) run of `spec` (spec.run_spec) and write into `out`:
    episodes.csv, evaluation.json and .npz, model.zip and vecnormalize.pkl (the trained policy and
    its observation statistics), and run.json last, each atomically, all at the end. Every
    `checkpoint_every` env steps the whole state goes to out/checkpoint.pkl; the same call after a
    kill resumes there and writes the same files as an uninterrupted run."""
    clock = Sittings()
    folder = RunFolder(out, OUTPUTS)
    out = folder.path
    deterministic_torch()
    budget, key = spec.env_steps, spec.key
    tag = f"[{spec.label}/seed{spec.seed}]"
    ladder = spec.is_ladder

    model, venv, tally, logs = build(spec)
    state = folder.checkpoint(resumes(spec))
    deviation = None
    if state is not None:
        deviation = restore(model, venv, tally, logs, state)
        clock.earlier_s = state["wall_s"]
        if progress is not None:
            print(f"{tag} resuming after env step {state['num_timesteps']} from {CHECKPOINT} (replayed envs off the "
                  f"checkpoint's state by {deviation:.3g})", file=progress, flush=True)
    elapsed = clock.elapsed

    timeline = [] if state is None else list(state.get("timeline", []))  # (episodes, env steps, seconds)

    def save(rollout_start: bool = True, end_of_budget: int | None = None):
        folder.save_checkpoint({**_state(model, venv, tally, logs, key, elapsed(), rollout_start),
                                "timeline": list(timeline), "end_of_budget": end_of_budget})

    def report():
        timeline.append([len(tally.rows), model.num_timesteps, round(elapsed(), 3)])
        if progress is None:
            return
        rows = tally.rows[-50:]
        n, spent = model.num_timesteps, elapsed()
        if not rows:
            recent = "no episode finished yet"
        elif ladder:
            recent = f"last {len(rows)} episodes: return {np.mean([r['return'] for r in rows]):.4g}"
        else:
            recent = (f"last {len(rows)} episodes: stood {sum(r['success'] for r in rows)}, steps "
                      f"{np.mean([r['steps'] for r in rows]):.0f}, max height {max(r['max_height'] for r in rows):.3f} m")
        print(f"{tag} env steps {n}/{budget}: {len(tally.rows)} episodes; {recent}; {1e6 * spent / max(1, n):.0f} "
              f"us/step", file=progress, flush=True)

    if model.num_timesteps < budget:
        first = None if state is None else (lambda: resume_rollout(model, state))
        per_iteration = spec.algorithm == "ars"
        checkpoints = _Checkpoints(spec.checkpoint_every, save, report, first, on_rollouts=not per_iteration)
        if per_iteration:
            model.before_update = checkpoints.tick
        model.learn(total_timesteps=budget - model.num_timesteps, callback=checkpoints, log_interval=None,
                    reset_num_timesteps=state is None)
        if per_iteration:
            model.before_update = None  # (the hook holds the env, which model.save must not pickle)
        save(rollout_start=False, end_of_budget=budget)  # the end state, from which a larger budget extends the run
    report()
    steps = model.num_timesteps
    learn_s = elapsed()

    evaluation, traj = evaluate(model, venv, spec)
    if progress is not None and ladder:
        print(f"{tag} evaluation: mean return {evaluation['mean_return']:.6g} over {len(evaluation['returns'])} episodes",
              file=progress, flush=True)
    elif progress is not None:
        print(f"{tag} evaluation: stands {evaluation['success']}, steps {evaluation['steps']}, max height "
              f"{evaluation['max_height']:.3f} m, stage {evaluation['stage']}", file=progress, flush=True)

    model_buf = io.BytesIO()
    model.save(model_buf)
    columns = GYM_EPISODE_COLUMNS if ladder else EPISODE_COLUMNS
    atomic_write_bytes(out / "episodes.csv", rows_csv_bytes(tally.rows, columns))
    atomic_write_json(out / "evaluation.json", evaluation)
    if not ladder:
        atomic_write_bytes(out / "evaluation.npz", npz_bytes(traj))
    atomic_write_bytes(out / "model.zip", model_buf.getvalue())
    if isinstance(venv, VecNormalize):
        atomic_write_bytes(out / "vecnormalize.pkl", pickle.dumps(venv, protocol=pickle.HIGHEST_PROTOCOL))
    run = {
        "algorithm": spec.algorithm, "seed": spec.seed,
        **({"env": spec.env_id} if ladder else {"reading": spec.reading}),
        "spec": spec.as_dict(),
        "env_steps": steps,
        "episodes": len(tally.rows),
        "evaluation": evaluation,
        "training": gym_training_summary(tally.rows) if ladder else training_summary(tally.rows),
        "timeline": timeline,
        **_provenance(spec),
        "torch_threads": torch.get_num_threads(),
        "resumed_from_env_step": None if state is None else state["num_timesteps"],
        # How far the replayed envs were from the checkpoint's state (0: the resumed run is exact).
        "resume_state_deviation": deviation,
        # Every sitting together (the checkpoint carries the time spent); learning only, then all.
        **clock.timing(steps, learn_s),
    }
    atomic_write_json(out / "run.json", run)
    return run


def snapshot(spec: ControlSpec, run_dir: Path, out: Path, progress=sys.stderr) -> dict:
    """A run under way as it stands at its last checkpoint, written into another directory `out`
    with the files of a finished run (run.json marked `interim`, so that it never passes for the
    finished run): the episodes so far and an evaluation of the policy at the checkpoint. The run
    itself is not touched."""
    clock = Sittings()
    deterministic_torch()
    state = read_pickle(Path(run_dir) / CHECKPOINT)
    if not isinstance(state, dict) or not resumes(spec)(state):
        raise FileNotFoundError(f"{run_dir}: no {CHECKPOINT} of this run's specification")
    model, venv, tally, logs = build(spec)
    deviation = restore(model, venv, tally, logs, state)
    evaluation, traj = evaluate(model, venv, spec)
    out = RunFolder(out, OUTPUTS).path
    atomic_write_bytes(out / "episodes.csv", rows_csv_bytes(tally.rows, EPISODE_COLUMNS))
    atomic_write_json(out / "evaluation.json", evaluation)
    atomic_write_bytes(out / "evaluation.npz", npz_bytes(traj))
    steps, learn_s = state["num_timesteps"], state["wall_s"]
    run = {
        "interim": True, "snapshot_of": str(run_dir),
        "algorithm": spec.algorithm, "reading": spec.reading, "seed": spec.seed, "spec": spec.as_dict(),
        "env_steps": steps, "episodes": len(tally.rows), "evaluation": evaluation,
        "training": training_summary(tally.rows), **_provenance(spec),
        "torch_threads": torch.get_num_threads(), "resumed_from_env_step": None,
        "resume_state_deviation": deviation, "learn_time_s": round(learn_s, 3), "wall_time_s": round(learn_s, 3),
        "us_per_step": round(1e6 * learn_s / max(1, steps), 3),
        "wall_time_this_sitting_s": round(clock.this_sitting(), 3),
    }
    atomic_write_json(out / "run.json", run)
    if progress is not None:
        print(f"[{spec.label}/seed{spec.seed}] snapshot at env step {steps}: stands "
              f"{evaluation['success']}, max height {evaluation['max_height']:.3f} m", file=progress, flush=True)
    return run
