"""The README's generated blocks: copies of the committed report's bottom line and headline table,
their links rebased from paper_report/ to the repository's root. `gsbfn readme` writes them between
their markers; tests/test_docs.py checks that the README holds what it would write."""

from __future__ import annotations

import os
import re
from pathlib import Path

from .kit import write_page
from .report import BOTTOM_LINE, HEADLINE

LINK = re.compile(r"\]\(([^)\s]+)\)")
# marker name -> the report's section whose body the block holds (and what the block leaves out)
BLOCKS = {"bottom line": BOTTOM_LINE, "headline": HEADLINE}


def _section(report: str, heading: str) -> str:
    lines = report.splitlines()
    start = lines.index(heading) + 1
    end = next((i for i in range(start, len(lines)) if lines[i].startswith("## ")), len(lines))
    return "\n".join(lines[start:end]).strip("\n")


def rebase(text: str, report_dir: str) -> str:
    """Relative links of a report in report_dir (relative to the root) made relative to the root."""
    def fix(m):
        target = m.group(1)
        if target.startswith(("http://", "https://", "mailto:")):
            return m.group(0)
        path, _, anchor = target.partition("#")
        path = os.path.normpath(os.path.join(report_dir, path or "README.md"))
        return f"]({path}{'#' + anchor if anchor else ''})"
    return LINK.sub(fix, text)


def blocks(report_text: str, report_dir: str = "paper_report") -> dict[str, str]:
    return {name: rebase(_section(report_text, heading), report_dir) for name, heading in BLOCKS.items()}


def sync(readme: str, report_text: str, report_dir: str = "paper_report") -> str:
    """The README with each block between `<!-- NAME: ... -->` and `<!-- /NAME -->` replaced."""
    for name, body in blocks(report_text, report_dir).items():
        pat = re.compile(rf"(<!-- {name}:[^>]*-->\n)(.*?)(<!-- /{name} -->)", flags=re.S)
        if not pat.search(readme):
            raise ValueError(f"the README has no block <!-- {name}: ... --> ... <!-- /{name} -->")
        readme = pat.sub(lambda m: m.group(1) + body + "\n" + m.group(3), readme)
    return readme


def write_readme(readme: Path, report: Path) -> bool:
    """Rewrite the README's blocks from the report; whether anything changed."""
    old = Path(readme).read_text()
    new = sync(old, Path(report).read_text(), os.path.relpath(Path(report).parent, Path(readme).parent))
    if new != old:
        write_page(readme, new)
    return new != old
