"""The stability map: convergence over tilting durations x seeded random starts, per
controller and switching policy; its settings, runs, statistics, files and figures (the
command, `tturt map`, is tturt.cli.map).

    tturt map --starts 50 --gains tuned --out map
    python -c "from tturt import stability_map as m; print(m.run_map(m.MapSettings(starts=4)).cells[0])"

The grid: every (controller, switching policy, tilting duration) cell runs the same N
seeded random starts (positions uniform within +-position m, angles within +-angle deg,
at rest, to the paper's set point), optionally with a per-start model error (uniform
per-DOF factors in [1 - size, 1 + size] on the plant's M and D), a constant current and
seeded sensor noise. The runs go through `tturt.run_many` with the output folder as its
store (DIR/runs.jsonl), so an interrupted map resumes where it stopped and a folder of
another study is refused unless forced.

Files written to DIR:

- `map.json`: `schema_version`, `kind` ("tturt.map"), `tturt_version`, `settings`,
  `definitions`, `error_bins` (edges of the initial-error bins), `starts` (one record per
  start: index, eta0, initial max dimensionless error, bin, model error, noise seed),
  `cells` (one per (controller, switching_policy, tilt_duration), see CELL_KEYS; each
  lists the `keys` of its runs in start order), `specs` (run key -> the run's full
  tturt.RunSpec dict, `RunSpec.from_dict(specs[key]).run()` reruns it exactly) and
  `metrics` (run key -> its metrics). Non-finite numbers (the error norm of a diverged
  run, a quantile reaching one) are written as the string "inf", as in runs.jsonl.
  Identical maps give byte-identical files: no time, date, folder or worker count in it.
- `map.csv`: the cells, one row each (inf written as "inf").
- `timing.json`: wall-clock times (the only file that differs between identical maps).
- `convergence.png`, `heatmap_<controller>_<policy>.png`, `spread.png`.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..run import simulation
from ..files.text import read_json
from ..model.checks import as_duration, as_seed, as_vector, choice
from ..model.library import PRESET_GAINS, check_preset_gains, load_gains, load_preset, load_vehicle, make_gains
from ..files.export import csv_writer
from ..run.runs import RunSpec, check_output_folder, from_json, load_scenario_file, run_many, to_json
from ..model.scenarios import SCENARIOS
from ..model.library import GAIN_SETS
from ..model.names import CONTROLLERS, LAW_DISPLAY, SWITCHING_POLICIES
from ..run.simulation import CONVERGENCE_WINDOW
from ..model.water import water_of

#: Version of map.json's layout.
SCHEMA_VERSION = 1
DEFAULT_DURATIONS = (0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5)
DEFAULT_CONTROLLERS = ("pdsmc",)
DEFAULT_POLICIES = ("paper", "rate-gate", "predictive")
#: The model errors of a map with seed S are drawn with seed S + this (as tools/study_policies.py).
MODEL_ERROR_SEED_OFFSET = 1000
#: Number of initial-error bins of the heatmaps (equal counts of starts; fewer with fewer starts).
ERROR_BINS = 4
#: Keys of every cell record, in this order (also map.csv's columns).
CELL_KEYS = ("controller", "switching_policy", "gains", "tilt_duration", "runs", "converged_runs",
             "diverged_runs", "convergence_rate", "p10_error_norm", "median_error_norm", "p90_error_norm",
             "median_final_max_dimless", "mean_switches", "convergence_by_error_bin", "median_offset_cm",
             "median_offset_deg")
#: Maximum tilt of a start, degrees (85 deg pitch is where the model stops, see README).
MAX_START_ANGLE_DEG = 85.0
PNG_DPI = 110


# --- settings -----------------------------------------------------------------------

def _names(what: str, one: str, values: Sequence[str], options) -> tuple:
    if isinstance(values, str):
        values = [values]
    values = tuple(dict.fromkeys(values))
    if not values:
        raise ValueError(f"{what}: give at least one (choose from {', '.join(options)})")
    for value in values:
        choice(one, value, options)
    return values


def _finite(name: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


@dataclasses.dataclass(frozen=True)
class MapSettings:
    """What a stability map is: everything that decides its runs (and nothing about
    where or how fast it runs). Angles in DEGREES; `checked()` validates and normalises."""

    controllers: tuple = DEFAULT_CONTROLLERS
    switching_policies: tuple = DEFAULT_POLICIES
    durations: tuple = DEFAULT_DURATIONS  #: T_tilt, s
    starts: int = 50
    seed: int = 1
    t_end: float = 60.0  #: s per run
    position: float = 0.5  #: m: start positions uniform within +-position
    angle: float = 30.0  #: DEGREES: start roll, pitch, yaw uniform within +-angle
    model_error: float = 0.0  #: size: per-DOF factors uniform in [1 - size, 1 + size] on M and D
    current: tuple | None = None  #: constant earth-frame current (N, E, D), m/s
    eta_noise: tuple | None = None  #: sensor noise std on eta: (position m, angle DEGREES)
    #: "table1", "tuned" or a gains JSON file; None: the preset's with a preset, else "table1"
    gains: str | None = None
    #: a scenario file: the base of every run (its set point, vehicle, plant, controller);
    #: None: the paper's simulation scenario's set point over simulate's defaults
    scenario: str | None = None
    vehicle: str | None = None  #: a shipped vehicle's name or a vehicle file; None: the scenario's
    #: tturt.model.water's conditions, drawn per start from its noise seed ("realistic": real water)
    water: str = "still"
    preset: str | None = None  #: a controller preset under every cell (the cells' policy axis over it)

    def checked(self) -> "MapSettings":
        """The same settings, validated (ValueError naming the setting), names deduplicated,
        durations rounded to the microsecond and sorted."""
        controllers = _names("controllers", "controller", self.controllers, CONTROLLERS)
        policies = _names("switching_policies", "switching_policy", self.switching_policies, SWITCHING_POLICIES)
        durations = sorted(dict.fromkeys(round(as_duration("tilt duration", d), 6) + 0.0
                                         for d in self.durations))
        if not durations:
            raise ValueError("durations: give at least one tilting duration")
        starts = self.starts
        if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
            raise ValueError(f"starts must be a whole number >= 1, got {starts!r}")
        seed = as_seed(self.seed)
        if seed + MODEL_ERROR_SEED_OFFSET >= 2**64:
            raise ValueError(f"seed must be below 2**64 - {MODEL_ERROR_SEED_OFFSET}, got {seed}")
        t_end = as_duration("t_end", self.t_end, positive=True)
        position = _finite("position", self.position)
        if position < 0:
            raise ValueError(f"position must be >= 0 m, got {self.position!r}")
        angle = _finite("angle", self.angle)
        if not 0 <= angle < MAX_START_ANGLE_DEG:
            raise ValueError(f"angle must be in [0, {MAX_START_ANGLE_DEG:g}) degrees, got {self.angle!r}")
        size = _finite("model error", self.model_error)
        if not 0 <= size < 1:
            raise ValueError(f"model error must be >= 0 and < 1 (the factors 1 - size .. 1 + size "
                             f"must stay > 0), got {self.model_error!r}")
        current = None
        if self.current is not None:
            current = tuple(float(v) for v in as_vector("current", self.current, 3))
        noise = None
        if self.eta_noise is not None:
            values = tuple(self.eta_noise) if not isinstance(self.eta_noise, (int, float)) else (self.eta_noise,)
            if len(values) != 2:
                raise ValueError(f"eta noise must be two numbers: position std (m) and angle std (degrees), "
                                 f"got {self.eta_noise!r}")
            noise = tuple(_finite("eta noise", v) for v in values)
            if min(noise) < 0:
                raise ValueError(f"eta noise must be >= 0, got {list(self.eta_noise)}")
            if max(noise) == 0:
                noise = None
        gains = self.gains
        if gains is None:
            gains = PRESET_GAINS if self.preset is not None else "table1"
        if not isinstance(gains, str) or not gains:
            raise ValueError(f"gains must be 'table1', 'tuned' or a gains JSON file, got {gains!r}")
        if gains == SCENARIO_GAINS:
            if self.scenario is None:
                raise ValueError(f"gains {SCENARIO_GAINS!r} takes the scenario's: give a scenario too")
        elif gains == PRESET_GAINS:
            check_preset_gains(gains, self.preset)
        else:
            make_gains(_gains_value(gains))  # a file that cannot be read, a bad key
        if self.scenario is not None:
            load_scenario_file(self.scenario)  # a readable, valid file, or a ValueError naming it
        if self.vehicle is not None:
            load_vehicle(self.vehicle)
        water_of(self.water)
        if self.preset is not None:
            load_preset(self.preset)
        return dataclasses.replace(self, controllers=controllers, switching_policies=policies,
                                   durations=tuple(durations), starts=int(starts), seed=seed, t_end=t_end,
                                   position=position, angle=angle, model_error=size, current=current,
                                   eta_noise=noise, gains=gains)

    def to_dict(self) -> dict:
        s = self
        return {"controllers": list(s.controllers), "switching_policies": list(s.switching_policies),
                "gains": s.gains, "tilt_durations": list(s.durations), "starts": s.starts, "seed": s.seed,
                "t_end": s.t_end, "position_m": s.position, "angle_deg": s.angle,
                "model_error": s.model_error,
                "model_error_seed": s.seed + MODEL_ERROR_SEED_OFFSET if s.model_error > 0 else None,
                "current": None if s.current is None else list(s.current),
                "eta_noise": None if s.eta_noise is None else {"position_m": s.eta_noise[0],
                                                                "angle_deg": s.eta_noise[1]},
                "eta_d": list(_eta_d(s)), "error_bins": min(ERROR_BINS, s.starts),
                "scenario": s.scenario, "vehicle": s.vehicle, "water": s.water, "preset": s.preset}


def _eta_d(settings: MapSettings) -> tuple:
    """The set point of every run: the scenario file's, or the paper's simulation one."""
    if settings.scenario is None:
        return tuple(SCENARIOS["simulation"].eta_d)
    return tuple(float(v) for v in load_scenario_file(settings.scenario).eta_d)


#: MapSettings.gains of a map whose runs keep their scenario file's gains (PRESET_GAINS:
#: their preset's, the default with a preset).
SCENARIO_GAINS = "scenario"


def _gains_value(gains: str):
    """What the specs carry: the names of the shipped sets, a file's contents (so that
    a spec holds the gains it ran with, whatever becomes of the file)."""
    return gains if gains in GAIN_SETS else load_gains(gains)


def noise_seed(seed: int, start: int) -> int:
    """The sensor-noise seed of start `start` of a map seeded `seed` (the same in every cell)."""
    return int(np.random.SeedSequence([seed, 2, start]).generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclasses.dataclass(frozen=True)
class Start:
    index: int
    eta0: tuple  #: m, rad
    model_error: dict | None
    noise_seed: int | None
    initial_max_dimless: float
    error_bin: int

    def record(self) -> dict:
        return {"index": self.index, "eta0": list(self.eta0), "initial_max_dimless": self.initial_max_dimless,
                "error_bin": self.error_bin, "model_error": self.model_error, "noise_seed": self.noise_seed}


def make_starts(settings: MapSettings) -> tuple[list[Start], list[float]]:
    """The map's starts and the edges of its initial-error bins (equal counts of starts)."""
    s = settings
    poses = simulation.random_starts(s.starts, s.seed, position=s.position, angle=math.radians(s.angle))
    errors = (simulation.random_model_errors(s.starts, s.seed + MODEL_ERROR_SEED_OFFSET, s.model_error)
              if s.model_error > 0 else [None] * s.starts)
    eta_d = SCENARIOS["simulation"].eta_d
    initial = simulation.dimensionless_errors(np.array(poses), eta_d).max(axis=1)
    bins = min(ERROR_BINS, s.starts)
    edges = [float(e) for e in np.quantile(initial, np.linspace(0.0, 1.0, bins + 1))]
    index = np.clip(np.searchsorted(edges[1:-1], initial, side="right"), 0, bins - 1)
    starts = [Start(i, tuple(float(v) for v in pose), errors[i],
                    noise_seed(s.seed, i) if s.eta_noise or s.water != "still" else None, float(initial[i]),
                    int(index[i]))
              for i, pose in enumerate(poses)]
    return starts, edges


