"""The docs' measured figures: written by the tools (tools/measured.py), each dated, each
shown by a page, none edited by hand into a page twice."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MEASURED = ROOT / "docs" / "measured"
INCLUDE = re.compile(r'--8<-- "docs/measured/([\w.-]+\.md)"')


def test_every_measured_table_is_dated_by_the_tool_that_wrote_it_and_shown_by_a_page():
    files = sorted(MEASURED.glob("*.md"))
    assert files, "docs/measured/ is empty"
    included = {name for page in (ROOT / "docs").glob("*.md") for name in INCLUDE.findall(page.read_text())}
    for path in files:
        first, second = path.read_text().splitlines()[:2]
        match = re.fullmatch(r"<!-- Written by `(python tools/(\w+)\.py[^`]*)`; do not edit: rerun it\. -->", first)
        assert match, (path.name, first)
        assert (ROOT / "tools" / f"{match.group(2)}.py").is_file(), path.name
        assert re.match(r"\*Measured on \d{4}-\d{2}-\d{2} by `python tools/", second), (path.name, second)
        assert path.name in included, f"{path.name}: no page shows it"
    assert included <= {p.name for p in files}  # (mkdocs's snippets check this too)


def test_each_measured_table_is_included_once():
    counts: dict[str, int] = {}
    for page in (ROOT / "docs").glob("*.md"):
        for name in INCLUDE.findall(page.read_text()):
            counts[name] = counts.get(name, 0) + 1
    assert {name: n for name, n in counts.items() if n > 1} == {}
