"""Run specifications and batches of runs.

`RunSpec` is one complete, picklable and serialisable description of a run: its fields
are `tturt.simulate`'s arguments, with the same names, units and defaults (a test holds
the two together). Its file is a scenario
(YAML): the same file `tturt simulate --scenario`, sweep, map, sil and `tturt-sim
--config` read. `run_many` runs a list of
specs on threads (the core releases the GIL), processes, or a Dask cluster, in the
specs' order, keeping what finished in an output folder so that an interrupted study
resumes where it stopped.
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from . import simulation
from .._ext import _core
from ..files.text import MAX_RUNS_BYTES, is_empty_document, read_file_text, read_text
from ..model.checks import InputWarning, choice
from ..model.library import SEARCH_DIRS, VEHICLES, load_vehicle
from ..files.jsonio import from_json, to_json  # noqa: F401 (tturt.run.runs.to_json, as before)
from .metrics import METRIC_KEYS
from ..model.scenarios import SCENARIOS

#: Version of the files this module writes (spec files, runs.jsonl records).
SCHEMA_VERSION = 1

#: simulate()'s arguments that say how to record a run, not what the run is.
_NOT_SPEC = ("record_every", "progress")
_PAPER = SCENARIOS["simulation"]


def _frozen(value: Any) -> Any:
    """Sequences as tuples of plain numbers, mappings as dicts of frozen values: a spec
    holds no numpy arrays and no shared mutable lists."""
    if isinstance(value, dict):
        return {str(k): _frozen(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, _core.Gains):
        return {"kp": _frozen(value.kp), "kd": _frozen(value.kd), "p": _frozen(value.p),
                "lambda": _frozen(value.lambda_), "a": _frozen(value.a)}
    return value


def check_output_folder(path, what: str = "output folder") -> Path:
    """A folder that exists or can be made, and is writable: checked before long work."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{what} {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {folder}: cannot create it ({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK):
        raise ValueError(f"{what} {folder}: not writable")
    return folder


#: The fields a spec without a scenario always passes to simulate (its defaults are the
#: paper's simulation scenario, not simulate's required eta0 and eta_d).
_ALWAYS = ("eta0", "eta_d")
#: Fields left out of to_dict() while None, so that the keys of older studies stay valid.
_OMITTED_IF_NONE = ("vehicle", "scenario")


