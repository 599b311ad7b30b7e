"""The Python API (`from gsbfn import GSBFN`, run/model.py): learning, predict with buffers of its own,
SB3's evaluate_policy, save/load exact at an episode boundary, the same trials.csv as `gsbfn train`,
the keywords validated by the schema in one line, and what `import gsbfn` loads."""

import io
import json
import pickle
import subprocess
import sys
from collections import Counter

import gymnasium
import numpy as np
import pytest

from conftest import subprocess_env
from gsbfn import GSBFN, cli
from gsbfn.core import config as C
from gsbfn.core.errors import ConfigError, EnvError
from gsbfn.run import model as M

PENDULUM = dict(method="ae", seed=3, gamma=0.99)


def state_bytes(model) -> bytes:
    """Everything a model would save (networks, generators, episodes), as bytes."""
    buf = io.BytesIO()
    model.save(buf)
    return buf.getvalue()


def test_import_gsbfn_loads_neither_numba_nor_dart_until_the_model_is_used():
    heavy = ('numba', 'dartpy', 'torch', 'gsbfn.run.model')
    code = (f"import sys, gsbfn; before = [m for m in {heavy!r} if m in sys.modules]; "
            "m = gsbfn.GSBFN('Pendulum-v1').learn(200); print(before, 'numba' in sys.modules, 'dartpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=subprocess_env(), timeout=300)
    assert out.stdout.strip() == "[] True False", out.stderr


def test_learn_counts_whole_episodes_and_the_views_are_read_only():
    model = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    ep = model.episodes
    assert model.num_timesteps == 1000 and ep["steps"].tolist() == [200] * 5 and ep["trial"].tolist() == [1, 2, 3, 4, 5]
    c, w = model.centres("actor"), model.weights("critic")
    assert c.shape == (ep["n_actor"][-1], 3) and w.shape == (ep["n_critic"][-1], 1) and ep["n_actor"][-1] > 0
    with pytest.raises(ValueError):
        c[0, 0] = 1.0
    with pytest.raises(ValueError):
        ep["return"][0] = 0.0
    model.learn(150)  # the episode in progress is finished, not cut
    assert model.num_timesteps == 1200 and len(model.episodes["trial"]) == 6


def test_predict_has_buffers_of_its_own_and_returns_a_copy():
    learned, probed = (GSBFN("Pendulum-v1", **PENDULUM).learn(600) for _ in range(2))
    obs = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, -2.0]], dtype=np.float32)
    first, state = probed.predict(obs[0])
    kept = first.copy()
    batch, _ = probed.predict(obs)
    assert state is None and first.shape == (1,) and batch.shape == (2, 1)
    assert np.array_equal(first, kept) and np.array_equal(batch[0], first)  # the first answer was not overwritten
    assert np.all(np.abs(batch) <= 2.0)  # Pendulum's torque box
    for _ in range(5):
        probed.predict(obs, deterministic=False)
    learned.learn(600)
    probed.learn(600)
    assert probed.trials_csv() == learned.trials_csv() and state_bytes(probed) != b""
    # predict's noise has its own generator: the saved learning state is the same too, bar predict's
    a, b = json.loads(_member(probed, "generators.json")), json.loads(_member(learned, "generators.json"))
    assert a["noise"] == b["noise"] and a["env"] == b["env"] and a["predict"] != b["predict"]


def _member(model, name: str) -> bytes:
    import zipfile

    with zipfile.ZipFile(io.BytesIO(state_bytes(model))) as z:
        return z.read(name)


def test_sb3_evaluate_policy_runs_on_the_model_and_sees_its_actions():
    # Stable-Baselines3 comes with the ladder's extras: .ci/run runs this file again with them
    pytest.importorskip("stable_baselines3", reason="SB3's evaluate_policy needs requirements/ladder.txt")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    vec = DummyVecEnv([lambda: gymnasium.make("Pendulum-v1")])
    vec.seed(7)
    rewards, lengths = evaluate_policy(model, vec, n_eval_episodes=1, return_episode_rewards=True, warn=False)
    env = gymnasium.make("Pendulum-v1")  # the same episode, by hand
    obs, _ = env.reset(seed=7)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(model.predict(obs)[0])
        total += r
        done = term or trunc
    assert lengths == [200] and rewards[0] == pytest.approx(total, rel=1e-5)


@pytest.mark.parametrize("env_id,first,second", [("Pendulum-v1", 600, 600), ("gsbfn/ContinuousMaze-v0", 1500, 1500)])
def test_learning_after_save_and_load_gives_the_bytes_of_an_unbroken_run(tmp_path, env_id, first, second):
    unbroken = GSBFN(env_id, method="ae", seed=2).learn(first)
    broken = GSBFN(env_id, method="ae", seed=2).learn(first)
    broken.save(tmp_path / "m.zip")
    again = GSBFN.load(tmp_path / "m.zip")
    assert state_bytes(again) == state_bytes(broken)
    unbroken.learn(second)
    again.learn(second)
    assert again.trials_csv() == unbroken.trials_csv() and state_bytes(again) == state_bytes(unbroken)
    assert len(again.episodes["trial"]) > len(broken.episodes["trial"])