def make_specs(settings: MapSettings, starts: Sequence[Start]) -> dict[tuple, list[RunSpec]]:
    """(controller, policy, duration) -> the cell's specs in start order. The first spec
    of each cell and each start's first spec are checked in full; the rest combine
    checked values (RunSpec.checked, which saves ~0.4 ms per spec on big maps)."""
    s = settings
    common = {"eta_d": _eta_d(s), "t_end": s.t_end}
    if s.gains not in (SCENARIO_GAINS, PRESET_GAINS):
        common["gains"] = _gains_value(s.gains)
    if s.scenario is not None:  # loaded once: every spec holds the same complete mapping
        common["scenario"] = RunSpec(scenario=load_scenario_file(s.scenario)).scenario
    if s.vehicle is not None:  # by content (a file may change), a shipped one by name
        common["vehicle"] = RunSpec(vehicle=s.vehicle).vehicle
    if s.water != "still":  # each start draws its conditions from its noise seed
        common["water"] = s.water
    if s.preset is not None:
        common["preset"] = s.preset
    if s.current is not None:
        common["current"] = s.current
    if s.eta_noise is not None:
        position, angle = s.eta_noise
        common["eta_noise_std"] = (position,) * 3 + (math.radians(angle),) * 3
    cells: dict[tuple, list[RunSpec]] = {}
    first_cell = True
    for controller in s.controllers:
        for policy in s.switching_policies:
            for duration in s.durations:
                specs = []
                for start in starts:
                    kwargs = dict(common, eta0=start.eta0, controller=controller, switching_policy=policy,
                                  tilt_duration=duration)
                    if start.model_error is not None:
                        kwargs["model_error"] = start.model_error
                    if start.noise_seed is not None:
                        kwargs["seed"] = start.noise_seed
                    full = first_cell or not specs
                    specs.append(RunSpec(**kwargs) if full else RunSpec.checked(kwargs))
                cells[(controller, policy, duration)] = specs
                first_cell = False
    return cells


