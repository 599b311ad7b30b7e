"""GSBFN on any Box/Box Gymnasium env (`gsbfn train --env ID`): the rule that sets M and the reward's
scale, the budget of env steps, truncation that is not termination, resume after kill -9,
extension, the evaluation episodes, the grid baseline, and the one-line refusals."""

import json
import os
import signal
import subprocess
import time

import gymnasium
import numpy as np
import pytest
import yaml
from gymnasium import spaces

from conftest import gsbfn_cmd, subprocess_env
from gsbfn.core import config as C
from gsbfn.core.errors import EnvError
from gsbfn.core.files import read_trials_csv
from gsbfn.run import spec as RS
from gsbfn.run.spec import GYM, make_run_spec
from gsbfn.run.train import CHECKPOINT, train
from gsbfn.run.trial import Task, run_trial
from gsbfn.tasks.external import (BoxTask, calibrate, idle_policy_returns, make_box_env, missing_dependency,
                                  random_policy_returns)

SAME = ("trials.csv", "network.npz", "motions.npz")


class Line(gymnasium.Env):
    """s <- s + u on a line, reward -|s|, start s0 = 1 + 0.1 xi; terminates at |s| > 3 (optional)."""

    def __init__(self, terminate: bool = True, dims: int = 1, image: bool = False):
        self.terminate = terminate
        shape = (4, 4, 3) if image else (dims,)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape, dtype=np.float64)
        self.action_space = spaces.Box(-0.5, 1.5, (1,), dtype=np.float64)  # centre 0.5, half-width 1
        self.dims = dims

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = np.full(self.dims, 1.0) + 0.1 * self.np_random.standard_normal(self.dims)
        return self.s.copy(), {}

    def step(self, u):
        self.s = self.s + float(np.asarray(u)[0])
        out = bool(self.terminate and abs(self.s[0]) > 3.0)
        return self.s.copy(), -abs(float(self.s[0])), out, False, {}


def _register(env_id, **kw):
    if env_id not in gymnasium.registry:
        gymnasium.register(env_id, entry_point=lambda **_: Line(**kw), max_episode_steps=7)


_register("test/Line-v0")
_register("test/LineForever-v0", terminate=False)
_register("test/Line5-v0", dims=5)
_register("test/LineImage-v0", image=True)


def _needs_mujoco(**_):
    raise gymnasium.error.DependencyNotInstalled('MuJoCo is not installed, run `pip install "gymnasium[mujoco]"`')


if "test/NeedsMujoco-v0" not in gymnasium.registry:
    gymnasium.register("test/NeedsMujoco-v0", entry_point=_needs_mujoco, max_episode_steps=5)
    gymnasium.register("test/NoLimit-v0", entry_point=lambda **_: Line())


def cfg_with(**learner) -> dict:
    return C.resolve({"ladder": {"learner": {"checkpoint_every": 3, **learner}}})


def test_the_rule_sets_m_from_the_random_policy_s_spread_and_the_reward_s_scale():
    cfg = cfg_with(shape_scale=2.0, reward_rms=3.0, calibration={"episodes": 4, "seed": 7})
    spec = make_run_spec(cfg, GYM, "a", 1, env_id="Pendulum-v1")
    cal = spec.calibration
    # By hand: the same random rollouts.
    env = make_box_env("Pendulum-v1")
    rng = np.random.default_rng(7)
    states, rewards = [], []
    for k in range(4):
        s, _ = env.reset(seed=7 + k)
        states.append(s)
        while True:
            s, r, te, tr, _ = env.step(rng.uniform(-2.0, 2.0, 1))
            states.append(s)
            rewards.append(r)
            if te or tr:
                break
    x, r = np.array(states), np.array(rewards)
    assert cal.lengths == (200, 200, 200, 200) and len(x) == 804
    np.testing.assert_array_equal(cal.spread, x.std(axis=0))
    assert cal.reward_rms == np.sqrt(np.mean(r * r))
    np.testing.assert_array_equal(spec.network.shape, 2.0 / x.std(axis=0))  # M_i = C / spread_i
    assert spec.reward_gain == 3.0 / np.sqrt(np.mean(r * r))
    assert spec.u_max == (2.0,) and spec.env_steps == 100000  # Pendulum's rung
    assert spec.network.t_add == 100 and spec.agent.gamma == 0.9


