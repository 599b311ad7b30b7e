"""The README is a landing page: short, every relative link in it, in docs/ and in paper_report/
resolves, and the commands it shows name targets, files and options that exist."""

import re
import shlex

import pytest

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _pages(root):
    return [root / "README.md", *sorted((root / "docs").glob("*.md")), *sorted((root / "paper_report").glob("*.md"))]


def test_the_readme_is_a_landing_page(root):
    assert len((root / "README.md").read_text().splitlines()) <= 150


@pytest.mark.parametrize("page", ["README.md", "docs", "paper_report"])
def test_every_relative_link_resolves(root, page):
    pages = [p for p in _pages(root) if p.relative_to(root).parts[0] == page]
    assert pages
    broken = []
    for p in pages:
        for target in LINK.findall(p.read_text()):
            if target.startswith(("http://", "https://", "mailto:", "#")):
                continue
            path = target.split("#", 1)[0]
            if not (p.parent / path).exists():
                broken.append(f"{p.relative_to(root)}: {target}")
    assert not broken, broken


def _rules(root) -> set[str]:
    names = set()
    for smk in (root / "rules").glob("*.smk"):
        names |= set(re.findall(r"^(?:use )?rule (\w+)", smk.read_text(), flags=re.M))
    return names | set(re.findall(r"^rule (\w+)", (root / "Snakefile").read_text(), flags=re.M))


def _commands(text: str) -> list[str]:
    """The shell lines of a page's ```bash blocks."""
    out = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        out += [line.split("#", 1)[0].strip() for line in block.splitlines() if line.strip() and not line.startswith("#")]
    return [c for c in out if c]


def test_the_readme_s_commands_name_targets_and_files_that_exist(root):
    rules = _rules(root)
    seen = set()
    for line in _commands((root / "README.md").read_text()):
        for cmd in line.split("&&"):
            words = shlex.split(cmd)
            if not words:
                continue
            tool = words[0].rsplit("/", 1)[-1]
            seen.add(tool)
            if tool == "snakemake":
                targets = [w for w in words[1:] if not w.startswith("-") and not re.fullmatch(r"-?j?\d+", w)
                           and words[words.index(w) - 1] not in ("--configfile", "--profile", "--config", "--report")]
                assert all(t in rules for t in targets), (line, targets, sorted(rules))
                for opt in ("--configfile", "--profile"):
                    if opt in words:
                        assert (root / words[words.index(opt) + 1]).exists(), line
            if tool in ("pip", "pip3") and "-r" in words:
                assert (root / words[words.index("-r") + 1]).exists(), line
            if tool == "rerun":
                assert (root / words[1]).exists(), line
            if tool in ("python", "python3") and words[1:2] and words[1].endswith(".py"):
                assert (root / words[1]).exists(), line
    assert {"snakemake", "rerun"} <= seen


def test_the_readme_s_headline_numbers_are_the_report_s(root):
    """The README's headline table is copied from the committed report: every number in it is there."""
    readme = (root / "README.md").read_text()
    block = re.search(r"<!-- headline:.*?-->\n(.*?)<!-- /headline -->", readme, flags=re.S)
    assert block, "the README has no headline table"
    rows = [r for r in block.group(1).splitlines() if r.startswith("|") and not r.startswith("|---")][1:]
    assert len(rows) >= 4
    report = (root / "paper_report" / "README.md").read_text()
    numbers = {n for r in rows for n in re.findall(r"-?\d+(?:\.\d+)?(?:/\d+)?", r)}
    missing = sorted(n for n in numbers if n not in report)
    assert not missing, missing