# --- statistics ---------------------------------------------------------------------

def quantile(values: Sequence[float], q: float) -> float:
    """numpy's default (linear) quantile, with inf allowed: NaN and inf count as inf, and
    a quantile that interpolates towards an inf is inf."""
    v = sorted(float(x) if math.isfinite(x) else math.inf for x in values)
    if not v:
        return math.nan
    position = q * (len(v) - 1)
    lo = math.floor(position)
    hi = min(lo + 1, len(v) - 1)
    fraction = position - lo
    if fraction == 0.0 or v[lo] == v[hi]:
        return v[lo]
    if math.isinf(v[hi]):
        return math.inf
    return float(np.quantile(v[lo:hi + 1], fraction))


def _converged(metrics: dict) -> bool:
    return bool(metrics["converged"]) and math.isfinite(metrics["mean_error_norm"])


def cell_record(controller: str, policy: str, gains: str, duration: float, runs: Sequence[dict],
                starts: Sequence[Start], bins: int) -> dict:
    """A cell's statistics from its runs' metrics (in start order)."""
    norms = [m["mean_error_norm"] for m in runs]
    converged = [_converged(m) for m in runs]
    by_bin = []
    for b in range(bins):
        members = [c for c, start in zip(converged, starts) if start.error_bin == b]
        by_bin.append(sum(members) / len(members) if members else None)
    return {
        "controller": controller, "switching_policy": policy, "gains": gains, "tilt_duration": duration,
        "runs": len(runs), "converged_runs": sum(converged), "diverged_runs": sum(bool(m["diverged"]) for m in runs),
        "convergence_rate": sum(converged) / len(runs),
        "p10_error_norm": quantile(norms, 0.1), "median_error_norm": quantile(norms, 0.5),
        "p90_error_norm": quantile(norms, 0.9),
        "median_final_max_dimless": quantile([m["final_max_dimless"] for m in runs], 0.5),
        "mean_switches": float(np.mean([m["switches"] for m in runs])),
        "convergence_by_error_bin": by_bin,
        **median_offsets([m for m, c in zip(runs, converged) if c]),
    }