@dataclasses.dataclass(frozen=True, eq=False)
class RunSpec:
    """One run: every argument of `tturt.simulate`, by the same name, in the same units.

        spec = tturt.RunSpec(eta0=[...], eta_d=[...], controller="pdsmc", tilt_duration=0.9, seed=3)
        result = spec.run()            # result.spec is spec
        spec.save("run.yaml"); tturt.RunSpec.load("run.yaml") == spec
        tturt.RunSpec(scenario="my.yaml", tilt_duration=2.0)   # a scenario file, one value changed

    eta0 and eta_d default to the paper's simulation scenario. With a scenario, the fields
    given override it and the others keep its values. Values are checked when the spec
    is made (ValueError naming the field); sequences are stored as tuples, a scenario as
    its complete mapping (so a spec never depends on a file that may change). The fields
    are declared here with simulate's defaults; tests/unit/test_runs.py checks that they are
    simulate's arguments, in its order, with its defaults.
    """

    eta0: Sequence[float] = tuple(_PAPER.eta0)  #: m, rad (default: the paper's simulation start)
    eta_d: Sequence[float] = tuple(_PAPER.eta_d)  #: m, rad (default: its set point)
    controller: str = "pdsmc"
    tilt_duration: float = 0.6
    t_end: float = 60.0
    control_period: float = 0.01
    step: float = 0.001
    switching_function: str = "sigmoid"
    gains: Any = None
    accel_fraction: float = 0.25
    servo_tilt_duration: float | None = None
    max_thrust: float = math.inf
    thrust_time_constant: float = 0.0
    thrust_deadband: float = 0.0
    failed_thrusters: Sequence[int] = ()
    cg_offset: Sequence[float] | None = None
    body_wrench: Sequence[float] | None = None
    current: Sequence[float] | None = None
    current_variation: Mapping[str, float] | None = None
    eta_noise_std: Any = 0.0
    nu_noise_std: Any = 0.0
    seed: int = 0
    restrict_xy_in_vertical: bool = False
    switching_policy: str = "paper"
    policy_options: Mapping[str, float] | None = None
    law_terms: Mapping[str, Any] | None = None
    tilt_control: bool = False
    tilt_allocation: str = "least-squares"
    continuous_tilt: bool = False
    model_error: Mapping[str, Sequence[float]] | None = None
    controller_failed_thrusters: Sequence[int] = ()
    max_tilt_error: float = math.radians(5.0)
    vehicle: Any = None
    scenario: Any = None
    preset: str | None = None
    water: str = "still"

    def __post_init__(self):
        for name in _FIELD_NAMES:
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "scenario", _complete_scenario(self.scenario))
        object.__setattr__(self, "vehicle", _vehicle_value(self.vehicle))
        simulation.prepare(**self.kwargs(), record_every=0)  # every value checked, nothing run (nor recorded)

    __hash__ = None  # dict fields (gains, policy_options, model_error) are not hashable

    @property
    def given(self) -> frozenset:
        """The fields set explicitly (with a scenario, only these override it)."""
        return self.__dict__.get("_given", frozenset(_FIELD_NAMES))

    @classmethod
    def checked(cls, arguments: dict, given: Iterable[str] | None = None) -> "RunSpec":
        """The spec of simulate() arguments that prepare() has already checked."""
        spec = object.__new__(cls)
        for name in _FIELD_NAMES:
            object.__setattr__(spec, name, _frozen(arguments.get(name, _DEFAULTS[name])))
        object.__setattr__(spec, "scenario", _complete_scenario(arguments.get("scenario")))
        object.__setattr__(spec, "vehicle", _vehicle_value(arguments.get("vehicle")))
        spec.__dict__["_given"] = frozenset(arguments if given is None else given) & frozenset(_FIELD_NAMES)
        return spec

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        return tuple(_FIELD_NAMES)

    @classmethod
    def from_scenario(cls, scenario: str = "simulation", **overrides) -> "RunSpec":
        """The paper's scenario `scenario` (start, set point, CG offset), or a scenario
        file (or a run specification of tturt 0.1), with overrides."""
        if scenario not in SCENARIOS and (str(scenario).endswith((".yaml", ".yml", ".json")) or "/" in str(scenario)):
            base = cls.load(scenario)
            return cls(**{**base.kwargs(), **overrides})
        spec = choice("scenario", scenario, SCENARIOS)
        return cls(**{"eta0": spec.eta0, "eta_d": spec.eta_d, **spec.options, **overrides})

    def __repr__(self) -> str:
        """The fields given (with a scenario, the others are the scenario's, not these
        defaults: see scenario_of())."""
        shown = self.kwargs() if self.scenario is not None else {n: getattr(self, n) for n in _FIELD_NAMES}
        return "RunSpec(" + ", ".join(f"{k}={v!r}" for k, v in shown.items()) + ")"

    def kwargs(self) -> dict:
        """simulate()'s arguments of this run: the fields given (all of them without a
        scenario, eta0 and eta_d included)."""
        given = self.given if self.scenario is not None else self.given | set(_ALWAYS)
        return {name: getattr(self, name) for name in _FIELD_NAMES if name in given}

    def replace(self, **changes) -> "RunSpec":
        """A copy with `changes`: these fields become given, the others stay as they were."""
        unknown = sorted(set(changes) - set(_FIELD_NAMES))
        if unknown:
            raise TypeError(f"RunSpec has no field {unknown[0]!r}")
        return type(self)(**{**self.kwargs(), **changes})

    def to_dict(self) -> dict:
        """JSON-ready: the fields (all of them without a scenario; with one, the scenario's
        mapping and the fields given), inf as "inf"."""
        names = self.kwargs() if self.scenario is not None else {n: None for n in _FIELD_NAMES}
        out = {name: getattr(self, name) for name in _FIELD_NAMES if name in names or name == "scenario"}
        return to_json({k: v for k, v in out.items() if not (k in _OMITTED_IF_NONE and v is None)})

    @classmethod
    def from_dict(cls, data: Any, source: str = "spec") -> "RunSpec":
        """Refuses unknown keys and wrong types, naming `source` and the key."""
        if not isinstance(data, dict):
            raise ValueError(f"{source}: a run specification must be a JSON object, got {type(data).__name__}")
        data = {k: v for k, v in data.items() if k not in ("schema_version", "kind")}
        unknown = sorted(set(data) - set(_FIELD_NAMES))
        if unknown:
            raise ValueError(f"{source}: unknown key {unknown[0]!r}; a run specification has "
                             f"{', '.join(_FIELD_NAMES)}")
        try:
            return cls(**from_json(data))
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None

    def key(self) -> str:
        """A short digest of the canonical JSON: equal specs, equal keys. Computed once (a
        spec is frozen): a study reads it several times a run."""
        key = self.__dict__.get("_key")
        if key is None:
            text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
            key = hashlib.sha256(text.encode()).hexdigest()[:20]
            object.__setattr__(self, "_key", key)
        return key

    def scenario_of(self) -> Any:
        """The whole run as a tturt._core.Scenario (what save writes)."""
        return simulation.prepare(**self.kwargs()).scenario

    def __eq__(self, other):
        """Equal runs: the same scenario once every field is applied, however written."""
        if not isinstance(other, RunSpec):
            return NotImplemented
        return self.to_dict() == other.to_dict() or self.scenario_of() == other.scenario_of()

    def save(self, path) -> Path:
        """The run's scenario file: YAML with every field commented (JSON if the name ends
        in .json). `RunSpec.load`, `tturt simulate --scenario` and `tturt-sim --config`
        read it."""
        path = Path(path)
        scenario = self.scenario_of()
        if path.suffix == ".json":
            text = json.dumps(to_json(scenario.to_dict()), indent=2) + "\n"
        else:
            text = scenario.to_yaml(SCENARIO_HEADER)
        try:
            path.write_text(text)
        except OSError as exc:
            raise ValueError(f"cannot write {path}: {exc.strerror or exc}") from None
        return path

    @classmethod
    def load(cls, path) -> "RunSpec":
        """A scenario file (YAML or JSON), what `tturt simulate --json` wrote, or a run
        specification of tturt 0.1 (JSON of simulate's arguments): read_run_file's."""
        data, scenario = read_run_file(path)
        if data is not None:
            return cls.from_dict(data, str(Path(path)))
        return cls(scenario=scenario)

    def run(self, **options) -> simulation.SimulationResult:
        """tturt.simulate of this spec; the result carries it (result.spec)."""
        return simulation.simulate(**self.kwargs(), **options)


