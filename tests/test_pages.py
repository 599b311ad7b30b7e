"""The pages say what the data say: the README's generated blocks are the committed report's, the
bottom line tallies the headline's verdicts, and the glossary defines the terms the pages use."""

import re

from gsbfn.pipeline.readme import blocks, rebase, sync
from gsbfn.pipeline.report import bottom_line, verdict_tally

HEAD = ["## The claims at a glance", "", "| claim of the paper | the paper | ours | verdict |", "|---|---|---|---|"]


def test_the_tally_counts_each_verdict_of_the_headline_once_and_no_other_row():
    rows = ["| maze: a | p | o | **reproduced** |", "| maze: b | p | o | **not reproduced** |",
            "| maze: c | p | o | **not reproduced** |", "| humanoid: d | p | o | **no evidence**: neither learns |",
            "| humanoid: e | p | o | **not comparable**: the paper names no method |",
            "| the humanoid as modelled is learnable | – | o | **undetermined**: no control stands it up |"]
    tally = verdict_tally(HEAD + rows)
    assert tally == {"reproduced": 1, "partly": 0, "not reproduced": 2, "not comparable": 1, "no evidence": 1}


def test_the_bottom_line_is_three_sentences_with_the_tally_the_grid_and_the_first_step():
    rows = ["| maze: a | p | o | **reproduced** |", "| maze: b | p | o | **partly** |"]
    sums = {"maze": {"methods": {"a": {"success": [True] * 18 + [False] * 2},
                                 "ae": {"success": [True] * 13 + [False] * 7}}}}
    grid = {"success": [True] * 20}
    text = bottom_line(HEAD + rows, sums, grid)[2]
    assert text.startswith("Of the paper's 2 claims tested here, 1 reproduced, 1 partly (")
    assert "reaches G in 20/20 runs, A-GSBFN in 18/20 and AE-GSBFN, the paper's method, in 13/20" in text
    assert "(Fisher p = 0.008 for the grid against AE-GSBFN)" in text  # 20/20 against 13/20, two-sided
    assert "`snakemake -j2 paper`" in text and "[In short](#in-short)" in text
    assert len(re.findall(r"[.)] (?=[A-Z])", text)) == 2  # three sentences
    # A grid that does worse than a learner is no "sharpest finding".
    worse = bottom_line(HEAD + rows, sums, {"success": [True] * 15 + [False] * 5})[2]
    assert "fixed grid" not in worse and worse.count(". ") == 1


def test_links_of_a_block_are_rebased_from_the_report_to_the_root():
    assert rebase("[a](ladder.md) [b](#claims) [c](../docs/glossary.md) [d](https://x.org/y)", "paper_report") == (
        "[a](paper_report/ladder.md) [b](paper_report/README.md#claims) [c](docs/glossary.md) [d](https://x.org/y)")


def test_the_readme_s_generated_blocks_are_the_committed_report_s(root):
    """`gsbfn readme` (run by `snakemake -j2 paper`) would not change the README: its bottom line and
    headline are the report's, to the character."""
    readme = (root / "README.md").read_text()
    report = (root / "paper_report" / "README.md").read_text()
    got = blocks(report)
    assert got["bottom line"].startswith("Of the paper's ") and got["headline"].startswith("| claim of the paper |")
    assert sync(readme, report) == readme
    # The README opens with the bottom line: before the first list, table or command.
    first = readme.index("<!-- bottom line:")
    assert all(readme.find(mark) > first for mark in ("\n- ", "\n|", "```"))


def test_the_glossary_defines_the_terms_of_the_pages_and_they_link_to_it(root):
    glossary = (root / "docs" / "glossary.md").read_text()
    defined = {t.lower() for t in re.findall(r"^- \*\*([^*]+)\*\*", glossary, flags=re.M)}
    for term in ("reading", "cell", "rung", "sitting", "faithful", "main runs", "learns", "last tenth",
                 "do-nothing policy", "reproduced", "partly", "not reproduced", "not comparable", "no evidence"):
        assert term in defined, term
    assert any(t.startswith("stages") for t in defined)
    assert "docs/glossary.md" in (root / "README.md").read_text()
    assert "../docs/glossary.md" in (root / "paper_report" / "README.md").read_text()