def median_offsets(runs: Sequence[dict]) -> dict:
    """median_offset_cm (x, y, z) and median_offset_deg (roll, pitch, yaw): the median per
    DOF of the runs' steady offsets (None without a run that has one: runs stored before
    tturt recorded them have none)."""
    offsets = np.array([m["steady_offset"] for m in runs if m.get("steady_offset") is not None]).reshape(-1, 6)
    if not len(offsets):
        return {"median_offset_cm": None, "median_offset_deg": None}
    median = np.median(offsets, axis=0)
    return {"median_offset_cm": [float(v) for v in 100.0 * median[:3]],
            "median_offset_deg": [float(v) for v in np.degrees(median[3:])]}


DEFINITIONS = {
    "converged": f"every dimensionless error |e_i| / ref_i < 1 over the last {CONVERGENCE_WINDOW:g} s of the run; "
                 "a diverged run (non-finite error norm) never converges",
    "error_norm": "mean_error_norm: the mean over all ticks of the 2-norm of the six dimensionless errors "
                  "(the paper's Fig 9 measure); inf for a diverged run",
    "quantiles": "p10/median/p90: numpy's default linear interpolation between order statistics, inf "
                 "included; a quantile that interpolates towards an inf is inf",
    "non_finite": "written as the string \"inf\" (as in runs.jsonl)",
    "error_bins": "starts binned by their initial max dimensionless error into equal-count bins; "
                  "cells' convergence_by_error_bin follows error_bins (null for an empty bin)",
    "model_error": "start i's model error: random_model_errors(starts, model_error_seed, model_error)[i], "
                   "the same in every cell",
    "noise_seed": "start i's sensor-noise seed (stability_map.noise_seed(seed, i)), the same in every cell",
    "offsets": "median_offset_cm / median_offset_deg: per DOF (x, y, z / roll, pitch, yaw), the median over the "
               "cell's converged runs of |mean e_i| over the last 10 s (the runs' steady_offset); null "
               "without a converged run",
}


