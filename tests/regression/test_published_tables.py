"""Golden regression of the results the docs pages print (docs/results-paper.md,
docs/beyond-the-paper.md, docs/studies.md): every number is computed here from the
simulation and compared with the number as the page prints it (the pages are parsed, so
a page that drifts from the code fails as surely as code that drifts from the page).
Switch counts and converged / diverged flags are exact; a printed value must be the
computed one rounded to the digits printed (within half a unit of its last digit, plus
1e-6 for float ties), since that is all the page states.

Covered in full (cheap: 60 s runs of about 10 ms each):
  - "The paper's simulation scenario, full coupled 6-DOF model": the table and the
    percentages below it;
  - "The same with the paper's simplification": the table;
  - "The paper's experiment as a simulation": the percentages;
  - "Beyond the paper ... / Results": the table of every policy at every duration.
A representative subset of "Studies at scale / tturt map" (2,700 runs in full): the rows
"paper's rule (Table 1)" and "rate gate (Table 1)" at every duration (900 runs, a few
seconds on two threads). Not covered: the random-starts table of tools/study_policies.py
(2,400 runs with model error), the speed table (timings) and the tuning figures.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import tturt
from tturt.run.runs import RunSpec, run_many

DOCS = Path(__file__).resolve().parents[2] / "docs"
#: The pages whose tables this test pins, each a "# " page: a section ends at the next page.
PAGES = ("results-paper.md", "beyond-the-paper.md", "studies.md")


# --- reading the pages ----------------------------------------------------------------

@pytest.fixture(scope="module")
def readme() -> str:
    """The results pages' text, one after the other."""
    return "\n\n".join((DOCS / page).read_text(encoding="utf-8") for page in PAGES)


def section(text: str, heading: str) -> str:
    """The text under the first heading line starting with `heading`, subsections
    included, up to the next heading of the same or a higher level."""
    match = re.search(rf"^(#+) {re.escape(heading)}.*$", text, re.M)
    assert match, f"no heading starting with {heading!r} in docs/{{{', '.join(PAGES)}}}"
    rest = text[match.end():]
    end = re.search(rf"^#{{1,{len(match.group(1))}}} ", rest, re.M)
    return rest[:end.start()] if end else rest