def test_an_unbroken_pendulum_run_equals_two_learn_calls_of_whole_episodes():
    assert GSBFN("Pendulum-v1", **PENDULUM).learn(1200).trials_csv() == \
        GSBFN("Pendulum-v1", **PENDULUM).learn(600).learn(600).trials_csv()


def test_load_refuses_an_env_of_other_spaces(tmp_path):
    GSBFN("Pendulum-v1", **PENDULUM).save(tmp_path / "m.zip")
    with pytest.raises(EnvError, match=r"spaces .* are not the saved model's"):
        GSBFN.load(tmp_path / "m.zip", env=gymnasium.make("MountainCarContinuous-v0"))
    same = GSBFN.load(tmp_path / "m.zip", env=gymnasium.make("Pendulum-v1"))
    assert same.num_timesteps == 0


class Counting(gymnasium.Wrapper):
    def __init__(self, env):
        super().__init__(env)
        self.resets = self.steps = 0

    def reset(self, **kw):
        self.resets += 1
        return self.env.reset(**kw)

    def step(self, a):
        self.steps += 1
        return self.env.step(a)


def test_the_calibration_runs_on_an_env_of_its_own_not_the_user_s():
    env = Counting(gymnasium.make("Pendulum-v1"))
    model = GSBFN(env, **PENDULUM)
    assert (env.resets, env.steps) == (1, 0)  # only the run's own first reset, with its seed
    model.learn(400)
    assert env.steps == 400
    assert model.trials_csv() == GSBFN("Pendulum-v1", **PENDULUM).learn(400).trials_csv()


def test_an_instance_of_the_maze_is_the_maze_task_and_other_parameters_are_refused():
    from gsbfn.tasks.maze import ContinuousMaze

    made = GSBFN(gymnasium.make("gsbfn/ContinuousMaze-v0"), method="a", seed=1).learn(800)
    assert isinstance(made.env, ContinuousMaze) and made.task == "maze"
    assert made.trials_csv() == GSBFN("gsbfn/ContinuousMaze-v0", method="a", seed=1).learn(800).trials_csv()
    other = gymnasium.make("gsbfn/ContinuousMaze-v0", config={"maze": {"env": {"u_max": 0.3}}})
    with pytest.raises(ConfigError, match="config="):
        GSBFN(other, method="a", seed=1)


def test_the_api_and_the_cli_write_the_same_trials_csv(tmp_path):
    api = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    argv = ["train", "--env", "Pendulum-v1", "--method", "ae", "--seed", "3", "--env-steps", "1000",
            "--set", "ladder.learner.agent.gamma=0.99", "--quiet", "--no-record", "--out", str(tmp_path / "cli")]
    assert cli.main(argv) == 0
    assert (tmp_path / "cli" / "trials.csv").read_bytes() == api.trials_csv()
    # One typed path: both doors made the same spec (the checkpoint's key is the whole spec's), but
    # for the budget (the model's is learn's argument; its spec keeps the rung's).
    from gsbfn.run.train import CHECKPOINT, resume_key

    cli_key = json.loads(pickle.loads((tmp_path / "cli" / CHECKPOINT).read_bytes())["key"])["spec"]
    api_key = json.loads(resume_key(api.spec))["spec"]
    assert {k for k in cli_key if cli_key[k] != api_key[k]} == {"env_steps"} and cli_key["env_steps"] == 1000
    maze = GSBFN("gsbfn/ContinuousMaze-v0", method="ae", seed=1, kappa=0.7).learn(2500)
    k = len(maze.episodes["trial"])
    argv = ["train", "--task", "maze", "--method", "ae", "--seed", "1", "--trials", str(k),
            "--set", "maze.network.kappa=0.7", "--quiet", "--no-record", "--out", str(tmp_path / "maze")]
    assert cli.main(argv) == 0
    assert (tmp_path / "maze" / "trials.csv").read_bytes() == maze.trials_csv()
    run = json.loads((tmp_path / "maze" / "run.json").read_text())
    assert run["config"]["maze"]["network"]["kappa"] == 0.7