@dataclasses.dataclass
class MapResult:
    document: dict  #: map.json's content (inf as float)
    outcomes: list  #: every RunOutcome, cell by cell, in start order
    timing: dict  #: wall-clock times (timing.json)

    @property
    def cells(self) -> list[dict]:
        return self.document["cells"]


def run_map(settings: MapSettings, out=None, *, workers: int | None = None, executor: Any = None,
            force: bool = False, progress: bool | Callable[[int, int], None] = False,
            engine: str = "auto") -> MapResult:
    """Runs the map `settings` describes (through tturt.run_many; with `out`, resumable
    from out/runs.jsonl) and computes its cells. Writes nothing but runs.jsonl: see
    write_outputs. engine: run_many's."""
    clock = time.perf_counter()
    settings = settings.checked()
    if out is not None:
        check_output_folder(out)
    starts, edges = make_starts(settings)
    cells = make_specs(settings, starts)
    specs = [spec for cell in cells.values() for spec in cell]
    all_keys = [spec.key() for spec in specs]
    built = time.perf_counter()
    before = _stored_keys(out, set(all_keys)) if out is not None else set()
    try:
        outcomes = run_many(specs, workers=workers, executor=executor, out=out, force=force, progress=progress,
                            engine=engine)
    except ValueError as exc:
        if "another study" in str(exc):
            raise ValueError(f"{str(exc).split(';')[0]}; use another --out folder, or --force to start over "
                             "(its runs are then set aside as runs.jsonl.<time>.old)") from None
        raise
    ran = time.perf_counter()
    bins = len(edges) - 1
    metrics, spec_dicts, records = {}, {}, []
    position = 0
    for (controller, policy, duration), cell_specs in cells.items():
        cell_outcomes = outcomes[position:position + len(cell_specs)]
        position += len(cell_specs)
        keys = all_keys[position - len(cell_specs):position]
        for key, spec, outcome in zip(keys, cell_specs, cell_outcomes):
            spec_dicts[key] = spec.to_dict()
            metrics[key] = outcome.metrics
        record = cell_record(controller, policy, settings.gains, duration, [o.metrics for o in cell_outcomes],
                             starts, bins)
        record["keys"] = keys
        records.append(record)
    from .._version import __version__

    document = {
        "schema_version": SCHEMA_VERSION, "kind": "tturt.map", "tturt_version": __version__,
        "settings": settings.to_dict(), "definitions": DEFINITIONS,
        "error_bins": edges, "starts": [start.record() for start in starts],
        "cells": records, "specs": spec_dicts, "metrics": metrics,
    }
    fresh = {key: outcome for key, outcome in zip(all_keys, outcomes) if key not in before}
    timing = {
        "runs": len(specs), "distinct_runs": len(spec_dicts), "ran": len(fresh),
        "resumed": len(spec_dicts) - len(fresh),
        "workers": workers or os.cpu_count() or 1,
        "executor": "threads" if executor is None else (executor if isinstance(executor, str) else "dask"),
        "build_specs_s": built - clock, "run_many_s": ran - built, "statistics_s": time.perf_counter() - ran,
        "sum_run_wall_s": sum(o.wall_time for o in fresh.values()),
    }
    return MapResult(document, outcomes, timing)