def tables(text: str) -> list[list[list[str]]]:
    """The markdown tables in `text`: rows of cells (header first, the |---| line dropped),
    cells stripped of bold markers and of escaped bars' backslashes."""
    found, current = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            cells = [c.strip().replace("**", "").replace("\\|", "|")
                     for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if not all(re.fullmatch(r":?-+:?", c) for c in cells):
                current.append(cells)
        elif current:
            found.append(current)
            current = []
    return found


def the_table(text: str, first_header: str) -> list[list[str]]:
    matching = [t for t in tables(text) if t[0][0] == first_header]
    assert len(matching) == 1, f"expected one table whose first header is {first_header!r}, found {len(matching)}"
    return matching[0]


def check_printed(value: float, printed: str, what: str) -> None:
    """`printed` (e.g. '0.986', '11.5', '52') is `value` rounded to the printed digits."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    assert math.isfinite(value), f"{what}: computed {value}, the page prints {printed}"
    assert abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-6, \
        f"{what}: computed {value:.6f}, the page prints {printed}"


LAWS = {"PD": "pd", "PD-SMC": "pdsmc"}


def duration_ms(text: str) -> float:
    return round(float(text) / 1000.0, 6)


# --- running -----------------------------------------------------------------------------

def run(cases: dict) -> dict:
    """key -> SimulationResult, for key -> RunSpec.from_scenario keywords."""
    keys = list(cases)
    outcomes = run_many([RunSpec.from_scenario(**cases[k]) for k in keys], workers=2, keep_results=True)
    return {k: o.result for k, o in zip(keys, outcomes)}


# --- "The paper's simulation scenario, full coupled 6-DOF model (the default)" ------------

def test_paper_scenario_table(readme):
    text = section(readme, "The paper's simulation scenario")
    table = the_table(text, "controller")
    assert table[0][:6] == ["controller", "T_tilt [ms]", "converged", "final max |d|", "mean |d| norm", "switches"]
    rows = table[1:]
    cases = {(LAWS[r[0]], duration_ms(r[1])): dict(scenario="simulation", controller=LAWS[r[0]],
                                                   tilt_duration=duration_ms(r[1])) for r in rows}
    # The page shows the paper's whole sweep: both laws at each of the paper's durations.
    assert set(cases) == {(c, d) for c in ("pd", "pdsmc") for d in tturt.PAPER_TILT_DURATIONS}
    results = run(cases)
    for row in rows:
        key = (LAWS[row[0]], duration_ms(row[1]))
        r, what = results[key], f"{row[0]} at {row[1]} ms"
        assert r.converged == {"yes": True, "no": False}[row[2]], what
        check_printed(r.final_max_dimless, row[3], f"{what}: final max |d|")
        check_printed(r.mean_error_norm, row[4], f"{what}: mean |d| norm")
        assert r.switches == int(row[5]), what
    # "PD-SMC's mean error norm is 52 %, 41 % and 41 % below PD's at 300, 600 and 900 ms"
    prose = re.search(r"PD-SMC's mean error norm is ((?:\d+ %,? (?:and )?)+)below PD's at ((?:\d+,? (?:and )?)+)ms",
                      text.replace("\n", " "))
    assert prose, "the sentence comparing PD-SMC's error norm with PD's"
    percents = re.findall(r"\d+", prose.group(1))
    durations = re.findall(r"\d+", prose.group(2))
    assert len(percents) == len(durations) >= 3
    for percent, ms in zip(percents, durations):
        d = duration_ms(ms)
        reduction = 100.0 * (1.0 - results[("pdsmc", d)].mean_error_norm / results[("pd", d)].mean_error_norm)
        check_printed(reduction, percent, f"PD-SMC's reduction at {ms} ms")


# --- "The same with the paper's simplification (--restrict-xy-in-vertical)" ---------------

def test_simplified_plant_table(readme):
    table = the_table(section(readme, "The same with the paper's simplification"), "T_tilt [ms]")
    durations = [duration_ms(c) for c in table[0][1:]]
    assert durations == list(tturt.PAPER_TILT_DURATIONS)
    results = run({(c, d): dict(scenario="simulation", controller=c, tilt_duration=d, restrict_xy_in_vertical=True)
                   for c in ("pd", "pdsmc") for d in durations})
    checked = set()
    for row in table[1:]:
        law, what = re.fullmatch(r"(PD-SMC|PD) (converged|mean \|d\| norm)", row[0]).groups()
        for d, cell in zip(durations, row[1:]):
            r = results[(LAWS[law], d)]
            if what == "converged":
                assert r.converged == {"yes": True, "no": False}[cell], (law, d)
            else:
                check_printed(r.mean_error_norm, cell, f"{law} at {d} s, simplified plant")
            checked.add((law, what))
    assert len(checked) == 4


# --- "The paper's experiment as a simulation (--scenario experiment)" ----------------------

def test_experiment_scenario_percentages(readme):
    text = section(readme, "The paper's experiment as a simulation").replace("**", "").replace("\n", " ")
    results = run({(c, d): dict(scenario="experiment", controller=c, tilt_duration=d)
                   for c in ("pd", "pdsmc") for d in tturt.PAPER_TILT_DURATIONS})

    def reduction(ms):
        d = duration_ms(ms)
        return 100.0 * (1.0 - results[("pdsmc", d)].mean_error_norm / results[("pd", d)].mean_error_norm)

    below = re.findall(r"(\d+) % (?:below PD's )?at (\d+) ms", text)
    assert [ms for _, ms in below] == ["300", "600", "900"], below
    for percent, ms in below:
        check_printed(reduction(ms), percent, f"experiment: PD-SMC's reduction at {ms} ms")
    above = re.search(r"above PD's at (\d+) and (\d+) ms", text)
    assert above, "the experiment's durations where PD-SMC is above PD"
    for ms in above.groups():
        assert reduction(ms) < 0, f"experiment at {ms} ms: PD-SMC's error norm is not above PD's"


# --- "Beyond the paper ... / Results" --------------------------------------------------------

def variant_of(label: str) -> dict:
    """A row label of the policies' table -> RunSpec keywords (an unknown label fails: a row
    the test does not understand is a page the test no longer covers)."""
    m = re.fullmatch(r"(PD-SMC|PD), paper's rule", label)
    if m:
        return dict(controller=LAWS[m.group(1)])
    m = re.fullmatch(r"PD-SMC \+ (predictive|rate gate) \((Table 1|tuned)\)", label)
    if m:
        return dict(controller="pdsmc", switching_policy=m.group(1).replace(" ", "-"),
                    gains={"Table 1": "table1", "tuned": "tuned"}[m.group(2)])
    if label == "PD-SMC + tilt control (paper's rule, Table 1)":
        return dict(controller="pdsmc", tilt_control=True)
    raise AssertionError(f"a row of the policies' table this test does not know: {label!r}")


def test_policies_table(readme):
    from tturt.studies.sweep import SWEEP_TILT_DURATIONS

    text = section(section(readme, "Beyond the paper"), "Results")
    assert "tturt sweep" in text and "mean dimensionless error norm" in text
    table = the_table(text, "T_tilt [s]")
    durations = [round(float(c), 6) for c in table[0][1:]]
    assert durations == list(SWEEP_TILT_DURATIONS)  # the table is `tturt sweep`'s default durations
    rows = table[1:]
    assert len(rows) == 7
    results = run({(row[0], d): dict(scenario="simulation", tilt_duration=d, **variant_of(row[0]))
                   for row in rows for d in durations})
    for row in rows:
        assert len(row) == len(durations) + 1, row[0]
        for d, cell in zip(durations, row[1:]):
            r, what = results[(row[0], d)], f"{row[0]} at {d} s"
            if cell == "diverged":
                assert r.diverged and not r.converged, what
                continue
            m = re.fullmatch(r"(\d+\.\d+)( no)?", cell)
            assert m, f"{what}: cannot read {cell!r}"
            assert not r.diverged, what
            assert r.converged == (m.group(2) is None), what  # "every entry not marked no converged"
            check_printed(r.mean_error_norm, m.group(1), what)


# --- "tturt map": a representative subset ------------------------------------------------

#: The rows of the map's table computed here (the whole table is 2,700 runs).
MAP_ROWS = {"paper's rule (Table 1)": ("paper", "table1"), "rate gate (Table 1)": ("rate-gate", "table1")}


@pytest.mark.slow
def test_map_table_subset(readme):
    from tturt.studies.stability_map import MapSettings, run_map

    text = section(readme, "`tturt map`")
    intro = re.search(r"(\d+) starts \(seed (\d+)\), PD-SMC, (\d+) s runs: convergence rate", text)
    assert intro, "the map table's description"
    starts, seed, t_end = (int(v) for v in intro.groups())
    table = the_table(text, "T_tilt [s]")
    durations = [round(float(c), 6) for c in table[0][1:]]
    rows = {row[0]: row[1:] for row in table[1:]}
    assert set(MAP_ROWS) <= set(rows)
    for label, (policy, gains) in MAP_ROWS.items():
        settings = MapSettings(controllers=("pdsmc",), switching_policies=(policy,), durations=tuple(durations),
                               starts=starts, seed=seed, t_end=float(t_end), gains=gains)
        cells = {c["tilt_duration"]: c for c in run_map(settings, workers=2).document["cells"]}
        for d, cell in zip(durations, rows[label]):
            percent = re.fullmatch(r"(\d+) %", cell)
            assert percent, f"{label} at {d} s: cannot read {cell!r}"
            assert round(100 * cells[d]["convergence_rate"]) == int(percent.group(1)), f"{label} at {d} s"
