"""Property-based tests (hypothesis) of the Python readers of run files: scenario files
(YAML and JSON), RunSpec mappings and runs.jsonl. Whatever the damage, a reader either
reads the file or raises a ValueError naming it; a changed run record is never taken.
(test_log_reader.py does the same for LCM logs.)"""
import json
import math
import shutil

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tturt
from tturt.run.runs import ResultStore

pytestmark = pytest.mark.slow  # hundreds of generated files: the slow lane

SPEC = tturt.RunSpec(tilt_duration=1.2, t_end=2.0, switching_policy="rate-gate", policy_options={"gate": 0.3},
                     max_thrust=40.0, cg_offset=[0.0, 0.0, 0.01], law_terms={"observer_bandwidth": 1.0})
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

#: Text that YAML and JSON give meaning to, and some they do not.
PIECES = st.sampled_from(["", " ", "\n", ":", "- ", "[", "]", "{", "}", ",", "'", '"', "#", "&a", "*a", "!!str ",
                          "---\n", "...", "\t", "1e999", "-1", "0x10", ".nan", "null", "true", "~", "\x00", "é",
                          "tilt_duration", "controller", "gains", "kp"])
EDITS = st.lists(st.tuples(st.sampled_from(["replace", "delete", "insert", "duplicate"]), st.integers(0, 10_000),
                           st.integers(1, 40), PIECES), min_size=1, max_size=3)


def damage(text: str, edits) -> str:
    for kind, at, length, piece in edits:
        at %= len(text) + 1
        if kind == "replace":
            text = text[:at] + piece + text[at + 1:]
        elif kind == "delete":
            text = text[:at] + text[at + length:]
        elif kind == "insert":
            text = text[:at] + piece + text[at:]
        else:  # a line twice: a repeated key
            start = text.rfind("\n", 0, at) + 1
            end = text.find("\n", at)
            end = len(text) if end < 0 else end + 1
            text = text[:end] + text[start:end] + text[end:]
    return text


@pytest.mark.parametrize("name", ["run.yaml", "run.json"])
@SETTINGS
@given(edits=EDITS)
def test_a_damaged_scenario_file_is_read_or_refused_naming_it(tmp_path_factory, name, edits):
    path = tmp_path_factory.mktemp("spec") / name
    text = SPEC.save(path).read_text()
    path.write_text(damage(text, edits), encoding="utf-8", errors="surrogateescape")
    try:
        loaded = tturt.RunSpec.load(path)
    except ValueError as exc:
        assert name in str(exc) or "spec" in str(exc), exc  # it says which file
        return
    # Read: then it is a spec like any other, which writes and reads back to itself.
    again = tturt.RunSpec.load(loaded.save(path.with_name("again" + path.suffix)))
    assert again == loaded


JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers(-10**20, 10**20) | st.floats(allow_nan=True)
                           | st.text(max_size=8), lambda inner: st.lists(inner, max_size=7)
                           | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)


@SETTINGS
@given(path=st.lists(st.integers(0, 30), min_size=1, max_size=3), value=JSON_VALUES, drop=st.booleans())
def test_a_run_spec_mapping_with_any_field_changed_is_taken_or_refused(path, value, drop):
    data = json.loads(json.dumps(SPEC.to_dict(), default=str))
    node = data
    for step in path:  # walk to some nested mapping, then change one of its keys
        keys = list(node) if isinstance(node, dict) else []
        if not keys:
            break
        key = keys[step % len(keys)]
        if not isinstance(node[key], dict) or step == path[-1]:
            if drop:
                del node[key]
            else:
                node[key] = value
            break
        node = node[key]
    try:
        spec = tturt.RunSpec.from_dict(data)
    except ValueError:
        return
    assert tturt.RunSpec.from_dict(spec.to_dict()) == spec


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A runs.jsonl of three short runs, and their specs and metrics."""
    folder = tmp_path_factory.mktemp("study")
    specs = [tturt.RunSpec(tilt_duration=d, t_end=1.0) for d in (0.3, 0.6, 0.9)]
    outcomes = tturt.run_many(specs, workers=1, out=folder)
    return folder, specs, {o.spec.key(): o.metrics for o in outcomes}


@SETTINGS
@given(kind=st.sampled_from(["replace", "delete", "insert"]), at=st.integers(0, 100_000), length=st.integers(1, 40),
       piece=PIECES)
def test_a_damaged_runs_file_is_refused_naming_its_line_or_gives_back_only_unchanged_runs(
        tmp_path_factory, store, kind, at, length, piece):
    folder, specs, metrics = store
    copy = tmp_path_factory.mktemp("copy")
    shutil.copy(folder / ResultStore.NAME, copy / ResultStore.NAME)
    text = (copy / ResultStore.NAME).read_text()
    (copy / ResultStore.NAME).write_text(damage(text, [(kind, at, length, piece)]))
    try:
        taken = ResultStore(copy, specs)
    except ValueError as exc:
        assert ResultStore.NAME in str(exc), exc
        return
    taken.close()
    for key, outcome in taken.done.items():  # a damaged last line is dropped (run again), never changed
        assert key in metrics
        assert json.dumps(outcome.metrics, default=str) == json.dumps(metrics[key], default=str)
        assert not any(isinstance(v, float) and math.isnan(v) for v in outcome.metrics.values() if v is not None
                       and not isinstance(v, (list, dict)))