def test_an_entry_the_random_policy_never_moves_gets_m_zero():
    cal = calibrate(make_box_env("InvertedDoublePendulum-v5"), 3, 0) if _has_mujoco() else None
    fake = type("Cal", (), {"spread": (0.5, 0.0, 2.0), "reward_rms": 0.0})
    assert RS.gym_shape({"shape_scale": 1.0}, fake) == (2.0, 0.0, 0.5)
    assert RS.gym_reward_gain({"reward_rms": 1.0}, fake) == 1.0
    if cal is not None:  # IDP-v5's last entry (a constraint force) is always 0
        assert cal.spread[-1] == 0.0 and RS.gym_shape({"shape_scale": 1.0}, cal)[-1] == 0.0


def _has_mujoco() -> bool:
    try:
        make_box_env("InvertedPendulum-v5").close()
        return True
    except EnvError:
        return False


def test_the_box_task_moves_the_symmetric_action_to_the_centre_of_the_env_s_box():
    env = make_box_env("test/Line-v0")
    assert env.u_max.tolist() == [1.0] and env.action_space.high.tolist() == [1.0]
    s, _ = env.reset(seed=3)
    s2, r, *_ = env.step(np.array([0.25]))
    assert s2[0] == pytest.approx(s[0] + 0.75) and r == -abs(s2[0]) and s2.dtype == np.float64


class Spy:
    """An agent that acts 0 and remembers what learn() was told."""

    k = 1

    def __init__(self):
        self.calls = []
        self.last_delta = 0.0

    def begin_trial(self, s0):
        pass

    def end_trial(self):
        pass

    def act(self, s, noise):
        return np.array([1.0])  # +1 around the centre 0.5: s grows by 1.5 per step

    def learn(self, s, r, s_next, terminated):
        self.calls.append((r, terminated))
        return ()


@pytest.mark.parametrize("env_id,steps,last_terminated", [("test/Line-v0", 2, True), ("test/LineForever-v0", 7, False)])
def test_a_time_limit_is_not_a_terminal_state_for_the_critic(env_id, steps, last_terminated):
    env = make_box_env(env_id)
    env.reset(seed=0)
    spy = Spy()
    res = run_trial(Task(GYM, env, (1.0,), 1.0, reward_gain=2.0), spy, np.zeros((7, 1)), learn=True)
    assert res.steps == steps and res.terminated is last_terminated
    assert [t for _, t in spy.calls] == [False] * (steps - 1) + [last_terminated]
    # The learner's rewards carry the gain, the trial's return does not.
    assert [r for r, _ in spy.calls] == pytest.approx([2.0 * r for r in res.rewards]) and res.ret == sum(res.rewards)


def test_a_run_spends_exactly_its_budget_and_is_evaluated_on_fixed_episodes(tmp_path):
    cfg = cfg_with(evaluation={"episodes": 4, "seed": 50})
    run = train(make_run_spec(cfg, GYM, "ae", 2, env_id="test/LineForever-v0", env_steps=45), tmp_path, progress=None)
    cols = read_trials_csv(tmp_path / "trials.csv")
    assert cols["steps"].sum() == 45 and cols["steps"].tolist() == [7] * 6 + [3]  # the last episode cut
    assert cols["terminated"].tolist() == [0] * 7
    s = run["summary"]
    assert len(s["eval_returns"]) == 4 and s["eval_return"] == pytest.approx(np.mean(s["eval_returns"]))
    assert s["total_steps"] == 45 and s["trials"] == 7 and run["env_steps"] == 45 and run["env"] == "test/LineForever-v0"
    assert run["timeline"][-1][:2] == [7, 45]
    # The noise-free policy's episodes start where env.reset(seed=50 + k) puts them.
    starts = [make_box_env("test/LineForever-v0").reset(seed=50 + k)[0][0] for k in range(4)]
    path = np.load(tmp_path / "network.npz")["greedy_path"]
    assert path[0, 0] == starts[0]
    assert {"trials.csv", "network.npz", "motions.npz", "recording.rrd", "run.json"} <= {p.name for p in tmp_path.iterdir()}


