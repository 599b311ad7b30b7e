"""The pages say what the data say: the README's generated blocks are the committed report's, the
bottom line tallies the headline's verdicts, and the glossary defines the terms the pages use."""

import json
import re

from gsbfn.pipeline.positive_control.summary import whose_failure
from gsbfn.pipeline.readme import blocks, rebase, sync
from gsbfn.pipeline.report import bottom_line, headline, verdict_tally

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


# ---------------------------------------------------------------------- quoted numbers
# The pages whose quoted measurements are checked (a list, not a promise: a page joins it once its
# numbers come from a generated table), and where a quoted number may come from.
CHECKED_PAGES = ["README.md", "docs/pipeline.md", "docs/humanoid.md", "docs/ladder.md", "docs/data.md",
                 "docs/determinism.md", "docs/cluster.md", "docs/speed.md", "docs/configuration.md",
                 "docs/development.md", "docs/glossary.md"]
GENERATED = ["paper_report/*.md", "benchmarks/results.md"]
# A measurement: a number with a unit of time or size, or a bracketed interval of two numbers.
MEASURE = re.compile(r"(?<![\w.\-/×])(\d[\d,]*(?:\.\d+)?)\s?(µs|ms|s|min|minutes|h|hours|core-hours|MB|GB)(?![\w/])")
INTERVAL = re.compile(r"\[-?\d[\d,]*(?:\.\d+)?, -?\d[\d,]*(?:\.\d+)?\]")
# Numbers that are settings or limits, not measurements, each with where it is set.
SETTINGS = {
    ("docs/humanoid.md", "2 ms"): "humanoid.env.physics_dt (config.yaml)",
    ("docs/humanoid.md", "10 ms"): "humanoid.env.control_dt (config.yaml)",
    ("docs/speed.md", "10 ms"): "the humanoid's control step, as above",
    ("docs/cluster.md", "10 minutes"): "the SLURM runtime's margin (rules/common.smk)",
    ("docs/cluster.md", "1000 MB"): "the SLURM memory request (rules/common.smk)",
    ("docs/data.md", "30 MB"): "the budget of data/ (tests/test_committed_data.py)",
    ("docs/data.md", "5 MB"): "the budget of the example recordings (tests/test_committed_data.py)",
    ("docs/determinism.md", "[3.5, 4.0]"): "a bad goal in an example error message",
    ("docs/humanoid.md", "2.5 s"): "positive_control.cma.horizon_s (config.yaml)",
    ("docs/development.md", "10 minutes"): "the fast tier's budget (its time: printed by .ci/run)",
    ("README.md", "10 minutes"): "the fast tier's budget, as above",
}


def _quoted(text: str) -> list[str]:
    """The measurements a page quotes outside inline code and HTML comments (the comments of a
    command block are prose, and checked)."""
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    text = re.sub(r"(?<!`)`[^`\n]+`(?!`)", "", text)
    return [f"{m.group(1)} {m.group(2)}" for m in MEASURE.finditer(text)] + INTERVAL.findall(text)


def _generated_text(root) -> str:
    return "\n".join(p.read_text() for g in GENERATED for p in sorted(root.glob(g)))


def test_a_measurement_is_found_in_text_and_a_stale_one_is_not():
    assert _quoted("took 4.6 h, 553 µs per step and [64.2, 306.5] (`sleep 9 s`)\n```bash\n# 1 h 43 min\n```") == [
        "4.6 h", "553 µs", "1 h", "43 min", "[64.2, 306.5]"]
    assert _quoted("the 2-D task, 20 seeds, x1.21, 1e-8 m, version 3.11") == []


def test_every_measurement_the_checked_pages_quote_is_in_a_generated_table(root):
    """Costs, times, sizes and intervals quoted by the README and docs/ are those of a generated page
    (paper_report/, benchmarks/results.md) or a setting named in SETTINGS: a number typed by hand
    from an older run fails here."""
    flat = _generated_text(root)
    bench = _numbers((root / "benchmarks" / "results.md").read_text())
    stale = []
    for page in CHECKED_PAGES:
        text = (root / page).read_text()
        for q in _quoted(text):
            if (page, q) in SETTINGS or q in flat or q.replace(" ", "") in flat:
                continue
            if page in ROUNDED_FROM_BENCHMARKS and _rounded_from(q, bench):
                continue
            stale.append(f"{page}: {q}")
    assert not stale, stale


