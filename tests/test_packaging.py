"""The lock (requirements/*.txt), pyproject.toml and envs/gsbfn.yaml agree, and the README's
commands install from the lock."""

import re
import tomllib

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

# Each lock file and the extras of pyproject.toml it holds besides the dependencies.
LOCKS = {"run.txt": (), "test.txt": ("test",), "control.txt": ("test", "control"),
         "ladder.txt": ("test", "control", "mujoco")}


def _entries(path) -> list[str]:
    """A pip-compile lock's requirements, each with its continuation lines joined."""
    text = re.sub(r"\\\n", " ", path.read_text())
    return [" ".join(line.split()) for line in (raw.split("#", 1)[0] for raw in text.splitlines()) if line.strip()]


def _pins(path) -> dict[str, tuple[str, frozenset]]:
    """name -> (version, hashes) of a lock, every entry an exact pin with at least one hash."""
    pins = {}
    for entry in _entries(path):
        req, *opts = entry.split()
        m = re.fullmatch(r"([A-Za-z0-9_.-]+)==([^\s;]+)", req)
        assert m, f"{path.name}: not an exact pin: {entry[:80]}"
        hashes = frozenset(o.removeprefix("--hash=") for o in opts if o.startswith("--hash=sha256:"))
        assert hashes and len(hashes) == len(opts), f"{path.name}: {req} without hashes, or other options"
        pins[canonicalize_name(m[1])] = (m[2], hashes)
    return pins


@pytest.fixture(scope="module")
def project(root):
    return tomllib.loads((root / "pyproject.toml").read_text())["project"]


@pytest.fixture(scope="module")
def locks(root):
    return {name: _pins(root / "requirements" / name) for name in LOCKS}


@pytest.mark.parametrize("lock", sorted(LOCKS))
def test_the_lock_pins_what_pyproject_asks_for(root, project, locks, lock):
    wanted = [Requirement(r) for r in project["dependencies"]]
    for extra in LOCKS[lock]:
        wanted += [Requirement(r) for r in project["optional-dependencies"][extra]]
    pins = locks[lock]
    for req in wanted:
        name = canonicalize_name(req.name)
        assert name in pins, f"{lock} lacks {req}"
        assert req.specifier.contains(pins[name][0], prereleases=True), f"{lock}: {name}=={pins[name][0]} breaks {req}"
    # The header says how it was made: pip-compile of pyproject.toml with exactly these extras.
    head = (root / "requirements" / lock).read_text().split("\n\n", 1)[0]
    assert "pip-compile" in head and "--generate-hashes" in head and "pyproject.toml" in head
    assert sorted(re.findall(r"--extra=(\S+)", head)) == sorted(LOCKS[lock]), head
    assert sorted(project["optional-dependencies"]) == ["control", "mujoco", "test"]  # a new extra needs a lock


def test_the_locks_agree_with_each_other(locks):
    """test.txt holds run.txt as it is, control.txt test.txt, ladder.txt control.txt: one venv can
    take them in turn."""
    for small, big in (("run.txt", "test.txt"), ("test.txt", "control.txt"), ("control.txt", "ladder.txt")):
        for name, pin in locks[small].items():
            assert locks[big].get(name) == pin, f"{name}: {small} and {big} differ"
    assert not {"torch", "stable-baselines3"} & set(locks["test.txt"])  # the tests' install stays light


def test_torch_is_locked_to_its_cpu_build(locks):
    version, _ = locks["control.txt"]["torch"]
    assert version.endswith("+cpu"), version
    assert not [n for n in locks["control.txt"] if n.startswith(("nvidia-", "cuda-")) or n == "triton"]


def test_conda_env_pins_the_lock(root, locks):
    env = yaml.safe_load((root / "envs" / "gsbfn.yaml").read_text())
    assert "python=3.11" in env["dependencies"]
    assert "with Python 3.11" in (root / "requirements" / "run.txt").read_text()  # the lock's Python
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    assert pip == _entries(root / "requirements" / "run.txt")  # every pin, with its hashes


def test_the_readme_installs_from_the_lock(root):
    readme = (root / "README.md").read_text()
    setup, test_cmd = _readme_commands(readme)
    assert "pip install -r requirements/test.txt" in setup and "pip install --no-deps -e ." in setup  # the
    assert setup.endswith(" && . .venv/bin/activate")  # package itself, its dependencies from the lock
    assert test_cmd == "python -m pytest"
    assert "bash requirements/lock.sh" in readme  # how to refresh it


def _readme_commands(readme: str) -> tuple[str, str]:
    """The Get started's set-up and test commands: the line after the comments numbered 1 and 3."""
    lines = readme.splitlines()
    return tuple(lines[i + 1] for i, line in enumerate(lines) if re.match(r"# [13]\. ", line))


def _ci_test_command(readme: str) -> str:
    """The README's set-up and test commands as one line without activating the venv: CI's first."""
    setup, test_cmd = _readme_commands(readme)
    return setup.removesuffix(" && . .venv/bin/activate") + " && .venv/bin/" + test_cmd


def test_every_rule_names_the_conda_env(root):
    for smk in (root / "rules").glob("*.smk"):
        text = smk.read_text()
        assert text.count("shell:") == text.count('conda:\n        "../envs/gsbfn.yaml"'), smk.name


def test_ci_runs_the_readme_test_command(root):
    """CI runs the README's test command as a user would (the fast tier), then, with the extras, the
    slow tier (`pytest -m slow`: the positive control, the ladder with its MuJoCo rungs and PPO, the
    real SLURM, ...) and the ladder's fast tests that the extras enable."""
    ci = (root / ".ci" / "run").read_text().strip().splitlines()
    test_cmd = _ci_test_command((root / "README.md").read_text())
    assert test_cmd in ci
    after = ci[ci.index(test_cmd) + 1:]
    extras = [line for line in after if "pytest" in line and not line.lstrip().startswith("#")]
    install = next(i for i, line in enumerate(after) if "pip install -r requirements/ladder.txt" in line)
    assert extras and all(after.index(line) > install for line in extras)
    assert any(line.split() == [".venv/bin/python", "-m", "pytest", "-m", "slow"] for line in extras)  # every file
    assert any("test_ladder" in line and "test_external" in line for line in extras)
    # the README's command runs the fast tier (pyproject's addopts), and the README says how to run the slow one
    addopts = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["addopts"]
    assert "-m 'not slow'" in addopts and "pytest -m slow" in (root / "README.md").read_text()