#: `tturt simulate --json` writes a spec (its fields and complete scenario) with these keys beside it.
SIMULATE_REPORT_KIND = "tturt simulate"
#: The kind of tturt sil's report (--json): its `spec` is the run as a scenario.
SIL_REPORT_KIND = "tturt sil"
_REPORT_KEYS = frozenset({"kind", "tturt_version", *METRIC_KEYS})
#: The top-level keys of a scenario file.
_SCENARIO_KEYS = frozenset(_core.Scenario().to_dict())
SCENARIO_HEADER = ("tturt scenario: one closed-loop run, every field (units and meanings in the comments,\n"
                   "docs/parameters.md). Read by tturt simulate/sweep/map/sil --scenario, tturt-sim --config\n"
                   "and tturt.RunSpec.load; a missing key keeps its default.")


def read_run_file(path) -> tuple[dict | None, Any]:
    """The one reader of every `--scenario FILE` (simulate, sweep, map, sil, RunSpec.load,
    tturt.simulate(scenario=FILE)): (its run specification's fields, None) for what
    `tturt simulate --json` wrote or a run specification of tturt 0.1, (None, the
    _core.Scenario) for a scenario file (YAML or JSON) or tturt sil's report (its spec). ValueError naming the file; an
    empty scenario file gives an InputWarning (it is the defaults)."""
    path = Path(path)
    text = read_file_text(path, "scenario file")
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply to be a scenario or run document") from None
    if isinstance(data, dict) and data.get("kind") == SIL_REPORT_KIND:  # tturt sil --json: its spec
        if not isinstance(data.get("spec"), dict):
            raise ValueError(f"{path}: a tturt sil report without its spec (the run as a scenario)")
        return None, _core.load_scenario(json.dumps(data["spec"]), f"{path} (spec)", SEARCH_DIRS,
                                         str(path.parent))
    if isinstance(data, dict) and data.get("kind") == SIMULATE_REPORT_KIND:  # tturt simulate --json: its spec
        data = {k: v for k, v in data.items() if k not in _REPORT_KEYS}
    if isinstance(data, dict) and (data.get("kind") == "tturt.RunSpec" or isinstance(data.get("controller"), str)
                                   or set(data) - _SCENARIO_KEYS):
        if data.get("schema_version", SCHEMA_VERSION) != SCHEMA_VERSION:
            raise ValueError(f"{path}: schema_version {data['schema_version']!r} is not {SCHEMA_VERSION}")
        return data, None
    if is_empty_document(text):
        import warnings

        warnings.warn(f"{path}: an empty scenario: the defaults", InputWarning, stacklevel=3)
    return None, _core.load_scenario(text, str(path), SEARCH_DIRS, str(path.parent))