_KEY = re.compile(r'"key": "([0-9a-f]+)"')


def _stored_keys(out, wanted: set) -> set:
    """The keys of `wanted` that out/runs.jsonl already holds (for timing.json's count of
    resumed runs; run_many itself decides what to run). Empty when the folder holds runs
    of another study (refused, or set aside with force)."""
    path = Path(out) / "runs.jsonl"
    if not path.is_file():
        return set()
    keys = set()
    with open(path) as f:
        for line in f:
            match = _KEY.search(line)
            if match and line.rstrip().endswith("}"):  # not a line cut by an interruption
                keys.add(match.group(1))
    return keys if keys <= wanted else set()


def dumps(document: dict) -> str:
    """map.json's text: deterministic (insertion order, repr floats), inf as "inf"."""
    return json.dumps(to_json(document), indent=1, allow_nan=False) + "\n"


def load(path) -> dict:
    """A map.json back as a document (inf as float)."""
    path = Path(path)
    document = read_json(path)
    if not isinstance(document, dict) or document.get("kind") != "tturt.map":
        raise ValueError(f"{path}: not a tturt map (map.json)")
    if document.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(f"{path}: schema_version {document.get('schema_version')!r} is not {SCHEMA_VERSION}")
    return from_json(document)


def write_outputs(out, result: MapResult, figures: bool = True) -> list[Path]:
    """map.json, map.csv, the figures and timing.json (last, with the time of the rest)."""
    folder = check_output_folder(out)
    start = time.perf_counter()
    written = [folder / "map.json", folder / "map.csv"]
    written[0].write_text(dumps(result.document))
    with open(written[1], "w", newline="") as f:
        writer = csv_writer(f)
        writer.writerow(CELL_KEYS)
        for cell in result.cells:
            row = []
            for key in CELL_KEYS:
                value = cell[key]
                if isinstance(value, list):  # the error bins, the offsets per DOF
                    value = " ".join("" if v is None else repr(v) for v in value)
                row.append(to_json(value))
            writer.writerow(row)
    result.timing["write_data_s"] = time.perf_counter() - start
    if figures:
        start = time.perf_counter()
        for name, fig in make_figures(result.document).items():
            fig.savefig(folder / name, dpi=PNG_DPI)
            written.append(folder / name)
        result.timing["figures_s"] = time.perf_counter() - start
    written.append(folder / "timing.json")
    written[-1].write_text(json.dumps(result.timing, indent=1) + "\n")
    return written


# --- figures ------------------------------------------------------------------------

def _gains_label(gains: str) -> str:
    return {"table1": "Table 1", "tuned": "tuned", PRESET_GAINS: "the preset's"}.get(gains, Path(gains).stem)


def _variant_label(controller: str, policy: str, gains: str | None = None) -> str:
    law = LAW_DISPLAY.get(controller, controller)
    label = f"{law}, {policy}" + ("'s rule" if policy == "paper" else "")
    return label if not gains else f"{label} ({_gains_label(gains)} gains)"


