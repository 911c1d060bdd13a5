"""RunSpec (one complete, serialisable description of a run) and run_many (batches on
threads, processes or a Dask cluster, resumable)."""
import json
import math
import pickle

import numpy as np
import pytest

import tturt
from tturt.run.runs import ResultStore

SIM = tturt.SCENARIOS["simulation"]


def small_specs(n=6, **overrides):
    starts = tturt.run.simulation.random_starts(n, 5)
    return [tturt.RunSpec(eta0=s, tilt_duration=0.3 + 0.3 * (i % 3), t_end=4.0, **overrides)
            for i, s in enumerate(starts)]


# --- RunSpec ------------------------------------------------------------------------

def test_fields_are_simulates_arguments_with_its_defaults():
    import inspect

    params = inspect.signature(tturt.simulate).parameters
    assert set(tturt.RunSpec.fields()) == set(params) - {"record_every", "progress"}  # how to run, not what
    spec = tturt.RunSpec()
    for name in tturt.RunSpec.fields():
        if name not in ("eta0", "eta_d"):
            assert getattr(spec, name) == params[name].default or (
                isinstance(params[name].default, (list, tuple)) and tuple(params[name].default) == getattr(spec, name))
    assert spec.eta0 == tuple(SIM.eta0) and spec.eta_d == tuple(SIM.eta_d)


def test_a_spec_reruns_its_result_bit_for_bit():
    spec = tturt.RunSpec(controller="pdsmc", tilt_duration=0.9, max_thrust=50.0, seed=3, t_end=10.0,
                         eta_noise_std=0.002, switching_policy="rate-gate", policy_options={"gate": 0.2})
    first = spec.run()
    assert first.spec == spec
    again = first.spec.run()
    assert again.metrics() == first.metrics()
    np.testing.assert_array_equal(again.eta, first.eta)
    direct = tturt.simulate(**spec.kwargs())
    assert direct.metrics() == first.metrics() and direct.spec == spec


def test_save_load_round_trip_and_pickle(tmp_path):
    spec = tturt.RunSpec.from_scenario("experiment", controller="pd", tilt_duration=1.2, gains="tuned",
                                       model_error={"mass": [1.1] * 6}, failed_thrusters=[2],
                                       controller_failed_thrusters=[2])
    assert spec.cg_offset == (0.0, 0.0, 0.01)
    for name in ("run.json", "run.yaml"):  # the scenario file, as JSON or YAML
        path = spec.save(tmp_path / name)
        if name.endswith(".json"):
            data = json.loads(path.read_text())
            assert data["plant"]["thrusters"]["max_thrust"] == "inf"  # JSON has no inf
            assert data["model_error"]["mass"] == [1.1] * 6 and data["controller"]["law"] == "pd"
        loaded = tturt.RunSpec.load(path)
        assert loaded == spec  # the same run, however written
        assert loaded.run().metrics() == spec.run().metrics()
    assert pickle.loads(pickle.dumps(spec)) == spec and pickle.loads(pickle.dumps(spec)).key() == spec.key()


def test_a_spec_file_of_tturt_0_1_still_loads(tmp_path):
    spec = tturt.RunSpec(tilt_duration=0.9, t_end=2.0, max_thrust=math.inf)
    path = tmp_path / "old.json"  # what RunSpec.save wrote before scenarios: simulate's arguments
    path.write_text(json.dumps({"schema_version": 1, "kind": "tturt.RunSpec", **spec.to_dict()}))
    loaded = tturt.RunSpec.load(path)
    assert loaded == spec and loaded.key() == spec.key()


def test_a_scenario_with_overrides_keeps_what_is_not_given(tmp_path):
    base = tturt.RunSpec(tilt_duration=1.5, t_end=3.0, switching_policy="rate-gate", max_thrust=40.0)
    path = base.save(tmp_path / "base.yaml")
    spec = tturt.RunSpec(scenario=path, tilt_duration=0.6)
    assert spec.given == {"scenario", "tilt_duration"} and set(spec.to_dict()) == {"scenario", "tilt_duration"}
    scenario = spec.scenario_of()
    assert scenario.controller.tilt_duration == 0.6 and scenario.plant.servo.tilt_duration == 0.6
    assert scenario.controller.max_thrust == 40.0 and scenario.simulation.t_end == 3.0  # kept from the file
    assert spec == base.replace(tilt_duration=0.6)
    assert spec.replace(seed=3).given == {"scenario", "tilt_duration", "seed"}
    # An explicit value equal to simulate's default still overrides the scenario's.
    assert tturt.simulate(scenario=path, max_thrust=math.inf).spec.scenario_of().controller.max_thrust == math.inf


def test_results_of_simulate_carry_an_equivalent_spec():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=3.0, gains=tturt.Gains.table1())
    assert isinstance(r.spec, tturt.RunSpec)
    assert r.spec.run().metrics() == r.metrics()
    json.dumps(r.spec.to_dict())  # a Gains object is stored as plain numbers


