"""config.yaml, the schema, and the errors a bad value gets."""

import subprocess

import pytest
import yaml

from conftest import gsbfn_cmd, subprocess_env
from gsbfn.core import config as C
from gsbfn.run import spec as RS


def test_config_yaml_equals_the_schema_defaults(root):
    assert C.load(root / "config.yaml") == C.resolve({})


def test_small_config_is_valid(root):
    cfg = C.load(root / "configs" / "small.yaml")
    assert cfg["seeds"] == 2 and cfg["maze"]["trials"] < 100
    assert cfg["results_dir"] != "results" and cfg["figures_dir"] != "figures"


def test_partial_config_keeps_other_defaults():
    cfg = C.resolve({"maze": {"network": {"kappa": 0.5}}})
    assert cfg["maze"]["network"]["kappa"] == 0.5
    assert cfg["maze"]["network"]["eps_max"] == 5.0 and cfg["maze"]["agent"]["gamma"] == 0.9


def test_times_convert_to_steps():
    cfg = C.resolve({"maze": {"env": {"dt": 0.5}}})
    p = RS.network_params(cfg["maze"], "ae", dt=0.5)
    assert p.t_add == 200 and p.t_erase == 200 and p.eliminate
    assert not RS.network_params(cfg["maze"], "a", dt=0.5).eliminate


@pytest.mark.parametrize("raw,where", [
    ({"maze": {"agent": {"gamma": 1.5}}}, "maze.agent.gamma"),
    ({"maze": {"agent": {"lambda": -0.1}}}, "maze.agent.lambda"),
    ({"maze": {"env": {"u_max": 0}}}, "maze.env.u_max"),
    ({"maze": {"network": {"a_min": 1.0}}}, "maze.network.a_min"),
    ({"maze": {"network": {"shape": [4.0, -1.0]}}}, "maze.network.shape.1"),
    ({"maze": {"network": {"shape": [4.0]}}}, "maze.network.shape"),
    ({"maze": {"network": {"elimination_rule": "some"}}}, "maze.network.elimination_rule"),
    ({"maze": {"layout": {"goal_radius": 0}}}, "maze.layout.goal_radius"),
    ({"maze": {"layout": {"start": [8.0, 1.0]}}}, "maze.layout.start"),
    ({"maze": {"trials": 0}}, "maze.trials"),
    ({"maze": {"kapa": 0.9}}, "maze"),
    ({"seeds": 0}, "seeds"),
    ({"methods": ["b"]}, "methods.0"),
    ({"tasks": ["walk"]}, "tasks.0"),
    ({"seeds": 2.5}, "seeds"),
    ({"first_seed": -1}, "first_seed"),
    ({"maze": {"layout": {"goal": [3.5, 4.0]}}}, "maze.layout.goal"),            # on the pocket's wall
    ({"maze": {"layout": {"start": [2.0, 3.5]}}}, "maze.layout.start"),          # on an arm
    ({"maze": {"layout": {"walls": [[1, 1, 1, 1]]}}}, "maze.layout.walls[0]"),   # degenerate
    ({"maze": {"layout": {"walls": [[1, 2, 3, 2], [2, 2, 4, 2]]}}}, "maze.layout.walls[1]"),  # overlapping
    ({"maze": {"layout": {"walls": [[1, 1, 9, 1]]}}}, "maze.layout.walls[0]"),   # leaves the arena
    ({"maze": {"layout": {"arena": [5, 0, 1, 7]}}}, "maze.layout.arena"),
    ({"maze": {"layout": {"goal_radius": 6.0}}}, "maze.layout.goal_radius"),
    ({"maze": {"env": {"wall_contact": "bounce"}}}, "maze.env.wall_contact"),
    ({"maze": {"env": {"max_steps": 0}}}, "maze.env.max_steps"),
    ({"maze": {"agent": {"noise": {"sigma": -1}}}}, "maze.agent.noise.sigma"),
    ({"maze": {"network": {"kappa": 1.0}}}, "maze.network.kappa"),
    ({"humanoid": {"network": {"shape": [2.0, 0.57, 2.0, 0.57, 2.0, 0.57]}}}, "humanoid.network.shape"),
    ({"humanoid": {"env": {"physics_dt": 0.003}}}, "humanoid.env.physics_dt"),
    ({"humanoid": {"env": {"u_max": -0.1}}}, "humanoid.env.u_max"),
    ({"humanoid": {"env": {"l_down": 0.4}}}, "humanoid.env.l_down"),
    ({"humanoid": {"env": {"torque_limit": [3.0, 3.0]}}}, "humanoid.env.torque_limit"),
    ({"humanoid": {"trials": 0}}, "humanoid.trials"),
    ({"humanoid": {"success": {"criterion": "sometimes"}}}, "humanoid.success.criterion"),
])
def test_bad_values_name_their_key(raw, where):
    with pytest.raises(C.ConfigError) as err:
        C.resolve(raw)
    assert where in str(err.value)