@pytest.mark.parametrize("kw,key,allowed", [
    (dict(gamma=float("nan")), "ladder.learner.agent.gamma", "a finite number in [0, 1]"),
    (dict(gamma=float("inf")), "ladder.learner.agent.gamma", "a finite number in [0, 1]"),
    (dict(gamma=1.5), "ladder.learner.agent.gamma", "a finite number in [0, 1]"),
    (dict(alpha=-0.1), "ladder.learner.agent.alpha", "a finite number > 0"),
    (dict(noise_sigma="big"), "ladder.learner.agent.noise.sigma", "a finite number >= 0"),
    (dict(max_units=2.5), "ladder.learner.network.max_units", "an integer >= 1"),
    (dict(elimination_rule="some"), "ladder.learner.network.elimination_rule", "one of most_active, all"),
])
def test_a_bad_keyword_is_refused_in_one_line_naming_its_key_and_what_is_allowed(kw, key, allowed):
    with pytest.raises(ConfigError) as exc:
        GSBFN("Pendulum-v1", **kw)
    text = str(exc.value)
    assert "\n" not in text and key in text and allowed in text and text.startswith(f"GSBFN({next(iter(kw))}=")


def test_keywords_that_are_not_keys_of_the_section_are_refused():
    with pytest.raises(ConfigError, match="not a keyword; allowed: gamma"):
        GSBFN("Pendulum-v1", kapa=0.9)
    with pytest.raises(ConfigError, match=r"GSBFN\(shape_scale=.*'shape_scale' is not a key of maze"):
        GSBFN("gsbfn/ContinuousMaze-v0", shape_scale=2.0)
    with pytest.raises(ConfigError, match="method"):
        GSBFN("Pendulum-v1", method="b")


def test_every_learning_key_of_a_gym_run_has_a_keyword():
    def leaves(sch, prefix=""):
        sch = C.schema_at(prefix.rstrip(".")) if prefix else sch
        for k, sub in sch.get("properties", {}).items():
            sub = C.schema_at(prefix + k)
            if sub.get("type") == "object" and "properties" in sub:
                yield from leaves(None, prefix + k + ".")
            else:
                yield (prefix + k).removeprefix("ladder.learner.")

    left_out = {"env_steps", "checkpoint_every", "recording.path_every", "evaluation.episodes", "evaluation.seed"}
    # (network.shape has a keyword for the maze and the humanoid; a Gymnasium env's M comes from its rule)
    assert set(leaves(None, "ladder.learner.")) - left_out == set(M.KEYWORDS.values())


def test_the_cli_refuses_a_nan_setting_in_one_line_before_making_the_folder(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "gsbfn", "train", "--env", "Pendulum-v1", "--method", "ae", "--seed", "1",
                           "--set", "ladder.learner.agent.gamma=nan", "--out", str(out)],
                          capture_output=True, text=True, env=subprocess_env(), timeout=120)
    assert proc.returncode == 2 and not out.exists()
    assert proc.stderr.strip().splitlines() == [
        "gsbfn train: error: invalid configuration: ladder.learner.agent.gamma: nan is not allowed; "
        "allowed: a finite number in [0, 1]"]


@pytest.mark.parametrize("setting,message", [
    ("maze.agent.gama=0.9", "'gama' is not a key of maze.agent"),
    ("maze.agent.gamma", "expected KEY=VALUE"),
    ("maze.agent.gamma=inf", "maze.agent.gamma: inf is not allowed"),
    ("maze.trials=ten", "maze.trials: 'ten' is not allowed; allowed: an integer >= 1"),
])
def test_set_is_typed_by_the_schema_and_refuses_in_one_line(setting, message):
    with pytest.raises(ConfigError) as exc:
        C.resolve(C.with_settings({}, [setting]))
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_set_types_its_values_by_the_schema():
    cfg = C.resolve(C.with_settings({"maze": {"trials": 7, "progress_every": 3}}, [
        "maze.agent.gamma=0.95", "maze.network.T_add=50", "maze.agent.reset_activation_trace=false",
        "maze.network.shape=[2.0, 3.0]", "maze.env.wall_contact=slide", "maze.progress_every=5"]))
    m = cfg["maze"]
    assert (m["agent"]["gamma"], m["network"]["T_add"], m["agent"]["reset_activation_trace"]) == (0.95, 50, False)
    assert m["network"]["shape"] == [2.0, 3.0] and m["env"]["wall_contact"] == "slide" and m["trials"] == 7
    assert type(m["progress_every"]) is int and m["progress_every"] == 5 and type(m["network"]["T_add"]) is float


def test_a_line_says_when_the_learner_is_about_to_be_compiled(tmp_path, monkeypatch):
    from gsbfn.learner.compiled import kernel_cached
    from gsbfn.run import train as T
    from gsbfn.run.spec import make_run_spec
    from gsbfn.run.trial import COMPILE_NOTICE, compile_notice

    src = tmp_path / "kernels.py"
    assert not kernel_cached(src, "step")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "kernels.step-12.py311.nbi").write_bytes(b"")
    assert kernel_cached(src, "step") and not kernel_cached(src, "other")
    assert compile_notice(GSBFN("Pendulum-v1", backend="numpy").spec) is None
    monkeypatch.setattr(T, "compile_notice", lambda spec: COMPILE_NOTICE)
    err = io.StringIO()
    T.train(make_run_spec(C.resolve({}), "maze", "a", 1, trials=1), tmp_path / "run", progress=err, record=False)
    assert err.getvalue().splitlines()[0] == f"[maze/a/seed1] {COMPILE_NOTICE}" and "30-60 s" in COMPILE_NOTICE


