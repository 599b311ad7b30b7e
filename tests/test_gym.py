"""Both tasks through Gymnasium: registered on `import gsbfn`, built from the default
configuration (or a partial one laid over it), and passing Gymnasium's own checker."""

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gsbfn
from conftest import subprocess_env
from gsbfn.core import config as C
from gsbfn.tasks import ENTRY_POINTS, HUMANOID_ID, MAZE_ID
from gsbfn.run.spec import humanoid_params, maze_env, maze_params

DEFAULTS = {MAZE_ID: lambda cfg: maze_params(cfg["maze"]), HUMANOID_ID: lambda cfg: humanoid_params(cfg["humanoid"])}
OVERRIDE = {MAZE_ID: {"maze": {"env": {"max_steps": 37}}}, HUMANOID_ID: {"humanoid": {"env": {"t_total": 0.5}}}}


def test_importing_gsbfn_registers_both_without_importing_a_task():
    code = ("import sys, gymnasium, gsbfn; "
            "print(sorted(i for i in gymnasium.registry if i.startswith('gsbfn/'))); "
            "print(sorted(m for m in ('dartpy', 'gsbfn.tasks.maze', 'gsbfn.tasks.humanoid.env') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=subprocess_env(),
                         check=True).stdout.splitlines()
    assert out == [str(sorted(ENTRY_POINTS)), "[]"]
    assert gsbfn.tasks.MAZE_ID == "gsbfn/ContinuousMaze-v0" and HUMANOID_ID == "gsbfn/HumanoidStandUp-v0"


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")  # the humanoid's rates have no bound
@pytest.mark.parametrize("env_id", [MAZE_ID, HUMANOID_ID])
def test_make_builds_the_default_configuration_and_passes_check_env(env_id):
    env = gymnasium.make(env_id)
    assert env.unwrapped.params == DEFAULTS[env_id](C.resolve({}))
    check_env(env.unwrapped, skip_render_check=True)
    s, _ = env.reset(seed=3)
    s2, r, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(s) and np.isfinite(r) and isinstance(terminated, bool)
    env.close()


@pytest.mark.parametrize("env_id", [MAZE_ID, HUMANOID_ID])
def test_make_lays_a_partial_configuration_over_the_defaults(env_id):
    env = gymnasium.make(env_id, config=OVERRIDE[env_id])
    assert env.unwrapped.params == DEFAULTS[env_id](C.resolve(OVERRIDE[env_id]))
    assert env.unwrapped.params != DEFAULTS[env_id](C.resolve({}))
    task = next(iter(OVERRIDE[env_id]))
    with pytest.raises(C.ConfigError, match=rf"{task}\.env: .*'bogus'"):
        gymnasium.make(env_id, config={task: {"env": {"bogus": 1}}})


def test_the_maze_factory_builds_the_default_maze_or_a_partial_configuration_over_it():
    assert maze_env().params == maze_params(C.resolve({})["maze"])
    assert maze_env({"maze": {"env": {"wall_contact": "slide"}}}).params.wall_contact == "slide"
    with pytest.raises(C.ConfigError, match=r"maze\.env\.max_steps"):
        maze_env({"maze": {"env": {"max_steps": 0}}})
