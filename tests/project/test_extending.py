"""docs/extending.md says which files adding a law, a policy, a vehicle or a study output
touches. A file that spells out every entry of a registry (every law's name, every policy's
enumerator, every figure's file name) must be edited when one is added: each such file of the
code has to be one the page lists, or one of the exceptions below, each with its reason. This
is how 'each change touches the files it lists and no others' is checked without making the
change."""
from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

import pytest

from tturt._ext import _core
from tturt.studies import stability_map

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "extending.md"
#: Where the code lives (tests may enumerate: a test of every law is meant to be edited).
CODE = ("python/tturt", "cpp/src", "cpp/include", "tools", "data", ".ci")
SUFFIXES = {".py", ".pyi", ".cpp", ".hpp", ".h", ".yaml", ".txt", ".toml", ".cmake"}

#: Files that name every entry without having to change when one is added, and why.
NOT_AN_ENUMERATION = {
    "laws": {
        "python/tturt/studies/sweep.py": "DEFAULT_CONTROLLERS: the paper's comparison, PD against PD-SMC",
        "python/tturt/cli/sweep.py": "the paper's table: PD-SMC's result beside PD's",
        "tools/benchmark.py": "benchmarks the paper's sweep of PD and PD-SMC",
    },
}


def _sections() -> dict[str, str]:
    text = PAGE.read_text()
    parts = re.split(r"^## ", text, flags=re.M)[1:]
    return {part.splitlines()[0].strip(): part for part in parts}


def _listed(section: str) -> set[str]:
    """The repository paths a section of the page names in backticks."""
    return {m for m in re.findall(r"`([^`\s]+)`", _sections()[section]) if "/" in m and (ROOT / m).exists()}


def _code_files():
    for folder in CODE:
        for path in sorted((ROOT / folder).rglob("*")):
            if path.is_file() and (path.suffix in SUFFIXES or path.name == "CMakeLists.txt") \
                    and "__pycache__" not in path.parts:
                yield path.relative_to(ROOT).as_posix(), path.read_text(errors="replace")
    yield "CMakeLists.txt", (ROOT / "CMakeLists.txt").read_text()


def _enumerators(header: str, enum: str) -> list[str]:
    text = (ROOT / "cpp" / "include" / "tturt" / header).read_text()
    body = re.search(r"enum class %s\b[^{]*\{([^}]*)\}" % enum, text).group(1)
    return [f"{enum}::{m}" for m in re.findall(r"\b(k\w+)", body)]


def _word(name: str) -> str:
    """The name as a word of a sentence or a usage text, not part of a path or file name."""
    return r"(?<![\w/.-])%s(?![\w/.-])" % re.escape(name)


def _enumerating(literals: list[str], tokens: list[str], display: list[str] = ()) -> set[str]:
    """Code files that quote every literal (or every display name), use every C++
    enumerator, or list every name on one line (a usage text: `pd|pdsmc`, `(tturt,
    tturt-long)`)."""
    found = set()
    for name, text in _code_files():
        quoted = all(re.search(r"""["']%s["']""" % re.escape(n), text) for n in literals)
        shown = bool(display) and all(re.search(r"""["']%s["']""" % re.escape(n), text) for n in display)
        spelled = bool(tokens) and all(re.search(r"%s\b" % re.escape(t), text) for t in tokens)
        listed = any(all(re.search(_word(n), line) for n in literals) for line in text.splitlines())
        if quoted or shown or spelled or listed:
            found.add(name)
    return found


REGISTRIES = {
    "A control law": ("laws", lambda: [law["name"] for law in _core.laws()],
                      lambda: _enumerators("law.hpp", "ControlLaw")),
    "A switching policy": ("policies", lambda: [p["name"] for p in _core.switching_policies()],
                           lambda: _enumerators("policy.hpp", "SwitchingPolicy")),
    "A vehicle": ("vehicles", lambda: sorted(p.stem for p in (ROOT / "data" / "vehicles").glob("*.yaml")),
                  lambda: []),
    # the fixed file names of make_figures (the heat maps' are one per variant)
    "A study output": ("map figures", lambda: re.findall(r'"([\w-]+\.png)"', inspect.getsource(stability_map.make_figures)),
                       lambda: []),
}


#: Display names that are a registry's too: a file quoting them all enumerates it.
DISPLAY = {"laws": lambda: [law["display"] for law in _core.laws()]}


@pytest.mark.parametrize("section", list(REGISTRIES))
def test_only_the_files_the_page_lists_enumerate_a_registry(section):
    key, literals, tokens = REGISTRIES[section]
    allowed = _listed(section) | set(NOT_AN_ENUMERATION.get(key, {}))
    found = _enumerating(literals(), tokens(), DISPLAY.get(key, lambda: [])())
    assert found - allowed == set(), (
        f"these files name every entry of the {key} registry, so adding one means editing them, but "
        f"docs/extending.md's '{section}' does not list them: use the registry, or list them there")


def test_the_page_lists_real_files_and_the_exceptions_are_still_needed():
    for section in REGISTRIES:
        assert _listed(section), section  # a renamed file would leave the section listing nothing
    for key, exceptions in NOT_AN_ENUMERATION.items():
        section = next(s for s, (k, *_) in REGISTRIES.items() if k == key)
        _, literals, tokens = REGISTRIES[section]
        assert set(exceptions) <= _enumerating(literals(), tokens()), "a stale exception: remove it"


def test_every_registry_has_entries():
    """Not vacuous: each registry's names are read from the code, not typed here."""
    for section, (key, literals, tokens) in REGISTRIES.items():
        assert len(literals()) >= 2, key
        if key != "vehicles":  # a glob of their folder: no file names them all
            assert _enumerating(literals(), tokens(), DISPLAY.get(key, lambda: [])()), key  # its registry's own
    assert _enumerators("law.hpp", "ControlLaw") == ["ControlLaw::kPD", "ControlLaw::kPDSMC"]


def test_the_check_finds_an_enumeration(monkeypatch):
    """The scan is not vacuous: a module listing every policy, or switching on every enumerator, is caught;
    one naming a single policy is not."""
    names = [p["name"] for p in _core.switching_policies()]
    tokens = _enumerators("policy.hpp", "SwitchingPolicy")
    files = [("listing.py", repr(names)), ("switch.cpp", " ".join(f"case {t}:" for t in tokens)),
             ("usage.cpp", "[--switching-policy " + "|".join(names) + "]"),
             ("one.py", repr(names[:1])), ("prefix.cpp", tokens[0] + "X"),
             ("paths.txt", " ".join(f"data/{n}.yaml" for n in names))]
    monkeypatch.setattr(sys.modules[__name__], "_code_files", lambda: iter(files))
    assert _enumerating(names, tokens) == {"listing.py", "switch.cpp", "usage.cpp"}
    displays = [law["display"] for law in _core.laws()]
    files[:] = [("banner.cpp", " ? ".join(f'"{d}"' for d in displays))]
    assert _enumerating(["no-such-law"], [], displays) == {"banner.cpp"}