def load_scenario_file(path) -> Any:
    """The whole run a scenario file (or a simulate report, a tturt 0.1 run spec) describes,
    as a _core.Scenario: what simulate and sweep run, map and sil take as their base."""
    data, scenario = read_run_file(path)
    return RunSpec.from_dict(data, str(Path(path))).scenario_of() if data is not None else scenario


def _vehicle_value(vehicle: Any) -> Any:
    """What a spec holds of a vehicle: a shipped one's name, else its complete mapping
    (a spec never depends on a file that may change)."""
    if vehicle is None or isinstance(vehicle, str) and vehicle in VEHICLES:
        return vehicle
    if isinstance(vehicle, dict) and set(vehicle) == set(_core.VehicleParams().to_dict()):
        return vehicle
    return _frozen(load_vehicle(vehicle).to_dict())


def _complete_scenario(scenario: Any) -> dict | None:
    """A scenario (file, mapping or _core.Scenario) as its complete, frozen mapping."""
    if scenario is None or isinstance(scenario, dict) and set(scenario) == _SCENARIO_KEYS and all(
            isinstance(scenario[k], dict) for k in ("plant", "controller", "simulation")):
        return scenario
    return _frozen(simulation.load_scenario(scenario).to_dict())


def _spec_init(original):
    def __init__(self, **kwargs):
        self.__dict__["_given"] = frozenset(kwargs)
        original(self, **kwargs)
    __init__.__doc__ = original.__doc__
    return __init__


RunSpec.__init__ = _spec_init(RunSpec.__init__)  # records the fields given
#: The fields, in simulate's order, and their defaults.
_FIELD_NAMES = tuple(f.name for f in dataclasses.fields(RunSpec))
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(RunSpec)}


# --- batches ------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RunOutcome:
    """One finished run of a batch: its spec, its metrics, and (when asked) the result."""

    spec: RunSpec
    metrics: dict
    wall_time: float  #: s, of the simulation alone
    result: simulation.SimulationResult | None = None

    @property
    def converged(self) -> bool:
        return bool(self.metrics["converged"])


#: run_many's engines: "batched" (the core's SIMD lanes, tturt.run.simulation.simulate_many),
#: "scalar" (one run after another) and "auto" (batched for a chunk of two runs or more).
ENGINES = ("auto", "batched", "scalar")


def _run_chunk(specs: Sequence[RunSpec], keep_results: bool, engine: str = "scalar") -> list:
    """A worker's task (module level, so that it pickles): run each spec. Batched, each
    outcome's wall_time is the batch's shared evenly."""
    if engine == "batched" or engine == "auto" and len(specs) > 1:
        start = time.perf_counter()
        results = simulation.simulate_many([{**spec.kwargs(), "record_every": 1 if keep_results else 0}
                                            for spec in specs])
        share = (time.perf_counter() - start) / len(specs)
        return [RunOutcome(spec, r.metrics(), share, r if keep_results else None) for spec, r in zip(specs, results)]
    out = []
    for spec in specs:
        start = time.perf_counter()
        result = spec.run(record_every=1 if keep_results else 0)
        out.append(RunOutcome(spec, result.metrics(), time.perf_counter() - start, result if keep_results else None))
    return out