def test_cli_reports_a_bad_config_without_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"maze": {"agent": {"gamma": 2}}}))
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "maze", "--method", "a", "--seed", "1",
                                         "--out", str(tmp_path / "out"), "--config", str(bad)],
                          capture_output=True, text=True, env=subprocess_env())
    assert proc.returncode == 2
    assert "maze.agent.gamma" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out" / "run.json").exists()


@pytest.mark.parametrize("args,msg", [
    (["--seed", "-1"], "--seed must be a non-negative integer"),
    (["--seed", "1.5"], "--seed must be a non-negative integer"),
    (["--method", "b"], "invalid choice: 'b'"),
    (["--trials", "0"], "--trials must be at least 1"),
])
def test_cli_rejects_bad_arguments(tmp_path, args, msg):
    base = {"--task": "maze", "--method": "a", "--seed": "1", "--out": str(tmp_path / "o")}
    for k, v in zip(args[::2], args[1::2]):
        base[k] = v
    argv = [x for kv in base.items() for x in kv]
    proc = subprocess.run(gsbfn_cmd() + ["train"] + argv, capture_output=True, text=True, env=subprocess_env())
    assert proc.returncode == 2 and msg in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("text,msg", [
    ("maze: [1, 2\n", "is not valid YAML"),
    ("- just\n- a list\n", "expected a mapping"),
])
def test_unreadable_or_non_yaml_config(tmp_path, text, msg):
    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(C.ConfigError, match=msg):
        C.load(f)


def test_missing_config_file(tmp_path):
    with pytest.raises(C.ConfigError, match="cannot read config file"):
        C.load(tmp_path / "nope.yaml")


def test_unwritable_output_directory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "maze", "--method", "a", "--seed", "1",
                                         "--out", str(blocker / "sub")], capture_output=True, text=True,
                          env=subprocess_env())
    assert proc.returncode == 2 and "--out" in proc.stderr and "Traceback" not in proc.stderr


def test_unknown_task_on_the_cli(tmp_path):
    proc = subprocess.run(gsbfn_cmd() + ["train", "--task", "walk", "--method", "a", "--seed", "1",
                                         "--out", str(tmp_path)], capture_output=True, text=True, env=subprocess_env())
    assert proc.returncode == 2 and "invalid choice: 'walk'" in proc.stderr


def test_derived_configurations_are_written_as_pyyaml_s_own_dumper_writes_them(root):
    # (config.yaml_text uses libyaml's emitter for speed: a file whose bytes moved would make every
    # run that reads it due again)
    assert hasattr(yaml, "CSafeDumper")
    cfg = C.load(root / "config.yaml")
    sections = [C.task_config(cfg, t) for t in ("maze", "humanoid")]
    sections += [C.variant_task_config(cfg, v["name"]) for v in C.all_variants(cfg)]
    assert len(sections) > 40
    for s in sections:
        assert C.yaml_text(s) == yaml.safe_dump(s, sort_keys=False, default_flow_style=None)


def test_a_task_section_alone_is_resolved_as_the_whole_configuration_resolves_it(root):
    # Every variant's section (the maze's and the humanoid's, as config.yaml and the small configuration
    # lay them over the main ones) and sections the schema or the semantic checks refuse: the same
    # section, defaults filled, or the same message, as resolve() of a configuration holding it.
    sections = []
    for f in ("config.yaml", "configs/small.yaml"):
        cfg = C.resolve(C.load_raw(root / f))
        sections += [(v["task"], C._deep_merge(cfg[v["task"]], v["set"])) for v in C.all_variants(cfg)]
    assert {t for t, _ in sections} == {"maze", "humanoid"}
    bad = [("maze", {"agent": {"gamma": 2}}), ("maze", {"agent": {"gamma": 2, "beta": -1}}), ("maze", {"nope": 1}),
           ("maze", {"layout": {"start": [100, 1]}}), ("humanoid", {"network": {"shape": [1, 2]}}),
           ("humanoid", {"env": {"l_down": 9}}), ("humanoid", {"agent": "x"}), ("humanoid", "x")]

    def outcome(f, *args):
        try:
            return f(*args)
        except C.ConfigError as exc:
            return str(exc)

    for task, section in sections + bad:
        whole = outcome(lambda: C.resolve({task: section})[task])
        assert outcome(C.resolve_task_section, task, section) == whole
    assert all(isinstance(outcome(C.resolve_task_section, t, s), str) for t, s in bad)  # (each was refused)
    with pytest.raises(C.ConfigError, match="task 'ladder'; allowed: maze, humanoid"):
        C.resolve_task_section("ladder", {})