def _subtitle(document: dict) -> str:
    s = document["settings"]
    parts = [f"{s['starts']} random starts (seed {s['seed']}: +-{s['position_m']:g} m, +-{s['angle_deg']:g} deg, "
             f"at rest)", f"{_gains_label(s['gains'])} gains"]
    if s["model_error"]:
        parts.append(f"model error +-{s['model_error'] * 100:g} %")
    if s["current"]:
        parts.append("current " + ", ".join(f"{v:g}" for v in s["current"]) + " m/s")
    if s["eta_noise"]:
        parts.append(f"noise {s['eta_noise']['position_m']:g} m, {s['eta_noise']['angle_deg']:g} deg")
    if s.get("water", "still") != "still":
        parts.append(f"{s['water']} water")
    if s.get("preset"):
        parts.append(f"preset {s['preset']}")
    parts.append(f"{s['t_end']:g} s runs")
    return ", ".join(parts)


def _variants(document: dict) -> list[tuple]:
    return list(dict.fromkeys((c["controller"], c["switching_policy"]) for c in document["cells"]))


def convergence_figure(document: dict):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.8))
    ax = fig.subplots()
    styles = ("o-", "s--", "^-", "v:", "D-.", "P-", "X--")
    for k, variant in enumerate(_variants(document)):
        cells = sorted((c for c in document["cells"] if (c["controller"], c["switching_policy"]) == variant),
                       key=lambda c: c["tilt_duration"])
        ax.plot([c["tilt_duration"] for c in cells], [100.0 * c["convergence_rate"] for c in cells],
                styles[k % len(styles)], label=_variant_label(*variant), alpha=0.85)
    ax.set_xlabel("tilting duration T_tilt [s]")
    ax.set_ylabel("runs converged [%]")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title("Convergence rate against tilting duration", fontsize=11)
    fig.suptitle(_subtitle(document), fontsize=8, y=0.02, va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def heatmap_figure(document: dict, controller: str, policy: str):
    from matplotlib.figure import Figure

    cells = sorted((c for c in document["cells"] if c["controller"] == controller and c["switching_policy"] == policy),
                   key=lambda c: c["tilt_duration"])
    edges = document["error_bins"]
    bins = len(edges) - 1
    counts = [sum(1 for s in document["starts"] if s["error_bin"] == b) for b in range(bins)]
    grid = np.array([[np.nan if c["convergence_by_error_bin"][b] is None else 100.0 * c["convergence_by_error_bin"][b]
                      for c in cells] for b in range(bins)])
    fig = Figure(figsize=(1.6 + 0.75 * len(cells), 1.8 + 0.55 * bins))
    ax = fig.subplots()
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0.0, vmax=100.0)
    for b in range(bins):
        for j in range(len(cells)):
            if np.isfinite(grid[b, j]):
                ax.text(j, b, f"{grid[b, j]:.0f}", ha="center", va="center", fontsize=8,
                        color="black" if 25 < grid[b, j] < 85 else "white")
    ax.set_xticks(range(len(cells)), [f"{c['tilt_duration']:g}" for c in cells])
    ax.set_yticks(range(bins), [f"{edges[b]:.1f}-{edges[b + 1]:.1f} (n={counts[b]})" for b in range(bins)])
    ax.set_xlabel("tilting duration T_tilt [s]")
    ax.set_ylabel("initial max |e_i| / ref_i")
    fig.colorbar(image, ax=ax, label="converged [%]")
    ax.set_title(f"{_variant_label(controller, policy, document['settings']['gains'])}: converged [%]", fontsize=10)
    fig.tight_layout()
    return fig