def _executor_kind(executor) -> str:
    module = type(executor).__module__
    if module.startswith("distributed"):
        return "dask"
    if isinstance(executor, cf.Executor):
        return "futures"
    raise ValueError(f"executor must be 'threads', 'processes', a concurrent.futures executor or a "
                     f"dask.distributed Client, got {executor!r}")


class ResultStore:
    """The output folder of a batch: runs.jsonl, one JSON line per finished run, written
    as runs finish; a rerun with the same folder and specs takes them from there.
    A folder holding runs that are not among the specs belongs to another study: refused
    unless force (then its records are set aside, not deleted)."""

    NAME = "runs.jsonl"

    def __init__(self, folder, specs: Sequence[RunSpec], force: bool = False):
        self.folder = check_output_folder(folder)
        self.path = self.folder / self.NAME
        wanted = {spec.key() for spec in specs}
        self.done: dict[str, RunOutcome] = {}
        if self.path.exists():
            records = self._read()
            foreign = [r for r in records if r["key"] not in wanted]
            if foreign and not force:
                raise ValueError(f"{self.folder} holds {len(foreign)} runs of another study; "
                                 "use another folder, or force to start over")
            if foreign:
                self.path.rename(self.path.with_suffix(f".jsonl.{int(time.time())}.old"))
            else:
                for r in records:
                    try:
                        spec = RunSpec.from_dict(r["spec"], str(self.path))
                    except (TypeError, KeyError) as exc:
                        raise ValueError(f"{self.path}: the run {r['key']}: not a run spec ({exc})") from None
                    self.done[r["key"]] = RunOutcome(spec, from_json(r["metrics"]), r["wall_time_s"])
        try:
            self._file = open(self.path, "a")
        except OSError as exc:
            raise ValueError(f"cannot write {self.path}: {exc.strerror or exc}") from None

    @staticmethod
    def digest(record: dict) -> str:
        """The record's digest: SHA-256 of its key, spec and metrics as canonical JSON (a
        record changed or damaged since it was written no longer matches)."""
        import hashlib

        body = json.dumps([record["key"], record["spec"], record["metrics"]], sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(body.encode()).hexdigest()[:32]

    def _read(self) -> list:
        records = []
        lines = read_text(self.path, MAX_RUNS_BYTES, "runs.jsonl file").splitlines()
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                if not (isinstance(record, dict) and isinstance(record["key"], str) and isinstance(record["spec"], dict)
                        and isinstance(record["metrics"], dict) and isinstance(record["wall_time_s"], (int, float))):
                    raise TypeError
            except (json.JSONDecodeError, RecursionError, KeyError, TypeError):
                if number == len(lines):  # the last line, cut by an interruption: drop it, run it again
                    with open(self.path, "w") as f:
                        f.writelines(line + "\n" for line in lines[:-1])
                    break
                raise ValueError(f"{self.path}:{number}: not a run record") from None
            if "digest" in record and record["digest"] != self.digest(record):  # records of 0.3.0 have none
                raise ValueError(f"{self.path}:{number}: a run record changed or damaged since it was written "
                                 "(its digest does not match); remove the line to run it again")
            records.append(record)
        return records

    def add(self, outcome: RunOutcome) -> None:
        record = {"schema_version": SCHEMA_VERSION, "key": outcome.spec.key(), "spec": outcome.spec.to_dict(),
                  "metrics": to_json(outcome.metrics), "wall_time_s": outcome.wall_time}
        record["digest"] = self.digest(record)
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def run_many(
    specs: Iterable[RunSpec],
    *,
    workers: int | None = None,
    executor: Any = None,
    out=None,
    force: bool = False,
    keep_results: bool = False,
    progress: bool | Callable[[int, int], None] = False,
    chunk_size: int | None = None,
    engine: str = "auto",
) -> list[RunOutcome]:
    """Runs every spec; returns their outcomes in the order of the specs.

    executor: None or "threads" (default: a thread pool of `workers`, the core releases
    the GIL), "processes" (a process pool), any concurrent.futures executor, or a
    dask.distributed Client (`tturt.run_many(specs, executor=Client("tcp://host:8786"))`).
    The results are identical whatever runs them. out: a folder where runs.jsonl keeps
    every finished run as it finishes; a rerun with the same folder resumes. force: start
    over in a folder of another study. keep_results: also keep each SimulationResult (the
    trajectories: memory grows with the batch). progress: True for a tqdm bar on stderr,
    or a callable(done, total). engine: "auto" (default: the batched engine for every
    chunk of two runs or more), "batched" (the core's SIMD lanes, each run identical to
    its scalar run) or "scalar" (one run after another).
    """
    specs = list(specs)
    for i, spec in enumerate(specs):
        if not isinstance(spec, RunSpec):
            raise ValueError(f"specs[{i}] must be a tturt.RunSpec, got {type(spec).__name__}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    workers = workers or os.cpu_count() or 1
    store = ResultStore(out, specs, force) if out is not None else None
    done: dict[str, RunOutcome] = dict(store.done) if store else {}
    keys = [spec.key() for spec in specs]
    todo = list({key: spec for key, spec in zip(keys, specs) if key not in done}.values())  # each distinct one once

    bar = None
    if progress is True:
        from tqdm import tqdm
        import sys

        bar = tqdm(total=len(specs), initial=len(specs) - len(todo), unit="run", file=sys.stderr)
    report = progress if callable(progress) else None

    def finished(outcomes: list) -> None:
        for outcome in outcomes:
            done[outcome.spec.key()] = outcome
            if store:
                store.add(outcome)
        if bar is not None:
            bar.update(len(outcomes))
        if report is not None:
            report(len(done), len(specs))

    # Chunks keep the per-task overhead small against ~10 ms runs, yet small enough to
    # spread over the workers and to save progress often.
    size = chunk_size or max(1, min(64, len(todo) // (workers * 8) or 1))
    if engine != "scalar" and not chunk_size:  # lanes to fill: up to 64 runs a chunk, the work split evenly
        size = max(size, min(64, -(-len(todo) // workers)))
    chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
    try:
        if chunks:
            _run_chunks(executor, workers, chunks, keep_results, engine, finished)
    finally:
        if bar is not None:
            bar.close()
        if store:
            store.close()
    return [done[key] for key in keys]


def _run_chunks(executor: Any, workers: int, chunks: list, keep_results: bool, engine: str,
                finished: Callable[[list], None]) -> None:
    """Each chunk as one task of `executor` (run_many's), `finished(outcomes)` as each
    ends; on any exception (Ctrl-C) the tasks not started are cancelled. A pool made here
    is shut down here."""
    own = executor is None or executor in ("threads", "processes")
    if executor is None or executor == "threads":
        pool = cf.ThreadPoolExecutor(max_workers=workers)
    elif executor == "processes":
        pool = cf.ProcessPoolExecutor(max_workers=workers)
    else:
        pool = executor
    kind = _executor_kind(pool)
    try:
        if kind == "dask":
            from distributed import as_completed as dask_completed

            futures = [pool.submit(_run_chunk, chunk, keep_results, engine, pure=False) for chunk in chunks]
            for future in dask_completed(futures):
                finished(future.result())
            return
        futures = [pool.submit(_run_chunk, chunk, keep_results, engine) for chunk in chunks]
        try:
            for future in cf.as_completed(futures):
                finished(future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    finally:
        if own:
            pool.shutdown(wait=True, cancel_futures=True)


def connect(scheduler: str, timeout: float = 10.0):
    """A dask.distributed Client of the scheduler at `scheduler` ("tcp://host:8786"), or a
    ValueError within `timeout` seconds when none answers there (or Dask is missing)."""
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("a Dask scheduler needs the distributed extra: pip install \".[distributed]\"") from None
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise ValueError(f"scheduler must be an address such as tcp://HOST:8786, got {scheduler!r}")
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"no Dask scheduler answered at {scheduler} within {timeout:g} s ({exc})") from None


simulation.SPEC_LAYER = simulation.SpecLayer(
    checked_spec=RunSpec.checked, named_scenario=lambda name: RunSpec.from_scenario(name).scenario_of(),
    scenario_file=load_scenario_file)
