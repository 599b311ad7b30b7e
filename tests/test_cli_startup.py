"""A command imports what it needs: a maze run neither DART nor the humanoid's renderer (nor
Rerun when it does not record), and `gsbfn train --help` no DART."""

import json
import subprocess
import sys

from conftest import subprocess_env
from gsbfn import cli

HEAVY = ("dartpy", "gsbfn.tasks.humanoid.env", "gsbfn.tasks.humanoid.render", "gsbfn.pipeline.figures", "matplotlib",
         "rerun", "torch")

# Runs the CLI in this process's child and prints which of HEAVY it imported.
_CHILD = """
import json, sys
from gsbfn.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "heavy": [m for m in %r if m in sys.modules]}))
""" % (HEAVY,)


def _heavy_imports(argv) -> list[str]:
    proc = subprocess.run([sys.executable, "-c", _CHILD, *argv], capture_output=True, text=True,
                          env=subprocess_env(), timeout=300)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["code"] == 0, proc.stderr
    return out["heavy"]


def test_the_figure_names_are_the_registry_s():
    from gsbfn.pipeline.figures import FAMILY, figure

    assert sorted(cli.FIGURE_NAMES) == sorted(FAMILY) and len(set(cli.FIGURE_NAMES)) == len(cli.FIGURE_NAMES)
    assert all(figure(name).__name__ == name for name in FAMILY)


def test_a_maze_figure_and_the_pages_import_no_dart():
    """The figures' common module (which every page and table imports) and a maze figure load
    neither DART, numba nor the humanoid's figures; a humanoid figure does (so that this can fail)."""
    probe = ("import json, sys; from gsbfn.pipeline.figures import figure; import gsbfn.pipeline.report; "
             "figure(sys.argv[1]); print(json.dumps([m for m in ('dartpy', 'numba', 'gsbfn.pipeline.figures.humanoid') "
             "if m in sys.modules]))")
    loaded = {}
    for name in ("fig4_reward", "fig8_standup"):
        proc = subprocess.run([sys.executable, "-c", probe, name], capture_output=True, text=True, env=subprocess_env(),
                              timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        loaded[name] = json.loads(proc.stdout.strip().splitlines()[-1])
    assert loaded == {"fig4_reward": [], "fig8_standup": ["dartpy", "numba", "gsbfn.pipeline.figures.humanoid"]}


def test_train_help_imports_no_task_and_no_dart():
    assert _heavy_imports(["train", "--help"]) == []


def test_a_maze_run_imports_neither_dart_nor_the_renderer(tmp_path):
    maze = ["train", "--task", "maze", "--method", "ae", "--seed", "1", "--trials", "1", "--quiet"]
    assert _heavy_imports(maze + ["--out", str(tmp_path / "a"), "--no-record"]) == []
    assert _heavy_imports(maze + ["--out", str(tmp_path / "b")]) == ["rerun"]  # recording: Rerun, no more
    assert (tmp_path / "b" / "recording.rrd").stat().st_size > 0


def test_a_humanoid_run_does_import_dart(tmp_path):  # (so that the checks above can fail)
    argv = ["train", "--task", "humanoid", "--method", "a", "--seed", "1", "--trials", "1", "--quiet", "--no-record",
            "--out", str(tmp_path)]
    assert "dartpy" in _heavy_imports(argv)