@pytest.mark.parametrize("content, message", [
    ('{"tilt_duration": 0.3, "tilt": 1}', "unknown key 'tilt'"),
    ('{"tilt_duration": "slow"}', "tilt_duration must be a number"),
    ('{"tilt_duration": -1}', "tilt_duration must be finite and >= 0"),
    ('{"restrict_xy_in_vertical": 1}', "restrict_xy_in_vertical must be true or false"),
    ('{"eta0": 3}', "eta0: expected a list of 6 numbers"),
    ('{"eta_noise_std": "loud"}', "eta_noise_std must be finite: one number or 6"),
    ('{"controller": {"law": "pid"}}', 'controller.law: must be one of "pd", "pdsmc"'),  # a scenario file
    ('{"plant": {"servo": {"tilt_duration": -1}}}', "plant.servo.tilt_duration: must be >= 0, got -1"),
    ('{"controller": {"angle_reference": 10}}', "radians"),  # 10 rad: degrees given by mistake
    ('{"switching_policy": "paper", "policy_options": {"gate": 1}}', "policy_options.gate"),
    ('[1, 2]', "expected a mapping"),
    ('{"tilt_duration": 0.3,', "not valid YAML"),
    ('{"schema_version": 7}', "schema_version 7"),
])
def test_bad_spec_files_name_the_file_and_key(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ValueError) as info:
        tturt.RunSpec.load(path)
    assert message in str(info.value) and "bad.json" in str(info.value)


def test_noise_is_one_number_or_six():
    spec = tturt.RunSpec(eta_noise_std=[0.005] * 3 + [0.01] * 3, nu_noise_std=0.001, t_end=1.0)
    assert tturt.RunSpec.from_dict(spec.to_dict()) == spec
    with pytest.raises(ValueError, match="eta_noise_std"):
        tturt.RunSpec(eta_noise_std=[0.1, 0.2])


def test_missing_spec_file():
    with pytest.raises(ValueError, match="cannot read"):
        tturt.RunSpec.load("/nonexistent/run.json")


# --- run_many -----------------------------------------------------------------------

def test_results_come_in_the_order_of_the_specs_and_match_single_runs():
    specs = small_specs()
    outcomes = tturt.run_many(specs, workers=2)
    assert [o.spec for o in outcomes] == specs
    for spec, outcome in zip(specs, outcomes):
        assert outcome.metrics == spec.run().metrics()
        assert outcome.result is None and outcome.wall_time > 0
    kept = tturt.run_many(specs[:2], keep_results=True)
    np.testing.assert_array_equal(kept[1].result.eta, specs[1].run().eta)


