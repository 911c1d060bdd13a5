"""The markers hold, found from the test sources: every test over real LCM (a bus, a
listener, a SIL) is marked `lcm`, and every test that starts a daemon's process is marked
`slow` or `lcm` (`lcm` implies `slow`: out of the fast lane)."""
from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
#: What only a test over real LCM contains.
REAL_LCM = ("unique_url(", "lcm.LCM(", "LcmBus(", "run_sil(", "Listener(", "daemon_harness", '"tturt.cli", "sil"',
            'tturt_cli("sil"')
#: What a test that starts a daemon's process contains.
DAEMON = ("executable(", 'daemon("tturt-', "start(name")


def marks(node) -> set:
    """The pytest.mark names of a function's or a module's `pytestmark` decorators."""
    names = set()
    for d in getattr(node, "decorator_list", []):
        target = d.func if isinstance(d, ast.Call) else d
        if isinstance(target, ast.Attribute) and isinstance(target.value, ast.Attribute) \
                and target.value.attr == "mark":
            names.add(target.attr)
    return names


def module_marks(tree) -> set:
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "pytestmark" for t in node.targets):
            names |= {n.attr for n in ast.walk(node.value) if isinstance(n, ast.Attribute) and n.attr != "mark"}
    return names


def unmarked(path: Path, needles=REAL_LCM, accepted=("lcm",)) -> list[str]:
    """Tests of `path` (and tests taking a fixture of it) whose source holds one of
    `needles` but that carry none of the marks `accepted` (nor does their module)."""
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    if module_marks(tree) & set(accepted):
        return []
    functions = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
    lines = text.splitlines()

    def source(f):  # by line numbers: ast.get_source_segment rescans the text for each
        return "\n".join(lines[f.lineno - 1:f.end_lineno])

    real = {f.name for f in functions if any(s in source(f) for s in needles)}
    fixtures = {f.name for f in functions if f.name in real and "fixture" in marks(f) | {
        getattr(d, "attr", getattr(getattr(d, "func", None), "attr", "")) for d in f.decorator_list}}
    bad = []
    for f in functions:
        if not f.name.startswith("test_") or marks(f) & set(accepted):
            continue
        if f.name in real or {a.arg for a in f.args.args} & fixtures:
            bad.append(f"{path.name}::{f.name}")
    return bad


def sources() -> list[Path]:
    found = sorted(p for p in TESTS.rglob("test_*.py") if p.name != "test_markers.py")
    assert len(found) > 30
    return found


def test_every_test_over_real_lcm_is_marked_lcm():
    assert [t for p in sources() for t in unmarked(p)] == []


def test_every_test_that_starts_a_daemon_is_out_of_the_fast_lane():
    assert [t for p in sources() for t in unmarked(p, DAEMON, ("lcm", "slow"))] == []


def test_the_marker_check_finds_an_unmarked_one(tmp_path):
    sample = tmp_path / "test_sample.py"
    sample.write_text("import pytest\n\n@pytest.fixture\ndef bus():\n    return LcmBus(unique_url())\n\n"
                      "def test_a(bus):\n    pass\n\n@pytest.mark.lcm\ndef test_b(bus):\n    pass\n\n"
                      "def test_c():\n    run_sil(1)\n\ndef test_d():\n    pass\n\n"
                      "@pytest.mark.slow\ndef test_e():\n    executable('tturt-sim')\n")
    assert unmarked(sample) == ["test_sample.py::test_a", "test_sample.py::test_c"]
    assert unmarked(sample, DAEMON, ("lcm", "slow")) == []
