"""The package's floors (README, "Layout of the code"): every import of src/gsbfn, those inside
functions included, goes to the module's own floor or one below it, the import graph has no
circle, and no source file is longer than about 700 lines."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "gsbfn"
FLOORS = ("core", "learner", "tasks", "run", "pipeline", "cli")
"""Bottom-up; a top-level module (cli.py, __main__.py) is on the top floor, the package's face
(__init__.py) on none (it only registers the tasks with Gymnasium)."""
MAX_LINES = 700


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path) -> set[str]:
    """The gsbfn modules a file imports, at its top or anywhere inside it."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "gsbfn")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "gsbfn":
                continue
            out.add(mod)
            for a in node.names:  # `from . import config` names a module
                if (SRC / Path(*mod.split("."), a.name)).with_suffix(".py").exists() or \
                        (SRC / Path(*mod.split("."), a.name, "__init__.py")).exists():
                    out.add(f"{mod}.{a.name}")
    out.discard(name)
    return out


def floor(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) == 1:
        return None  # the package's face
    if parts[1] in FLOORS:
        return FLOORS.index(parts[1])
    return len(FLOORS) - 1  # cli, __main__


def graph() -> dict[str, set[str]]:
    return {module_name(p): imports(p) for p in sorted(PACKAGE.rglob("*.py"))}


def test_the_import_reader_sees_relative_lazy_and_module_imports(tmp_path):
    src = PACKAGE / "run" / "trial.py"
    seen = imports(src)
    assert {"gsbfn.core.errors", "gsbfn.run.spec"} <= seen  # relative, at the top
    assert "gsbfn.tasks.maze.compiled" in seen  # inside a function
    assert "gsbfn.core.config" in imports(PACKAGE / "cli.py")  # `from .core import config`


def test_every_import_goes_to_its_own_floor_or_below():
    bad = []
    for mod, targets in graph().items():
        f = floor(mod)
        for t in targets:
            if f is not None and floor(t) is not None and floor(t) > f:
                bad.append(f"{mod} (floor {FLOORS[f]}) imports {t} (floor {FLOORS[floor(t)]})")
    assert bad == []


def test_the_import_graph_has_no_circle():
    g = graph()
    for mod in g:  # a module's own package face imports it back only if it is a package's face
        g[mod] = {t for t in g[mod] if t in g}
    state: dict[str, int] = {}
    circles = []

    def visit(m, stack):
        state[m] = 1
        for t in sorted(g[m]):
            if state.get(t) == 1:
                circles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t, stack + [t])
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [m])
    assert circles == []


@pytest.mark.parametrize("path", sorted(p.relative_to(SRC.parent).as_posix() for p in PACKAGE.rglob("*.py")))
def test_no_source_file_is_longer_than_about_700_lines(path):
    assert len((SRC.parent / path).read_text().splitlines()) <= MAX_LINES
