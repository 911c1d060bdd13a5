"""Closed-loop simulation: the C++ switching controller against the C++ plant.

`simulate` turns keyword options into the core's parameter structs and runs the
whole closed loop in one C++ call (GIL released); this module validates arguments and
wraps what the core returns: the recorded rows (every `record_every`-th tick) and the
metrics the core computed over every tick.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .._ext import _core
from ..files.jsonio import json_text
from ..model.checks import (as_bool, as_duration, as_number, as_seed, as_vector, choice, shortest, shortest_list,
                            thruster_set)
from ..model.library import PRESET_FIELDS, SEARCH_DIRS, load_preset, load_vehicle, make_gains
from ..model.names import CONTROLLERS, SWITCHING_FUNCTIONS, TILT_ALLOCATIONS, make_policy, policy_name
from ..model.water import WATERS, water_of
# The names tturt 0.3 users took from tturt.simulation (they live in tturt.model now).
from ..files.text import is_empty_document, read_file_text, read_json  # noqa: F401,E402
from ..model.checks import InputWarning  # noqa: F401,E402
from ..model.library import GAIN_SETS, PRESETS, PRESETS_DIR, VEHICLES, VEHICLES_DIR  # noqa: F401,E402
from ..model.names import LAW_DISPLAY, LAW_TERMS, NAMES, SWITCHING_POLICIES  # noqa: F401,E402


#: The metrics' constants and their one implementation (tturt.run.metrics, over the core's).
from .metrics import ALLOWABLE_DIMLESS, CONVERGENCE_WINDOW, dimensionless_errors  # noqa: E402,F401
from . import metrics as _metrics_module  # noqa: E402


def random_starts(count: int, seed: int, *, position: float = 0.5, angle: float = math.radians(30.0)) -> list:
    """`count` seeded starting poses, uniform within +-position (m) and +-angle (rad)."""
    rng = np.random.default_rng(seed)
    return [np.concatenate([rng.uniform(-position, position, 3), rng.uniform(-angle, angle, 3)])
            for _ in range(count)]


def random_model_errors(count: int, seed: int, size: float = 0.2) -> list:
    """`count` seeded model errors: uniform per-DOF factors in [1 - size, 1 + size] on M and D."""
    rng = np.random.default_rng(seed)
    return [{"mass": rng.uniform(1 - size, 1 + size, 6).tolist(),
             "damping": rng.uniform(1 - size, 1 + size, 6).tolist()} for _ in range(count)]


@dataclass(frozen=True)
class SimulationResult:
    """One row per recorded control tick (every record_every-th; the state at the tick
    before its integration, the thrust held over it). Angles in rad, SI units. The
    metrics cover every tick, recorded or not."""

    t: np.ndarray  #: (N,) s
    eta: np.ndarray  #: (N, 6) earth-frame pose, m and rad
    nu: np.ndarray  #: (N, 6) body velocity, m/s and rad/s
    alpha: np.ndarray  #: (N,) servo tilt angle, rad
    thrust: np.ndarray  #: (N, 4) commanded thrust held over the tick, N
    configuration: np.ndarray  #: (N,) 0 horizontal, 1 vertical (the target while tilting)
    tilting: np.ndarray  #: (N,) bool
    dimless: np.ndarray  #: (N, 6) |e_i| / ref_i
    switches: int  #: configuration changes (tilts started)
    diverged_at: float | None  #: time the state left the model's domain, or None
    rk4_steps: int
    options: dict = field(default_factory=dict)  #: the arguments of the run, as a dict
    spec: Any = None  #: the run's tturt.RunSpec: spec.run() reruns it exactly
    core_metrics: Any = field(default=None, repr=False, compare=False)  #: the core's SimulationMetrics (every tick)
    #: RK4 steps of the predictive policy's rollouts (the controller's model), besides rk4_steps
    rollout_steps: int = 0

    @property
    def diverged(self) -> bool:
        return self.diverged_at is not None

    @functools.cached_property
    def _metrics(self):
        """The core's metrics: computed during the run over every tick (so also with
        record_every > 1 or 0), or, for arrays recorded elsewhere, by tturt.run.metrics over
        those rows (the steady offset only where options give the set point, eta_d). One
        implementation either way (docs/logs.md)."""
        if self.core_metrics is not None:
            return self.core_metrics
        eta_d = self.options.get("eta_d")
        errors = None if eta_d is None else _metrics_module.tracking_errors(self.eta, eta_d)
        return _metrics_module.core_metrics(self.t, self.dimless, self.switches, self.diverged_at is not None, errors)

    @property
    def converged(self) -> bool:
        """Every dimensionless error < 1 over the last CONVERGENCE_WINDOW seconds."""
        return bool(self._metrics.converged)

    @property
    def final_max_dimless(self) -> float:
        """Largest dimensionless error at the last tick (inf after a divergence)."""
        return float(self._metrics.final_max_dimless)

    @property
    def error_norm(self) -> np.ndarray:
        """(N,) 2-norm of the dimensionless error vector per recorded tick."""
        return np.linalg.norm(self.dimless, axis=1)

    @property
    def mean_error_norm(self) -> float:
        """Mean over all ticks of the 2-norm of the dimensionless error (inf after a divergence)."""
        return float(self._metrics.mean_error_norm)

    def metrics(self) -> dict:
        """converged, final_max_dimless, mean_error_norm, switches, diverged, diverged_at."""
        return {**_metrics_module.as_dict(self._metrics, self.diverged_at), "switches": self.switches}


#: The arguments a caller passed explicitly (simulate's public wrapper sets it): with a
#: scenario as the base, only these override it.
import contextvars as _contextvars  # noqa: E402

_SIMULATE_GIVEN: "_contextvars.ContextVar[frozenset | None]" = _contextvars.ContextVar("given", default=None)


def _given(arguments: dict, given: frozenset | None) -> tuple[dict, frozenset]:
    given = frozenset(arguments) if given is None else given
    return arguments, given


def _explicit(function):
    """simulate as callers see it: the same signature, and it knows which arguments were
    passed (so that a scenario's values stand where an argument was not given)."""
    import inspect

    signature = inspect.signature(function)

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        token = _SIMULATE_GIVEN.set(frozenset(bound.arguments))
        try:
            return function(*args, **kwargs)
        finally:
            _SIMULATE_GIVEN.reset(token)

    return wrapper


@_explicit
def simulate(
    eta0: Sequence[float] | None = None,
    eta_d: Sequence[float] | None = None,
    *,
    controller: str = "pdsmc",
    tilt_duration: float = 0.6,
    t_end: float = 60.0,
    control_period: float = 0.01,
    step: float = 0.001,
    switching_function: str = "sigmoid",
    gains: Mapping[str, Sequence[float]] | _core.Gains | str | None = None,
    accel_fraction: float = 0.25,
    servo_tilt_duration: float | None = None,
    max_thrust: float = math.inf,
    thrust_time_constant: float = 0.0,
    thrust_deadband: float = 0.0,
    failed_thrusters: Sequence[int] = (),
    cg_offset: Sequence[float] | None = None,
    body_wrench: Sequence[float] | None = None,
    current: Sequence[float] | None = None,
    current_variation: Mapping[str, float] | None = None,
    eta_noise_std: float | Sequence[float] = 0.0,
    nu_noise_std: float | Sequence[float] = 0.0,
    seed: int = 0,
    restrict_xy_in_vertical: bool = False,
    switching_policy: str = "paper",
    policy_options: Mapping[str, float] | None = None,
    law_terms: Mapping[str, float | bool] | None = None,
    tilt_control: bool = False,
    tilt_allocation: str = "least-squares",
    continuous_tilt: bool = False,
    model_error: Mapping[str, Sequence[float]] | None = None,
    controller_failed_thrusters: Sequence[int] = (),
    max_tilt_error: float = math.radians(5.0),
    vehicle: str | Mapping[str, Any] | _core.VehicleParams | None = None,
    scenario: str | Mapping[str, Any] | _core.Scenario | None = None,
    preset: str | None = None,
    water: str = "still",
    record_every: int = 1,
    progress: Any = None,
) -> SimulationResult:
    """Simulate the switching controller from rest at `eta0` to the set point `eta_d`.

    eta0, eta_d: [x, y, z, phi, theta, psi] in m and rad (earth frame, NED); required
    unless a scenario gives them.
    controller: the law, a name of CONTROLLERS (the core's registry). tilt_duration: T_tilt,
    s, the time of a full tilt (thrust off meanwhile). t_end: s, a whole number of control periods.
    control_period: s. step: RK4 step, s, dividing control_period.
    switching_function: "sigmoid" (paper), "sign" or "saturation".
    gains: "table1" (default), "tuned" (retuned on the closed loop, tools/tune_gains.py;
      ideal thrusters only), "robust" (retuned with 60 N, 0.15 s lag thrusters),
    a JSON or YAML file, or kp, kd, p, lambda, a per DOF in eta order.
    accel_fraction: share of T_tilt spent accelerating (and decelerating).
    servo_tilt_duration: the plant servo's T_tilt if it differs from what the
    controller assumes (default: tilt_duration).
    max_thrust: N per thruster (direction-keeping scaling). thrust_time_constant:
    first-order lag, s. thrust_deadband: N, a smaller |command| gives no thrust.
    failed_thrusters: indices 0..3 giving no thrust.
    cg_offset: r_g, m (restoring moments), the vehicle's (the controller's model has it too).
    body_wrench: constant body-frame disturbance, N and N m. current: earth-frame
    current, m/s (its mean with current_variation). current_variation: a Gauss-Markov
    variation of its speed and heading, a dict of speed_std (m/s), speed_time_constant (s),
    direction_std (rad), direction_time_constant (s) and seed (default: `seed`).
    eta_noise_std, nu_noise_std: Gaussian sensor noise seen by the controller.
    restrict_xy_in_vertical: the paper's simplification, x and y frozen (u = v = 0)
    while the thrusters are commanded vertical; off by default (full 6-DOF model).
    switching_policy: a name of SWITCHING_POLICIES (the core's registry), "paper" by
    default; policy_options: a dict of that policy's
    documented options. law_terms: the law's disturbance rejection, a dict of
    integral_rate (1/s), integral_force_limit (N), integral_moment_limit (N m), restoring
    (bool) and observer_bandwidth (rad/s) (LAW_TERMS; all off by default).
    tilt_control: control through B(alpha)^+ at the measured servo angle while tilting
    (thrusters that may thrust while rotating). tilt_allocation: with tilt_control, the
    allocation while the servo moves: "least-squares" (B(alpha)^+, default) or "unharmful"
    (each thrust pattern limited so that it pushes no DOF against the law's demand or past
    it; TILT_ALLOCATIONS). continuous_tilt: no configurations; the servo
    is a slow actuator stepped towards the angle that best makes the law's wrench (thrust
    off during each move unless tilt_control); with the predictive policy on tilts of
    2.5 s and longer, every period while it rests, towards the grid angle whose rollout is best
    (the servo planner; its horizon, period and rollout_step); other policies are not
    used. model_error:
    {"mass": [6 factors], "damping": [6 factors]} scaling the plant's M and D diagonals
    while the controller keeps the nominal model. controller_failed_thrusters: indices
    the controller's allocator leaves out (the plant's failures are failed_thrusters).
    max_tilt_error: rad, the output stage's tilt gate. max_thrust also limits the output
    stage, exactly as in the daemon.
    vehicle: the vehicle, controller's model and plant alike: "tturt" (the paper's, the
    default), another shipped one (a name of VEHICLES), a YAML file, a mapping of
    its fields, or a _core.VehicleParams.
    scenario: a scenario file (YAML, or JSON: what RunSpec.save writes), its mapping, or a
    _core.Scenario: the run's base. The arguments given besides it override its values;
    those not given keep them.
    preset: a controller preset ("real-water", "real-water-tilt-control", see PRESETS, or
    a YAML file): the law, its terms, the policy, tilt control and the gains recommended
    for that hardware; the other arguments given override it.
    water: "still" (the default) or "realistic" (tturt.model.water): the plant's conditions drawn
    from `seed` for every plant argument not given (current, CG offset, sensor noise, model
    error, and the vehicle's thrusters: its file's `thrusters` limit, lag and deadband).
    record_every: keep every Nth tick's row (0: none, the metrics only); the metrics
    always use every tick. progress: called as progress(ticks_done, ticks_total) every
    _core.PROGRESS_TICKS ticks during the run (a progress bar); returning False stops it
    (RuntimeError), an exception it raises (KeyboardInterrupt) ends the run with it.

    Raises ValueError for any bad argument, naming it. The result carries the run's
    specification (`result.spec`, a tturt.RunSpec) from which it can be rerun exactly.
    """
    return _run(_prepare(_given(locals(), _SIMULATE_GIVEN.get())))


def _set_preset(sc, value):
    if value is None:
        return
    preset = load_preset(value)
    for name in PRESET_FIELDS:
        setattr(sc.controller, name, getattr(preset, name))


@dataclass
class SpecLayer:
    """What the layer above this engine (tturt.run.runs: RunSpec and the scenario files) lends
    it, registered by tturt.run.runs when it is imported (tturt's __init__ imports it first):
    the run's specification of checked arguments (result.spec) and the readers of the
    paper's scenarios by name and of scenario files. So the engine never imports upward."""

    checked_spec: Callable[[dict, frozenset], Any]
    named_scenario: Callable[[str], _core.Scenario]
    scenario_file: Callable[[Any], _core.Scenario]


def _unregistered(*_args):
    raise RuntimeError("tturt.run.runs is not imported: import tturt (it registers the spec layer)")


SPEC_LAYER = SpecLayer(_unregistered, _unregistered, _unregistered)


def load_scenario(source: Any) -> _core.Scenario:
    """A scenario from a YAML/JSON file, a mapping, or itself; validated (ValueError naming
    the file, the line and the field)."""

    if isinstance(source, _core.Scenario):
        return source
    from ..model.scenarios import SCENARIOS

    if isinstance(source, str) and source in SCENARIOS:  # one of the paper's, by name
        return SPEC_LAYER.named_scenario(source)
    if isinstance(source, str) and "/" not in source and not Path(source).suffix and not Path(source).exists():
        raise ValueError(f"scenario: unknown scenario {source!r}; choose one of {', '.join(SCENARIOS)} or give a "
                         "scenario file")
    if isinstance(source, (str, Path)):  # every kind of scenario file: the one reader of them
        return SPEC_LAYER.scenario_file(source)
    if isinstance(source, Mapping):
        return _core.load_scenario(json_text(source), "scenario", SEARCH_DIRS)
    raise ValueError(f"scenario must be a scenario file, a mapping or a tturt._core.Scenario, got {source!r}")


@dataclass(frozen=True)
class Prepared:
    """simulate()'s arguments as the core's parameter structs, checked, not yet run."""

    core_args: tuple  #: (plant, controller, eta0, eta_d, sim) for _core.simulate
    control_period: float
    args: dict  #: the arguments as given
    given: frozenset = frozenset()  #: the names of the arguments given explicitly
    scenario: Any = None  #: the whole run as a _core.Scenario


@functools.lru_cache(maxsize=None)
def _simulate_defaults() -> tuple:
    """simulate()'s signature and its defaults in its order, computed once: it is read
    for every run of a study (inspect.signature and bind were a third of prepare's time)."""
    import inspect

    signature = inspect.signature(simulate)
    return signature, {name: p.default for name, p in signature.parameters.items()}


def prepare(**kwargs) -> Prepared:
    """Checks simulate()'s keyword arguments (eta0 and eta_d included) and builds the
    core's structs without running anything: ValueError naming a bad argument."""
    signature, defaults = _simulate_defaults()
    if not kwargs.keys() <= defaults.keys():
        signature.bind(**kwargs)  # raises bind's TypeError naming the unexpected argument
    return _prepare(({**defaults, **kwargs}, frozenset(kwargs)))


def simulate_many(runs: Sequence[Mapping[str, Any]], *, lanes: int = 0) -> list[SimulationResult]:
    """simulate() of each mapping of keyword arguments in `runs`, through the core's
    batched engine: `lanes` runs advance together (1, 2, 4 or 8; 0: the widest this CPU
    has, _core.batch_lanes()), each result identical to simulate's of the same arguments,
    to the bit. Every run is checked before any runs (ValueError naming its index); no
    progress callback."""
    if isinstance(lanes, bool) or not isinstance(lanes, int) or lanes not in (0, 1, 2, 4, 8):
        raise ValueError(f"lanes: must be 1, 2, 4 or 8 (0: the widest this CPU has), got {lanes!r}")
    prepared = []
    for i, kwargs in enumerate(runs):
        if not isinstance(kwargs, Mapping):
            raise ValueError(f"runs[{i}] must be a mapping of simulate()'s arguments, got {type(kwargs).__name__}")
        if "progress" in kwargs:
            raise ValueError(f"runs[{i}]: simulate_many takes no progress callback")
        try:
            prepared.append(prepare(**kwargs))
        except ValueError as exc:
            raise ValueError(f"runs[{i}]: {exc}") from None
    logs = _core.simulate_batch([p.core_args for p in prepared], lanes)
    return [_result(log, p) for log, p in zip(logs, prepared)]


def _run(prepared: Prepared) -> SimulationResult:
    progress = prepared.args.get("progress")
    if progress is not None and not callable(progress):
        raise ValueError(f"progress must be callable as progress(done, total), got {progress!r}")
    log = _core.simulate(*prepared.core_args, progress)
    return _result(log, prepared)


def _set_gains(sc, value):
    sc.controller.gains = make_gains(value, sc.controller.gains)


def _set_noise(name):
    def apply(sc, value):
        try:
            std = as_vector(name, np.broadcast_to(np.asarray(value, dtype=float), 6))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be finite: one number or 6, got {value!r}") from exc
        if np.any(std < 0.0):
            raise ValueError(f"{name} must be >= 0, got {shortest_list(value)}")
        setattr(sc.simulation.noise, name.split("_noise")[0] + "_std", std)
    return apply


def _set_model_error(sc, value):
    if value is None:
        sc.model_error = _core.ModelError()
        return
    if not isinstance(value, Mapping):
        raise ValueError(f"model_error must be a dict with 'mass' and/or 'damping', got {value!r}")
    error = _core.ModelError()
    for key, factors in value.items():
        if key not in ("mass", "damping"):
            raise ValueError(f"model_error has unknown key {key!r}; use 'mass' and 'damping' (6 factors each)")
        factors = as_vector(f"model_error[{key!r}]", factors)
        if np.any(factors <= 0.0):
            raise ValueError(f"model_error[{key!r}] factors must be > 0, got {shortest_list(factors)}")
        setattr(error, key, factors)
    sc.model_error = error


def _set_thrust_lag(sc, value):
    lag = as_number("thrust_time_constant", value)
    if not (math.isfinite(lag) and lag >= 0.0):  # checked here: the core's field is time_constant
        raise ValueError(f"thrust_time_constant must be a finite number >= 0, got {shortest(lag)}")
    sc.plant.thrusters.time_constant = lag


def _set_max_thrust(sc, value):
    value = as_number("max_thrust", value)
    sc.plant.thrusters.max_thrust = value  # the thrusters and the output stage alike, as on the vehicle
    sc.controller.max_thrust = value


def _set_tilt_duration(sc, value):
    value = as_duration("tilt_duration", value)
    sc.controller.tilt_duration = value
    sc.plant.servo.tilt_duration = value  # servo_tilt_duration, applied after, may differ


def _set_policy(sc, value):
    sc.controller.policy = make_policy(value, None, sc.controller.policy)  # the base's option values stay


def _set_policy_options(sc, value):
    if value is None:
        return
    sc.controller.policy = make_policy(policy_name(sc.controller.policy), value, sc.controller.policy)


def _struct_from(name: str, struct, value, noun: str, plural: str):
    """`struct` (a core parameter struct) with the fields of the mapping `value` set, each
    checked against its default's type; ValueError naming `name.key`. Not validated."""
    defaults = struct.to_dict()
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping of {', '.join(defaults)}, got {value!r}")
    for key, item in value.items():
        if key not in defaults:
            raise ValueError(f"{name}.{key}: unknown {noun}; the {plural}: {', '.join(defaults)}")
        default = defaults[key]
        if isinstance(default, bool):
            item = as_bool(f"{name}.{key}")(item)
        elif isinstance(default, int):
            item = as_seed(item)
        else:
            item = as_number(f"{name}.{key}", item)
        setattr(struct, key, item)
    return struct


def _set_current_variation(sc, value):
    if value is None:
        sc.plant.disturbance.variation = _core.CurrentVariation()
        return
    base = _core.CurrentVariation()
    base.seed = sc.simulation.noise.seed  # one seed, one run, unless given
    variation = _struct_from("current_variation", base, value, "key", "keys")
    try:
        variation.validate()
    except ValueError as exc:
        raise ValueError(f"current_{exc}") from None
    sc.plant.disturbance.variation = variation


def _set_law_terms(sc, value):
    if value is None:
        return
    terms = _struct_from("law_terms", _core.LawTerms(sc.controller.law_terms), value, "law term", "terms")
    terms.validate()
    sc.controller.law_terms = terms


def _set_record_every(sc, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"record_every must be a whole number >= 0 (0: metrics only), got {value!r}")
    sc.simulation.record_every = int(value)


def _set_vector(path, name, size=6, optional=False):
    def apply(sc, value):
        if value is None and optional:
            value = np.zeros(size)
        *parents, last = path.split(".")
        target = sc
        for part in parents:
            target = getattr(target, part)
        setattr(target, last, as_vector(name, value, size))
    return apply


def _set(path, convert):
    def apply(sc, value):
        *parents, last = path.split(".")
        target = sc
        for part in parents:
            target = getattr(target, part)
        setattr(target, last, convert(value))
    return apply


#: How each simulate() argument sets the run's scenario: the one mapping from the flat
#: arguments to the scenario file's fields (docs/parameters.md), applied in this order.
_APPLY = {
    "vehicle": lambda sc, v: setattr(sc, "vehicle", load_vehicle(v) if v is not None else _core.VehicleParams()),
    "preset": _set_preset,
    "water": lambda sc, v: None,  # drawn in _prepare, as the plant arguments it sets
    "eta0": _set_vector("eta0", "eta0"),
    "eta_d": _set_vector("eta_d", "eta_d"),
    "controller": _set("controller.law", lambda v: choice("controller", v, CONTROLLERS)),
    "switching_function": _set("controller.switching_function",
                               lambda v: choice("switching_function", v, SWITCHING_FUNCTIONS)),
    "gains": _set_gains,
    "tilt_duration": _set_tilt_duration,
    "servo_tilt_duration": lambda sc, v: None if v is None else setattr(
        sc.plant.servo, "tilt_duration", as_duration("servo_tilt_duration", v)),
    "accel_fraction": _set("plant.servo.accel_fraction", lambda v: as_number("accel_fraction", v)),
    "t_end": _set("simulation.t_end", lambda v: as_duration("t_end", v, positive=True)),
    "control_period": _set("controller.control_period", lambda v: as_duration("control_period", v, positive=True)),
    "step": _set("simulation.step", lambda v: as_duration("step", v, positive=True)),
    "max_thrust": _set_max_thrust,
    "thrust_time_constant": _set_thrust_lag,
    "thrust_deadband": _set("plant.thrusters.deadband", lambda v: as_number("thrust_deadband", v)),
    "failed_thrusters": _set("plant.thrusters.failed", lambda v: thruster_set("failed_thrusters", v)),
    "cg_offset": _set_vector("vehicle.cg_offset", "cg_offset", 3, optional=True),
    "body_wrench": _set_vector("plant.disturbance.body_wrench", "body_wrench", optional=True),
    "current": _set_vector("plant.disturbance.current_ned", "current", 3, optional=True),
    "eta_noise_std": _set_noise("eta_noise_std"),
    "nu_noise_std": _set_noise("nu_noise_std"),
    "seed": _set("simulation.noise.seed", as_seed),
    "current_variation": _set_current_variation,
    "restrict_xy_in_vertical": _set("plant.restrict_xy_in_vertical", as_bool("restrict_xy_in_vertical")),
    "switching_policy": _set_policy,
    "policy_options": _set_policy_options,
    "law_terms": _set_law_terms,
    "tilt_control": _set("controller.tilt_control", as_bool("tilt_control")),
    "tilt_allocation": _set("controller.tilt_allocation", lambda v: choice("tilt_allocation", v, TILT_ALLOCATIONS)),
    "continuous_tilt": _set("controller.continuous_tilt", as_bool("continuous_tilt")),
    "model_error": _set_model_error,
    "controller_failed_thrusters": _set("controller.failed_thrusters",
                                        lambda v: thruster_set("controller_failed_thrusters", v)),
    "max_tilt_error": _set("controller.max_tilt_error", lambda v: as_number("max_tilt_error", v)),
    "record_every": _set_record_every,
}


def _prepare(arguments_given: tuple) -> Prepared:
    a, given = arguments_given
    base = a.get("scenario")
    sc = _core.Scenario() if base is None else _core.Scenario(load_scenario(base))  # a copy: the base is not changed
    # Real water's thrusters are the run's vehicle's: the one given, else the scenario's.
    a, given = _with_water(a, given, lambda: (load_vehicle(a["vehicle"]) if a.get("vehicle") is not None
                                              else sc.vehicle).thrusters)
    if base is None:
        for name in ("eta0", "eta_d"):
            if a.get(name) is None:
                raise ValueError(f"{name} is required (or a scenario that gives it)")
    for name, apply in _APPLY.items():
        if name in given and not (name in ("eta0", "eta_d") and a[name] is None):
            apply(sc, a[name])
    sc.simulation.convergence_window = CONVERGENCE_WINDOW  # the Python constants stay the one source
    sc.simulation.allowable_dimless = ALLOWABLE_DIMLESS
    try:
        sc.validate()
    except ValueError as exc:
        raise ValueError(_argument_names(str(exc))) from None
    control = _core.SwitchingController(sc.controller, sc.vehicle)
    core_args = (sc.plant_params(), control, np.asarray(sc.eta0), np.asarray(sc.eta_d), sc.simulation)
    return Prepared(core_args, sc.controller.control_period, a, given, sc)


def _with_water(a: dict, given: frozenset, thrusters) -> tuple[dict, frozenset]:
    """The arguments with water's draw (from `seed`) in place of the plant arguments not
    given; `thrusters()`: the vehicle's ThrusterRating, for waters with real thrusters."""
    name = a.get("water", "still")
    if "water" not in given or name == "still":
        if not isinstance(name, str) or name not in WATERS:
            water_of(str(name))  # the one message
        return a, given
    kind = water_of(name)
    rating = thrusters() if kind.real_thrusters else None
    drawn = {k: v for k, v in kind.conditions(as_seed(a.get("seed", 0)), rating).items() if k not in given}
    return {**a, **drawn}, given | frozenset(drawn)


#: The scenario's field paths in the core's messages -> simulate()'s argument names.
_ARGUMENT_NAMES = (
    ("controller.policy_options.", "policy_options."), ("controller.gains.", "gains."),
    ("controller.failed_thrusters", "controller_failed_thrusters"), ("controller.tilt_duration", "tilt_duration"),
    ("controller.max_thrust", "max_thrust"), ("controller.max_tilt_error", "max_tilt_error"),
    ("controller.", ""), ("plant.servo.tilt_duration", "servo_tilt_duration"),
    ("plant.servo.accel_fraction", "accel_fraction"), ("plant.thrusters.max_thrust", "max_thrust"),
    ("plant.thrusters.time_constant", "thrust_time_constant"), ("plant.thrusters.deadband", "thrust_deadband"), ("plant.thrusters.failed", "failed_thrusters"),
    ("plant.disturbance.body_wrench", "body_wrench"), ("plant.disturbance.current_ned", "current"),
    ("vehicle.cg_offset", "cg_offset"), ("simulation.noise.eta_std", "eta_noise_std"),
    ("simulation.noise.nu_std", "nu_noise_std"), ("simulation.", ""),
)


def _argument_names(message: str) -> str:
    for core, python in _ARGUMENT_NAMES:
        if message.startswith(core):
            return python + message[len(core):]
    return message


def _result(log, prepared: Prepared) -> "SimulationResult":
    a = prepared.args
    spec = SPEC_LAYER.checked_spec(a, prepared.given)  # prepare() has just checked every value
    fields = spec.kwargs() if a.get("scenario") is not None else {n: getattr(spec, n) for n in spec.fields()}
    options = {k: v for k, v in fields.items() if k not in ("eta0", "eta_d", "scenario") or k == "scenario" and v}
    options["eta0"], options["eta_d"] = list(prepared.scenario.eta0), list(prepared.scenario.eta_d)
    control_period = prepared.control_period
    return SimulationResult(
        t=np.array(log.t),
        eta=np.array(log.eta),
        nu=np.array(log.nu),
        alpha=np.array(log.alpha),
        thrust=np.array(log.thrust),
        configuration=np.array(log.configuration, dtype=np.int8),
        tilting=np.array(log.tilting, dtype=bool),
        dimless=np.array(log.dimless),
        switches=int(log.switches),
        diverged_at=None if log.diverged_tick < 0 else float(log.diverged_tick * control_period),
        rk4_steps=int(log.rk4_steps),
        rollout_steps=int(log.rollout_steps),
        options=options,
        spec=spec,
        core_metrics=log.metrics,
    )