# docs/speed.md quotes the benchmarks' tables rounded (benchmarks/results.md gives 227.0 where it
# says 227 µs): its numbers must be those of the table at the digits it shows.
ROUNDED_FROM_BENCHMARKS = {"docs/speed.md"}


def _numbers(text: str) -> list[str]:
    return re.findall(r"-?\d+(?:\.\d+)?", text.replace(",", ""))


def _rounded_from(quoted: str, numbers: list[str]) -> bool:
    """Whether a number of the table, rounded half up to the digits quoted, is the quoted one."""
    from decimal import ROUND_HALF_UP, Decimal

    value = Decimal(quoted.split()[0].replace(",", ""))
    step = Decimal(1).scaleb(value.as_tuple().exponent)
    return any(Decimal(n).quantize(step, rounding=ROUND_HALF_UP) == value for n in numbers
               if abs(Decimal(n)) >= 1 or abs(value) < 1)


# ---------------------------------------------------------------------- the README's commands
# Every command line of the README's ```bash blocks, by how the tests run it: a command that is quick
# runs in a test from a clean copy; one that is not (an install from the network, the whole suite, a
# viewer) is named here with the reason, so that a new command cannot go unchecked.
RUN_BY_TESTS = {"snakemake -j2 paper": ("tests/test_committed_data.py", '"-j2", "paper"')}
NOT_RUN = {
    "python3 -m venv .venv": "installs from PyPI (the files it names are checked by tests/test_docs.py)",
    "pip install --extra-index-url": "installs from PyTorch's index",
    "python -m pytest": "the suite itself",
    "rerun data/recordings/": "opens the Rerun viewer (the recordings' files are checked by tests/test_docs.py)",
}