def spread_figure(document: dict):
    """Per variant: every run's error norm (dots), the p10-p90 band and the median, log scale;
    runs with an infinite norm (diverged) drawn on a ceiling line."""
    from matplotlib.figure import Figure

    variants = _variants(document)
    columns = min(3, len(variants))
    rows = math.ceil(len(variants) / columns)
    fig = Figure(figsize=(4.2 * columns + 0.6, 3.6 * rows + 0.5))
    axes = np.atleast_1d(fig.subplots(rows, columns, sharey=True, squeeze=False)).ravel()
    metrics = document["metrics"]
    finite = [m["mean_error_norm"] for m in metrics.values() if math.isfinite(m["mean_error_norm"])]
    ceiling = 1.6 * max(finite) if finite else 10.0
    floor = 0.8 * min(finite) if finite else 0.1
    any_inf = False
    durations = sorted({c["tilt_duration"] for c in document["cells"]})
    width = 0.3 * (min(np.diff(durations)) if len(durations) > 1 else 1.0)
    for ax, variant in zip(axes, variants):
        cells = sorted((c for c in document["cells"] if (c["controller"], c["switching_policy"]) == variant),
                       key=lambda c: c["tilt_duration"])
        x = np.array([c["tilt_duration"] for c in cells])
        for c in cells:
            norms = np.array([metrics[k]["mean_error_norm"] for k in c["keys"]])
            jitter = width * (np.linspace(-1.0, 1.0, len(norms)) if len(norms) > 1 else np.zeros(1))
            bad = ~np.isfinite(norms)
            any_inf |= bool(bad.any())
            ax.plot(c["tilt_duration"] + jitter[~bad], norms[~bad], ".", color="0.55", ms=2.5, alpha=0.6)
            if bad.any():
                ax.plot(c["tilt_duration"] + jitter[bad], np.full(bad.sum(), ceiling), "x", color="red", ms=4)
        def clip(key):
            return np.array([c[key] if math.isfinite(c[key]) else ceiling for c in cells])
        ax.fill_between(x, clip("p10_error_norm"), clip("p90_error_norm"), alpha=0.25, color="C0", label="p10-p90")
        ax.plot(x, clip("median_error_norm"), "o-", color="C0", ms=4, label="median")
        if any_inf:
            ax.axhline(ceiling, color="red", lw=0.6, ls=":")
        ax.set_yscale("log")
        ax.set_ylim(floor, ceiling * 1.3)
        ax.grid(alpha=0.3, which="both")
        ax.set_title(_variant_label(*variant), fontsize=10)
        ax.set_xlabel("tilting duration T_tilt [s]")
    for ax in axes[len(variants):]:
        ax.set_visible(False)
    for ax in axes[::columns]:
        ax.set_ylabel("mean dimensionless error norm")
    axes[0].plot([], [], ".", color="0.55", label="one run")
    if any_inf:
        axes[0].plot([], [], "x", color="red", label="diverged (inf), drawn on the dotted line")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False)
    fig.text(0.5, 0.01, _subtitle(document), fontsize=8, ha="center", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1 - 0.35 / fig.get_figheight()))
    return fig


def make_figures(document: dict) -> dict:
    """File name -> matplotlib Figure (no pyplot)."""
    figures = {"convergence.png": convergence_figure(document)}
    for controller, policy in _variants(document):
        figures[f"heatmap_{controller}_{policy}.png"] = heatmap_figure(document, controller, policy)
    figures["spread.png"] = spread_figure(document)
    return figures


# --- the command --------------------------------------------------------------------

def format_table(document: dict) -> str:
    """Convergence rate (%) per (controller, policy) per tilting duration."""
    durations = sorted({c["tilt_duration"] for c in document["cells"]})
    rate = {(c["controller"], c["switching_policy"], c["tilt_duration"]): c["convergence_rate"]
            for c in document["cells"]}
    header = ["T_tilt [s]"] + [f"{d:g}" for d in durations]
    rows = [header]
    for controller, policy in _variants(document):
        rows.append([f"{controller}/{policy}"] + [f"{100.0 * rate[(controller, policy, d)]:.0f}%" for d in durations])
    return _aligned(rows)


def _aligned(rows: list) -> str:
    """Rows of text as columns: the first left-aligned, the others right, a rule under the header."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) if i == 0 else cell.rjust(w) for i, (cell, w) in enumerate(zip(r, widths)))
             for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def format_offsets(document: dict) -> str:
    """The converged runs' median steady offset per cell: its largest position DOF (cm)
    and angle DOF (deg), "-" without a converged run."""
    durations = sorted({c["tilt_duration"] for c in document["cells"]})
    cells = {(c["controller"], c["switching_policy"], c["tilt_duration"]): c for c in document["cells"]}

    def text(cell):
        cm, deg = cell.get("median_offset_cm"), cell.get("median_offset_deg")
        return "-" if cm is None or deg is None else f"{max(cm):.1f}/{max(deg):.1f}"

    rows = [["cm/deg"] + [f"{d:g}" for d in durations]]
    rows += [[f"{controller}/{policy}"] + [text(cells[(controller, policy, d)]) for d in durations]
             for controller, policy in _variants(document)]
    return _aligned(rows)