def test_identical_results_on_threads_processes_and_one_worker():
    specs = small_specs(4)
    threads = [o.metrics for o in tturt.run_many(specs, workers=2)]
    single = [o.metrics for o in tturt.run_many(specs, workers=1)]
    processes = [o.metrics for o in tturt.run_many(specs, executor="processes", workers=2)]
    assert threads == single == processes


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_results():
    distributed = pytest.importorskip("distributed")
    specs = small_specs(4)
    expected = [o.metrics for o in tturt.run_many(specs)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        got = [o.metrics for o in tturt.run_many(specs, executor=client)]
    assert got == expected


def test_an_interrupted_study_resumes_from_its_folder(tmp_path):
    specs = small_specs(6)
    first = tturt.run_many(specs[:4], out=tmp_path)
    lines = (tmp_path / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 4
    # The rerun of the whole study runs only the two missing specs.
    ran = []
    outcomes = tturt.run_many(specs, out=tmp_path, progress=lambda done, total: ran.append(done))
    assert ran == [5, 6]
    assert [o.metrics for o in outcomes[:4]] == [o.metrics for o in first]
    assert len((tmp_path / "runs.jsonl").read_text().splitlines()) == 6
    # A line cut by an interruption is dropped, not fatal.
    with open(tmp_path / "runs.jsonl", "a") as f:
        f.write('{"schema_version": 1, "key": "abc", "spe')
    assert [o.metrics for o in tturt.run_many(specs, out=tmp_path)] == [o.metrics for o in outcomes]
    # ... and the next records start on a line of their own.
    with open(tmp_path / "runs.jsonl", "a") as f:
        f.write('{"schema_version": 1, "key": "abc", "spe')
    more = small_specs(7)
    tturt.run_many(more[:6] + [more[6].replace(seed=9)], out=tmp_path)
    records = [json.loads(line) for line in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 7


def test_a_changed_or_damaged_run_record_is_refused_naming_its_line(tmp_path):
    specs = small_specs(3)
    tturt.run_many(specs, out=tmp_path)
    path = tmp_path / "runs.jsonl"
    lines = path.read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert all(r["digest"] == tturt.run.runs.ResultStore.digest(r) for r in records)
    tampered = dict(records[1], metrics={**records[1]["metrics"], "converged": not records[1]["metrics"]["converged"]})
    path.write_text("\n".join([lines[0], json.dumps(tampered), lines[2]]) + "\n")
    with pytest.raises(ValueError, match=r"runs.jsonl:2: a run record changed or damaged since it was written"):
        tturt.run_many(specs, out=tmp_path)
    # metrics that are not a mapping: a TypeError before, now the line named
    path.write_text("\n".join([lines[0], json.dumps(dict(records[1], metrics=5)), lines[2]]) + "\n")
    with pytest.raises(ValueError, match=r"runs.jsonl:2: not a run record"):
        tturt.run_many(specs, out=tmp_path)
    # a record of 0.3.0 (no digest) is still taken
    path.write_text("\n".join(json.dumps({k: v for k, v in r.items() if k != "digest"}) for r in records) + "\n")
    assert len(tturt.run_many(specs, out=tmp_path)) == 3


def test_a_folder_of_another_study_is_refused_unless_forced(tmp_path):
    tturt.run_many(small_specs(2), out=tmp_path)
    other = small_specs(2, controller="pd")
    with pytest.raises(ValueError, match="another study"):
        tturt.run_many(other, out=tmp_path)
    outcomes = tturt.run_many(other, out=tmp_path, force=True)
    assert len(outcomes) == 2 and list(tmp_path.glob("runs.jsonl.*.old"))


@pytest.mark.parametrize("kwargs, message", [
    (dict(specs=[1]), "specs[0] must be a tturt.RunSpec"),
    (dict(specs=[], workers=0), "workers must be a whole number"),
    (dict(specs=[tturt.RunSpec(t_end=1.0)], executor="gpus"), "executor must be"),
])
def test_bad_batches(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        tturt.run_many(**kwargs)


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        ResultStore(f, [])


def test_duplicate_specs_run_once():
    spec = tturt.RunSpec(t_end=2.0)
    calls = []
    outcomes = tturt.run_many([spec, spec, spec], progress=lambda d, t: calls.append(d))
    assert len(outcomes) == 3 and calls == [1]
    assert math.isfinite(outcomes[2].metrics["mean_error_norm"])


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_a_clear_error_within_the_timeout():
    pytest.importorskip("distributed")
    import time

    start = time.monotonic()
    with pytest.raises(ValueError, match="no Dask scheduler answered at tcp://127.0.0.1:9"):
        tturt.run.runs.connect("tcp://127.0.0.1:9", timeout=0.5)
    assert time.monotonic() - start < 5.0
    with pytest.raises(ValueError, match="scheduler must be an address"):
        tturt.run.runs.connect("localhost")


def test_runspec_declares_simulates_arguments_in_its_order_with_its_defaults():
    """RunSpec is a declared dataclass; simulate is the engine's signature. They are one
    description kept apart: every argument of simulate that says what the run is (not
    record_every, progress) is a field, in the same order, with the same default (eta0
    and eta_d default to the paper's start and set point instead of None)."""
    import dataclasses
    import inspect

    arguments = {n: p.default for n, p in inspect.signature(tturt.simulate).parameters.items()
                 if n not in ("record_every", "progress")}
    fields = {f.name: f.default for f in dataclasses.fields(tturt.RunSpec)}
    assert list(fields) == list(arguments)
    paper = tturt.SCENARIOS["simulation"]
    assert fields.pop("eta0") == tuple(paper.eta0) and fields.pop("eta_d") == tuple(paper.eta_d)
    assert arguments.pop("eta0") is None and arguments.pop("eta_d") is None
    assert fields == arguments


def test_prepare_fills_simulates_defaults_and_refuses_an_unknown_argument():
    """prepare() reads simulate's signature once: the arguments it prepares are simulate's
    defaults, in its order, with the given ones in their place; an argument simulate does not
    take is bind's TypeError naming it."""
    import inspect

    from tturt.run import simulation

    given = dict(eta0=[0.1, 0, 0, 0, 0, 0], eta_d=[0.0] * 6, tilt_duration=1.2, seed=4)
    prepared = simulation.prepare(**given)
    bound = inspect.signature(tturt.simulate).bind(**given)
    bound.apply_defaults()
    assert list(prepared.args) == list(bound.arguments)
    assert prepared.args == dict(bound.arguments)
    assert prepared.given == set(given)
    with pytest.raises(TypeError, match="'tilt_durations'"):
        simulation.prepare(**given, tilt_durations=1.2)


def test_a_specs_key_is_computed_once_and_travels_with_it():
    """key() is the digest of the canonical JSON, kept on the (frozen) spec: a changed copy
    has its own, a pickled one the same."""
    import hashlib

    spec = tturt.RunSpec(tilt_duration=0.9, seed=3)
    text = json.dumps(spec.to_dict(), sort_keys=True, separators=(",", ":"))
    assert spec.key() == hashlib.sha256(text.encode()).hexdigest()[:20]
    assert spec.key() is spec.key()
    other = spec.replace(tilt_duration=1.0)
    assert other.key() != spec.key()
    assert other.key() == tturt.RunSpec(tilt_duration=1.0, seed=3).key()
    copy = pickle.loads(pickle.dumps(spec))
    assert copy == spec and copy.key() == spec.key()