def test_the_progress_bar_counts_env_steps(capsys):
    GSBFN("Pendulum-v1", **PENDULUM).learn(1000, progress_bar=True)
    err = capsys.readouterr().err
    assert "1000/1000 steps (100 %)" in err or "1000/1000" in err


def test_a_callback_sees_every_episode_and_can_stop_learning():
    seen = []
    model = GSBFN("Pendulum-v1", **PENDULUM).learn(2000, callback=lambda m, ep: seen.append(ep["trial"]) or ep["trial"] < 3)
    assert seen == [1, 2, 3] and model.num_timesteps == 600


def test_the_api_page_names_every_keyword_and_public_method(root):
    page = (root / "docs" / "api.md").read_text()
    public = [n for n in vars(GSBFN) if not n.startswith("_")]
    missing = [n for n in [*M.KEYWORDS, *public] if f"`{n}" not in page and f"{n}`" not in page and f", `{n}`" not in page]
    assert public and not missing, missing


def _recorded(path) -> tuple[Counter, set]:
    """Rows per entity of a Rerun recording, read back, and its timelines."""
    from rerun.chunk import RrdReader

    rows, timelines = Counter(), set()
    for chunk in RrdReader(str(path)).stream():
        rows[chunk.entity_path] += chunk.to_record_batch().num_rows
        timelines.update(chunk.timeline_names)
    return rows, timelines


def test_save_recording_writes_the_allocation_history_gsbfn_train_records(tmp_path):
    model = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    model.save_recording(tmp_path / "pendulum.rrd")
    assert (tmp_path / "pendulum.rrd").stat().st_size > 0 and not list(tmp_path.glob("*.tmp"))
    rows, timelines = _recorded(tmp_path / "pendulum.rrd")
    ep = model.episodes
    assert rows["/counts/actor"] == rows["/trial/return"] == len(ep["trial"]) == 5
    changed = int(((ep["alloc_actor"] + ep["elim_actor"]) > 0).sum())
    assert changed > 0 and rows["/state/actor/units"] == changed  # the live units, once per episode that changed them
    assert rows["/state/path/trial"] == 2  # the first episode's path and the last's (path_every: 100)
    assert rows["/events"] >= ep["alloc_actor"].sum() + ep["alloc_critic"].sum()
    assert {"trial", "step"} <= timelines and "log_time" not in timelines
    # Writing it changes nothing the model learns next.
    twin = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    assert model.learn(600).trials_csv() == twin.learn(600).trials_csv()


def test_a_loaded_model_s_recording_starts_with_its_units_as_loaded(tmp_path):
    model = GSBFN("Pendulum-v1", **PENDULUM).learn(1000)
    model.save(tmp_path / "m.zip")
    loaded = GSBFN.load(tmp_path / "m.zip").learn(2000)
    events = loaded._history.events
    at_load = {(net, uid) for _, _, net, _, uid, _, detail in events if detail == M.LOADED}
    assert len(at_load) == model.episodes["n_actor"][-1] + model.episodes["n_critic"][-1]
    # AE-GSBFN eliminates some of the units made before the load: the recording knows them.
    assert any(kind == "eliminate" and (net, uid) in at_load for _, _, net, kind, uid, _, _ in events)
    loaded.save_recording(tmp_path / "loaded.rrd")
    rows, _ = _recorded(tmp_path / "loaded.rrd")
    assert rows["/counts/actor"] == len(loaded.episodes["trial"]) == 15
    with pytest.raises(ValueError, match="nothing learned yet"):
        GSBFN("Pendulum-v1", **PENDULUM).save_recording(tmp_path / "none.rrd")


def test_the_api_page_is_written_from_the_docstrings(root):
    """docs/api.md is what `gsbfn api-page` writes from run/model.py's docstrings (run it after
    changing one), and the docstrings' fields became its lists."""
    from gsbfn.pipeline.api_page import api_page, markdown

    assert (root / "docs" / "api.md").read_text() == api_page()
    doc = """Say it.

    :param env: an env
        or an id.
    :return: the model.

        code ``as is``

    See docs/tutorial.md and ``x``."""
    assert markdown(doc) == ("Say it.\n\n- `env`: an env or an id.\n- returns: the model.\n\n```python\n"
                             "code ``as is``\n```\n\nSee [tutorial.md](tutorial.md) and `x`.")