def test_a_network_emptied_by_elimination_is_recorded(tmp_path):
    from gsbfn.run.recording import GymRecorder

    rec = GymRecorder("gym", "ae", 1, make_box_env("Pendulum-v1"), tmp_path / "r.rrd")
    rec.units("actor", np.zeros((0, 3)))  # every unit eliminated
    rec.units("critic", np.ones((2, 3)))
    rec.close()
    assert (tmp_path / "r.rrd").stat().st_size > 0


def test_the_recording_shows_the_units_coming_and_going(tmp_path):
    from collections import Counter

    from rerun.chunk import RrdReader

    cfg = cfg_with(agent={"gamma": 0.99}, shape_scale=2.0, recording={"path_every": 20})
    train(make_run_spec(cfg, GYM, "ae", 1, env_id="Pendulum-v1", env_steps=12000), tmp_path, progress=None)
    found = Counter()
    for chunk in RrdReader(str(tmp_path / "recording.rrd")).stream():
        found[chunk.entity_path] += chunk.to_record_batch().num_rows
    cols = read_trials_csv(tmp_path / "trials.csv")
    assert cols["elim_actor"].sum() > 0  # AE eliminated while the run was recorded
    for net in ("actor", "critic"):
        changed = int(((cols[f"alloc_{net}"] + cols[f"elim_{net}"]) > 0).sum())
        assert found[f"/state/{net}/units"] == changed > 0
    assert found["/counts/actor"] == len(cols["trial"]) == 60
    assert found["/state/path/trial"] == len(np.load(tmp_path / "motions.npz")["trials"]) and found["/state/path/greedy"] == 1


def test_extending_a_run_whose_last_episode_was_cut_equals_the_longer_run(tmp_path):
    cfg = cfg_with()
    short, longer = tmp_path / "short", tmp_path / "long"
    train(make_run_spec(cfg, GYM, "a", 4, env_id="test/Line-v0", env_steps=40), short, progress=None, record=False)
    run = train(make_run_spec(cfg, GYM, "a", 4, env_id="test/Line-v0", env_steps=90), short, progress=None, record=False)
    assert run["resumed_from_trial"] is not None
    train(make_run_spec(cfg, GYM, "a", 4, env_id="test/Line-v0", env_steps=90), longer, progress=None, record=False)
    assert all((short / f).read_bytes() == (longer / f).read_bytes() for f in SAME)