def test_every_readme_command_is_run_by_a_test_or_named_as_not_quick(root):
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", (root / "README.md").read_text(), flags=re.S):
        lines += [line.strip() for line in block.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    assert lines
    unclassified = [line for line in lines if line not in RUN_BY_TESTS and not any(line.startswith(k) for k in NOT_RUN)]
    assert not unclassified, unclassified
    for line in lines:
        if line in RUN_BY_TESTS:
            test, call = RUN_BY_TESTS[line]
            assert call in (root / test).read_text(), (line, test)
    # The venv is activated before the commands that assume it (snakemake, python).
    setup = next(line for line in lines if line.startswith("python3 -m venv"))
    assert setup.endswith(". .venv/bin/activate") and lines.index(setup) < lines.index("snakemake -j2 paper")


def test_one_wilson_cell_for_every_page():
    from gsbfn.pipeline.kit import success_cell, wilson_bracket

    assert success_cell(13, 20) == "13/20 [0.43, 0.82]" and wilson_bracket(0, 20) == "[0.00, 0.16]"
    assert success_cell(18, 20) == "18/20 [0.70, 0.97]"  # the report's maze counts


def test_the_report_kit_is_the_one_place_of_labels_windows_formats_and_the_page_writer(root):
    from gsbfn.core.results import last_tenth, tenth_size
    from gsbfn.pipeline.figures.common import METHOD_STYLE
    from gsbfn.pipeline.kit import METHOD_LABEL, duration, minutes
    from gsbfn.pipeline.ladder.report import NAMES

    assert [tenth_size(n) for n in (0, 9, 10, 3000)] == [1, 1, 1, 300]
    assert last_tenth(list(range(25))) == [23, 24] and len(last_tenth(list(range(3000)))) == 300
    assert [duration(s) for s in (95, 2520, 12240)] == ["95 s", "42 min", "3.4 h"]
    assert [minutes(s) for s in (95, 498)] == ["95 s", "8.3 min"]
    assert all(METHOD_STYLE[m]["label"] == METHOD_LABEL[m] == NAMES[m] for m in METHOD_LABEL)
    # No page module keeps its own copy: the methods' names, the last-tenth window, the page writer.
    copies = []
    for path in sorted((root / "src" / "gsbfn").rglob("*.py")):
        if path.name in ("kit.py", "results.py"):
            continue
        text = path.read_text()
        rel = path.relative_to(root)
        copies += [f"{rel}: a label" for _ in re.findall(r'"a":\s*"A-GSBFN"|\("a",\s*"A-GSBFN"\)', text)]
        copies += [f"{rel}: a last tenth" for _ in re.findall(r"max\(1, [^)]*// 10\)", text)]
        if rel.parts[2] == "pipeline":  # a generated page is written by kit.write_page, its notice first
            copies += [f"{rel}: a page writer" for _ in re.findall(r"with_notice\(|atomic_write_bytes\([^\n]*\.encode\(\)\)", text)]
    assert not copies, copies


def test_every_ledger_effect_cites_where_it_was_measured_or_says_not_measured(root):
    # paper_report/README.md's ledger: the last cell of each row names its source (a generated page,
    # a sensitivity variant by name with the main runs beside it, the main runs read otherwise)
    text = (root / "paper_report" / "README.md").read_text()
    ledger = text.split("## Interpretation ledger", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in ledger.splitlines() if line.startswith("| ") and not line.startswith("| ambiguity")]
    assert len(rows) > 30
    uncited = []
    for row in rows:
        effect = row.rstrip(" |").rsplit(" | ", 1)[1]
        cited = (effect == "not measured" or re.search(r"\]\([a-z_]+\.md\)", effect)
                 or effect.endswith("(the main runs, read otherwise)") or re.match(r"`[a-z0-9-]+` \(.*\(main: ", effect))
        if not cited:
            uncited.append(row[:80])
    assert not uncited, uncited


def test_a_gsbfn_row_that_does_not_stand_says_whose_failure_it_is_by_the_controls_under_its_reading(tmp_path):
    """The method's where a trained control stands under the GSBFN runs' reading; the learners' where
    only the search of the reward alone does; leaning to the model where neither does; undetermined
    where no search ran there. A control that stands under another reading settles nothing here."""
    def row(learner, reading, stands):
        return {"learner": learner, "algorithm": learner, "reading": reading, "stands": stands, "behaviours": None,
                "training": [{"max_height": 0.3}] * len(stands)}

    def whose(rows):
        (tmp_path / "s.json").write_text(json.dumps({"rows": rows}))
        return whose_failure(tmp_path / "s.json", reading="main")

    other = {"ars/rate": row("ars", "rate", [True])}  # stands, but under another reading
    assert whose({**other, "ppo/main": row("ppo", "main", [False] * 3)}) == \
        "whose failure: **undetermined**: no control stands the robot up under `main` (PPO 0/3)"
    assert whose(other) == "whose failure: **undetermined**: no control ran under `main`"
    assert whose({**other, "sac/main": row("sac", "main", [True, False]), "cma/main": row("cma", "main", [False])}) \
        .startswith("whose failure: **the method's**, a control stands the robot up under the same reading `main` (SAC 1/2")
    assert whose({"ppo/main": row("ppo", "main", [False]), "cma/main": row("cma", "main", [True])}) \
        .startswith("whose failure: **the learners'**, GSBFN's among them")
    assert whose({"ppo/main": row("ppo", "main", [False]), "cma/main": row("cma", "main", [False])}) \
        .startswith("whose failure: **undetermined, leaning to the model**")


def test_the_headline_s_humanoid_rows_that_fail_to_stand_name_whose_failure_and_no_other_row(tmp_path):
    rows = {"sac/main": {"learner": "sac", "algorithm": "sac", "reading": "main", "stands": [True], "behaviours": None,
                         "training": [{"max_height": 0.36}]}}
    (tmp_path / "s.json").write_text(json.dumps({"rows": rows}))
    table = "\n".join(["| claim (paper) | paper | ours (95 % interval) | AE − A (95 % interval) or test | verdict |",
                        "|---|---|---|---|---|",
                        "| Both methods learn to stand up | both | AE 0/20, A 0/20 | | **not reproduced** |",
                        "| Fig. 11: fewer units | AE below A | 4163, 4086 | 77 | **no evidence**: neither method stands up |",
                        "| Basis functions at trial 2922 | 72 | 4093 | | **not comparable**: no method named |"]).splitlines()
    out = [line for line in headline([("humanoid", table), ("maze", table)], None, tmp_path / "s.json")
           if line.startswith("| ")][1:]
    owned = [line for line in out if "whose failure: **the method's**" in line]
    assert [line.split(" | ")[0] for line in owned] == ["| humanoid: Both methods learn to stand up",
                                                        "| humanoid: Fig. 11: fewer units"]
    assert "(SAC 1/1) |" in owned[0] and verdict_tally(HEAD + owned)["not reproduced"] == 1


def test_gsbfn_at_the_protocol_under_a_control_s_reading_is_a_row_and_a_sentence_of_the_control_s_page(tmp_path):
    from gsbfn.pipeline.positive_control.summary import _gsbfn_protocol_rows, protocol_line

    def method(k, n):
        return {"success": [True] * k + [False] * (n - k), "trials": 3000, "total_steps": [590000] * n,
                "wall_time_s": [420.0] * n, "criterion": "greedy_rollout"}

    gsbfn = tmp_path / "summary.json"
    gsbfn.write_text(json.dumps({"methods": {"a": method(0, 10), "ae": method(0, 10)}}))
    s = {"rows": {f"{x}/{reading}": {"learner": x, "algorithm": x, "reading": reading, "stands": stands}
                  for x, reading, stands in (("ars", "rate", [True] + [False] * 4), ("cma", "rate", [True, True]),
                                             ("sac", "main", [True]))}}
    rows, note = _gsbfn_protocol_rows({"rate": gsbfn})
    assert [r.split(" | ")[:6] for r in rows] == [
        ["| A-GSBFN (the ablation's runs without the actor trace, the paper's protocol, 3000 trials)", "`rate`",
         "Eq. (2)'s, humanoid.agent", "—", "10", "0/10 [0.00, 0.28]"],
        ["| AE-GSBFN (the ablation's runs without the actor trace, the paper's protocol, 3000 trials)", "`rate`",
         "Eq. (2)'s, humanoid.agent", "—", "10", "0/10 [0.00, 0.28]"]]
    assert f"`{gsbfn}`" in note and "(`ablation.humanoid` in config.yaml)" in note
    [line] = protocol_line(s, {"rate": gsbfn})
    assert line.startswith("**GSBFN under `rate` at the paper's protocol** (3000 trials, the ablation's runs without "
                           "the actor trace): A-GSBFN 0/10, AE-GSBFN 0/10; the controls there: ARS 1/5, CMA-ES open "
                           "loop 2/2.")
    assert line.endswith("under this reading too, the failure is the method's.")
    gsbfn.write_text(json.dumps({"methods": {"a": method(1, 10), "ae": method(0, 10)}}))  # GSBFN stands once
    assert protocol_line(s, {"rate": gsbfn})[0].endswith("CMA-ES open loop 2/2.")
    assert protocol_line(s, None) == []


def test_every_target_of_the_costs_page_says_what_it_trains_in_words(root):
    """A target missing from costs.TARGETS would show its bare name as what it trains."""
    from gsbfn.pipeline.costs import TARGETS

    rows = [r.split(" | ") for r in (root / "paper_report" / "costs.md").read_text().splitlines()
            if r.startswith("| `snakemake")]
    assert len(rows) >= 2
    said = {command: what for command, what, _ in TARGETS.values()}
    for row in rows:
        command = row[0].removeprefix("| ")
        assert command in said, command
        assert row[1] == said[command]