def test_kill_9_then_the_same_command_resumes_to_the_same_files(tmp_path):
    cfg_file = tmp_path / "cfg.yaml"
    cfg_file.write_text(yaml.safe_dump({"ladder": {"learner": {"checkpoint_every": 5, "backend": "numpy"}}}))
    base = gsbfn_cmd() + ["train", "--env", "Pendulum-v1", "--method", "ae", "--seed", "3", "--env-steps", "16000",
                          "--config", str(cfg_file), "--quiet", "--no-record"]
    ref, out = tmp_path / "ref", tmp_path / "killed"
    subprocess.run(base + ["--out", str(ref)], check=True, env=subprocess_env(), timeout=300)
    proc = subprocess.Popen(base + ["--out", str(out)], env=subprocess_env())
    deadline = time.time() + 120
    while not (out / CHECKPOINT).exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)
    killed = proc.poll() is None
    if killed:
        os.kill(proc.pid, signal.SIGKILL)
        killed = proc.wait() == -signal.SIGKILL
        assert not killed or not (out / "run.json").exists()
    again = subprocess.run(base + ["--out", str(out)], env=subprocess_env(), timeout=300, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert all((out / f).read_bytes() == (ref / f).read_bytes() for f in SAME)
    run = json.loads((out / "run.json").read_text())
    assert not killed or run["resumed_from_trial"] is not None


def test_the_grid_baseline_places_its_units_and_refuses_a_large_state(tmp_path):
    cfg = cfg_with(calibration={"episodes": 3, "seed": 0})
    spec = make_run_spec(cfg, GYM, "grid", 1, env_id="test/Line-v0", env_steps=30)
    run = train(spec, tmp_path, progress=None, record=False)
    cal, env = spec.calibration, make_box_env("test/Line-v0")
    box = (env.observation_space.low, env.observation_space.high)
    grid = RS.gym_grid(cfg["ladder"]["learner"], cal, RS.gym_shape(cfg["ladder"]["learner"], cal), box)
    assert run["summary"]["n_actor"] == run["summary"]["n_critic"] == grid.count
    lo, hi = cal.mean[0] - 3 * cal.spread[0], cal.mean[0] + 3 * cal.spread[0]
    assert grid.axes[0][0] > lo and grid.axes[0][-1] < hi and len(grid.axes[0]) == int(np.ceil((hi - lo) / (2 * np.sqrt(2 * np.log(1 / 0.4)) * cal.spread[0])))
    with pytest.raises(C.ConfigError, match=r"ladder.grid_max_dim = 4 entries: test/Line5-v0's 5-entry state would need [\d,]+ units"):
        make_run_spec(cfg, GYM, "grid", 1, env_id="test/Line5-v0", env_steps=30)


@pytest.mark.parametrize("env_id,message", [
    ("Pendulm-v1", r"--env Pendulm-v1: not a registered Gymnasium environment \(did you mean Pendulum-v1"),
    ("CartPole-v1", r"the action space is Discrete\(2\); GSBFN needs a Box"),
    ("Blackjack-v1", r"the observation space is Tuple\(.*GSBFN needs a Box"),
    ("test/LineImage-v0", r"the observation space is an image Box of shape \(4, 4, 3\)"),
    ("test/NeedsMujoco-v0", r"a dependency is missing \(MuJoCo is not installed.*install the optional 'mujoco' extra"),
    ("test/NoLimit-v0", r"has no time limit"),
])
def test_a_bad_env_is_refused_with_one_line(env_id, message):
    with pytest.raises(EnvError, match=message):
        make_box_env(env_id)


@pytest.mark.parametrize("args,message", [
    (["--env", "CartPole-v1"], "--env CartPole-v1: the action space is Discrete(2)"),
    (["--env", "Pendulm-v1"], "not a registered Gymnasium environment"),
    (["--env", "Pendulum-v1", "--trials", "3"], "--trials: a run on --env is measured in env steps"),
    (["--task", "maze", "--env-steps", "3"], "--env-steps: only for --env"),
])
def test_the_cli_refuses_bad_input_in_one_line_and_makes_no_directory(tmp_path, args, message):
    out = tmp_path / "run"
    res = subprocess.run(gsbfn_cmd() + ["train", *args, "--method", "a", "--seed", "1", "--out", str(out)],
                         capture_output=True, text=True, env=subprocess_env(), timeout=60)
    assert res.returncode == 2 and message in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert not out.exists()


def test_a_missing_module_names_the_extra_that_installs_it():
    assert "optional 'mujoco' extra" in missing_dependency("the module 'imageio' is not installed")
    assert "extra" not in missing_dependency("Box2D is not installed")


def test_the_random_policy_s_returns_are_those_of_its_episodes():
    env = make_box_env("test/LineForever-v0")
    a = random_policy_returns(env, 3, 10, action_seed=5)
    assert a == random_policy_returns(env, 3, 10, action_seed=5) and len(set(a)) == 3
    cal = calibrate(env, 3, 10)
    assert list(cal.returns) == random_policy_returns(env, 3, 10, action_seed=10)
    assert isinstance(env, BoxTask)


def test_the_do_nothing_policy_sends_the_centre_of_the_action_box():
    """Line's box is (-0.5, 1.5): doing nothing sends its centre 0.5 at every step, so s_t = s0 + 0.5 t
    and the return over the 7 steps is -(7 s0 + 14), on the episodes reset with seeds 10, 11, 12."""
    env = make_box_env("test/LineForever-v0")
    starts = [float(make_box_env("test/LineForever-v0").reset(seed=10 + k)[0][0]) for k in range(3)]
    got = idle_policy_returns(env, 3, 10)
    assert got == pytest.approx([-(7 * s0 + 14) for s0 in starts], abs=1e-12)
    assert got == idle_policy_returns(env, 3, 10) and len(set(got)) == 3
