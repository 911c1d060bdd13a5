"""Gain tuning: `tturt tune`.

Two methods, both writing a gains file that `tturt.simulate(gains=FILE)`, `tturt simulate
--gains FILE` and the sweep read, and optionally the daemon's gains as a YAML snippet
(`--yaml FILE`: `controller: gains:` of a tturt-controller configuration):

``--method closed-loop`` (the default) tunes the switching closed loop itself. Objective:
over a set of runs (tilting durations x starts: the paper's start plus seeded random
starts), the mean dimensionless error norm plus a penalty of 10 for each run that does not
converge (a diverged run counts a norm of 50). Decision variables: log-multipliers of
Table 1's gains (by default Kp, Kd and P per DOF: 18), each within +-`log_range`; gains
that break eq. 18 score 1000. Minimised by a derivative-free optimiser (the objective is
not smooth through the switching): scipy's Powell (default) or Nelder-Mead, or CMA-ES
when the `cma` package is installed. The runs of an evaluation go through
`tturt.run_many` (threads, or a Dask scheduler). The result is scored again on held-out
starts (another seed) that it was not tuned on, beside Table 1.

``--method paper`` reproduces the paper's tuning as written: "Each 3-DOF PD-SMC was
optimized separately. The objective function is to minimize a steady-state error under
10% overshoot and positive definite Q", by an interior point method. Here, per subsystem
(horizontal x, y, yaw; vertical z, roll, pitch): the step response of that subsystem
controlled alone (no switching, the other configuration idle: its DOFs held at the set
point, as the paper's 3-DOF sub-models (3), (4) with v_hor = [u, v, 0, 0, 0, r] and
v_ver = [0, 0, w, p, q, 0]), from the paper's start restricted to the subsystem (every
dimensionless error 3). The core's Plant (full 6-DOF dynamics, 1 ms RK4, the thrusters
resting in the subsystem's configuration; in the vertical one with the core's x, y
restriction, and yaw and r held each tick) and the core's Allocator, with the PD-SMC law
of eq. 14 with the sigmoid (15) at the 10 ms control period. The steady-state error measure:
ITAE, the time-weighted absolute dimensionless error sum_i int t |e_i| / ref_i dt over
`step_time` (a true steady-state error is identically zero for this law without
disturbance). Constraints: overshoot of each DOF <= 10 % of its step, Q positive definite
(eq. 18 with D = 0: Kd - Lambda M > 0; Lambda Kp > 0 holds by the log parameterisation),
and every thruster's commanded |f| <= `max_thrust` over the response. Variables:
log-multipliers of Table 1's Kp, Kd, P, Lambda and a of the subsystem's three DOFs (15),
within +-`log_range`. Solver: scipy's `trust-constr` (interior point), forward-difference
gradients, BFGS Hessians. The best feasible point evaluated is kept. The resulting 6-DOF
gains are then scored in the switching closed loop exactly like the closed-loop method's
(the closed-loop runs are simulate's defaults: no thrust limit, 1 ms RK4).

What they give, measured: docs/studies.md (`tturt tune`).

Ctrl-C (SIGINT) during tuning writes the best gains so far, says so and exits 130.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .._ext import _core
from ..run.runs import ENGINES, RunSpec, run_many
from ..model.scenarios import SCENARIOS
from ..model.checks import as_vector
from ..model.library import load_preset
from ..model.names import CONTROLLERS, SWITCHING_POLICIES, policy_name
from ..run.simulation import CONVERGENCE_WINDOW, random_starts
from ..model.water import SETPOINTS, WATERS, cases

METHODS = ("closed-loop", "paper")
OPTIMIZERS = ("powell", "nelder-mead", "cma")
GAIN_NAMES = ("kp", "kd", "p", "lambda", "a")
#: Objective of the closed-loop method: added per run that does not converge ...
PENALTY = 10.0
#: ... the mean error norm counted for a run that diverged ...
DIVERGED_NORM = 50.0
#: ... and the objective of gains that break eq. 18 (finite, for the line searches).
INFEASIBLE = 1e3
#: The paper method's constraints: overshoot (fraction of the step) and eq. 18's margin,
#: Kd >= Lambda M / (1 - EQ18_MARGIN).
MAX_OVERSHOOT = 0.10
EQ18_MARGIN = 1e-3
#: A multiplier this close (log) to +-log_range is reported at its bound (within 10 %).
AT_BOUND = math.log(1.1)
#: Forward-difference step of the paper method's gradients (log-multipliers).
FD_STEP = 1e-4
SUBSYSTEMS = {
    "horizontal": (_core.Configuration.HORIZONTAL, (0, 1, 5)),
    "vertical": (_core.Configuration.VERTICAL, (2, 3, 4)),
}
DOF_NAMES = ("x", "y", "z", "roll", "pitch", "yaw")
#: s, of every run here (simulate's default).
CONTROL_PERIOD = 0.01

DEFAULTS = dict(method="closed-loop", optimizer="powell", policy="rate-gate", durations=(1.5, 2.0, 3.0),
                starts=6, seed=100, validation_starts=50, validation_seed=200, t_end=60.0,
                log_range=1.5, max_thrust=60.0, step_time=30.0, workers=None)
#: --max-evaluations by method: closed-loop evaluations (each = all training runs), or the
#: paper method's step-response rollouts per subsystem.
MAX_EVALUATIONS = {"closed-loop": 550, "paper": 600}
TUNED_BY_METHOD = {"closed-loop": ("kp", "kd", "p"), "paper": GAIN_NAMES}


def _scipy_optimize():
    try:
        from scipy import optimize
    except ImportError:
        raise ValueError('tturt tune needs scipy (a dependency of tturt): pip install scipy') from None
    return optimize


# --- gains ----------------------------------------------------------------------------

def table1() -> dict:
    """Table 1 as a gains mapping (eta order)."""
    g = _core.Gains.table1()
    return {"kp": list(g.kp), "kd": list(g.kd), "p": list(g.p), "lambda": list(g.lambda_), "a": list(g.a)}


def model_mass() -> np.ndarray:
    """The controller's model M (mass + added mass) diagonal, eq. 18's M."""
    return np.asarray(_core.VehicleParams().mass, dtype=float)


def eq18_margins(gains: dict) -> np.ndarray:
    """Kd - Lambda M per DOF (eq. 18 with D = 0): all > 0 for a positive definite Q."""
    return np.asarray(gains["kd"], float) - np.asarray(gains["lambda"], float) * model_mass()


def _plain(gains: dict) -> dict:
    return {k: [float(v) for v in gains[k]] for k in GAIN_NAMES}


def scaled_gains(x: np.ndarray, names: Sequence[str], dofs: Sequence[int] = range(6), base: dict | None = None) -> dict:
    """`base` (Table 1) with gains `names` of DOFs `dofs` multiplied by exp(x), x laid out
    name-major: x[k * len(dofs) + j] scales gain names[k] of DOF dofs[j]."""
    out = {k: np.array(v, dtype=float) for k, v in (base or table1()).items()}
    dofs = list(dofs)
    x = np.asarray(x, dtype=float)
    for k, name in enumerate(names):
        out[name][dofs] = out[name][dofs] * np.exp(x[k * len(dofs):(k + 1) * len(dofs)])
    return _plain(out)


# --- settings ---------------------------------------------------------------------------

@dataclasses.dataclass
class TuneSettings:
    """What `tturt tune` does; check() raises ValueError naming a bad field."""

    method: str = DEFAULTS["method"]
    optimizer: str = DEFAULTS["optimizer"]
    policy: str = DEFAULTS["policy"]
    durations: tuple = DEFAULTS["durations"]
    starts: int = DEFAULTS["starts"]
    seed: int = DEFAULTS["seed"]
    validation_starts: int = DEFAULTS["validation_starts"]
    validation_seed: int = DEFAULTS["validation_seed"]
    validation_policies: tuple = ()  #: besides `policy`
    t_end: float = DEFAULTS["t_end"]
    max_evaluations: int | None = None  #: None: MAX_EVALUATIONS[method]
    tune: tuple | None = None  #: gain names; None: TUNED_BY_METHOD[method]
    log_range: float = DEFAULTS["log_range"]
    max_thrust: float = DEFAULTS["max_thrust"]  #: paper method: N, per thruster
    step_time: float = DEFAULTS["step_time"]  #: paper method: s, step response length
    workers: int | None = DEFAULTS["workers"]
    #: closed loop: "realistic" tunes in real water (tturt.model.water): random starts to random
    #: set points of `setpoints`, each drawing its conditions, instead of the paper's set point
    water: str = "still"
    setpoints: str = "level"
    preset: str | None = None  #: the controller preset the runs use (its policy unless --policy)
    engine: str = "auto"  #: run_many's engine (ENGINES)

    def check(self) -> "TuneSettings":
        def choose(name, value, options):
            if value not in options:
                raise ValueError(f"unknown {name} {value!r}; choose one of {', '.join(options)}")

        def whole(name, value, low):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ValueError(f"{name} must be a whole number >= {low}, got {value!r}")

        def number(name, value, positive=True):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or (
                    value <= 0 if positive else value < 0):
                raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}, got {value!r}")

        choose("method", self.method, METHODS)
        choose("optimizer", self.optimizer, OPTIMIZERS)
        choose("policy", self.policy, tuple(SWITCHING_POLICIES))
        for p in self.validation_policies:
            choose("validation policy", p, tuple(SWITCHING_POLICIES))
        self.durations = tuple(self.durations)
        if not self.durations:
            raise ValueError("durations: give at least one tilting duration")
        for d in self.durations:
            number("durations", d, positive=False)
        whole("starts", self.starts, 1)
        whole("validation_starts", self.validation_starts, 1)
        whole("seed", self.seed, 0)
        whole("validation_seed", self.validation_seed, 0)
        if self.seed == self.validation_seed:
            raise ValueError(f"validation_seed must differ from seed ({self.seed}): the validation starts "
                             "must be ones the tuning did not see")
        number("t_end", self.t_end)
        number("step_time", self.step_time)
        for name in ("t_end", "step_time"):
            ticks = getattr(self, name) / CONTROL_PERIOD
            if abs(ticks - round(ticks)) > 1e-9 * max(1.0, ticks):
                raise ValueError(f"{name} must be a whole number of control periods ({CONTROL_PERIOD:g} s), "
                                 f"got {getattr(self, name)!r}")
        if self.max_evaluations is None:
            self.max_evaluations = MAX_EVALUATIONS[self.method]
        whole("max_evaluations", self.max_evaluations, 1)
        if self.tune is None:
            self.tune = TUNED_BY_METHOD[self.method]
        self.tune = tuple(self.tune)
        if not self.tune:
            raise ValueError("tune: give at least one gain name")
        for name in self.tune:
            choose("gain", name, GAIN_NAMES)
        if len(set(self.tune)) != len(self.tune):
            raise ValueError(f"tune: a gain is named twice in {list(self.tune)}")
        number("log_range", self.log_range)
        if isinstance(self.max_thrust, bool) or not isinstance(self.max_thrust, (int, float)) or not (
                self.max_thrust > 0):
            raise ValueError(f"max_thrust must be a number > 0 (inf: no thrust bound), got {self.max_thrust!r}")
        if self.workers is not None:
            whole("workers", self.workers, 1)
        if self.optimizer == "cma" and self.method == "closed-loop":
            _cma()
        choose("water", self.water, tuple(WATERS))
        choose("engine", self.engine, ENGINES)
        choose("setpoints", self.setpoints, SETPOINTS)
        if self.preset is not None:
            preset_policy = policy_name(load_preset(self.preset).policy)
            if self.policy == DEFAULTS["policy"]:  # not named: the preset's own
                self.policy = preset_policy
        if self.method == "paper" and (self.water != "still" or self.preset is not None):
            raise ValueError("water and preset are for the closed-loop method (the paper's is per subsystem)")
        return self

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


def _cma():
    try:
        import cma
    except ImportError:
        raise ValueError("--optimizer cma needs the cma package: pip install cma") from None
    return cma


# --- the closed-loop objective -----------------------------------------------------------

def training_specs(settings: TuneSettings) -> list[RunSpec]:
    """The paper's start plus `starts` random starts (seed), at each duration; in real
    water, `starts` random cases (start, set point, conditions) of the seed."""
    if settings.water != "still":
        return _water_specs(settings.starts, settings.seed, settings, settings.policy)
    paper = SCENARIOS["simulation"]
    starts = [np.asarray(paper.eta0)] + random_starts(settings.starts, settings.seed)
    return _specs(starts, settings, settings.policy)


def validation_specs(settings: TuneSettings, policy: str) -> list[RunSpec]:
    """`validation_starts` random starts of another seed, at each duration."""
    if settings.water != "still":
        return _water_specs(settings.validation_starts, settings.validation_seed, settings, policy)
    return _specs(random_starts(settings.validation_starts, settings.validation_seed), settings, policy)


def _specs(starts, settings: TuneSettings, policy: str) -> list[RunSpec]:
    eta_d = tuple(SCENARIOS["simulation"].eta_d)
    return [RunSpec(eta0=tuple(float(v) for v in s), eta_d=eta_d, tilt_duration=float(d), t_end=settings.t_end,
                    switching_policy=policy) for s in starts for d in settings.durations]


def _water_specs(count: int, seed: int, settings: TuneSettings, policy: str) -> list[RunSpec]:
    preset = {} if settings.preset is None else {"preset": settings.preset}
    return [RunSpec(**case, water=settings.water, tilt_duration=float(d), t_end=settings.t_end, **preset,
                    switching_policy=policy) for case in cases(count, seed, settings.setpoints)
            for d in settings.durations]


def run_score(metrics: dict) -> float:
    """One run's share of the objective: its mean error norm (50 if it diverged) + 10
    unless it converged."""
    norm = metrics["mean_error_norm"]
    norm = norm if isinstance(norm, float) and math.isfinite(norm) else DIVERGED_NORM
    return norm + (0.0 if metrics["converged"] else PENALTY)


def score_gains(gains_list: Sequence[dict], specs: Sequence[RunSpec], *, executor=None, workers=None,
                engine: str = "auto") -> list[dict]:
    """The closed-loop objective of each gains mapping over `specs`, all runs in one batch:
    [{"objective", "mean_error_norm", "converged", "diverged", "runs"}] (eq. 18 broken:
    objective INFEASIBLE, no runs)."""
    batch, slots = [], []
    for gains in gains_list:
        if np.any(eq18_margins(gains) <= 0.0):
            slots.append(None)
            continue
        slots.append((len(batch), len(specs)))
        batch.extend(spec.replace(gains=gains) for spec in specs)
    outcomes = run_many(batch, workers=workers, executor=executor, engine=engine) if batch else []
    scores = []
    for slot in slots:
        if slot is None:
            scores.append({"objective": INFEASIBLE, "mean_error_norm": None, "converged": 0, "diverged": 0,
                           "runs": 0, "eq18": "broken"})
            continue
        first, count = slot
        metrics = [o.metrics for o in outcomes[first:first + count]]
        norms = [m["mean_error_norm"] for m in metrics if math.isfinite(m["mean_error_norm"])]
        scores.append({
            "objective": float(np.mean([run_score(m) for m in metrics])),
            "mean_error_norm": float(np.mean(norms)) if norms else None,  # over the runs that did not diverge
            "converged": int(sum(bool(m["converged"]) for m in metrics)),
            "diverged": int(sum(bool(m["diverged"]) for m in metrics)),
            "runs": count,
        })
    return scores


# --- progress, budget, interruption -----------------------------------------------------

class _Budget(Exception):
    """Raised by the objective once max_evaluations are spent."""


class Progress:
    """Evaluations, best objective and elapsed time on stderr (nothing when quiet)."""

    def __init__(self, quiet: bool, label: str = "", stream=None):
        self.quiet, self.label, self.stream = quiet, label, stream or sys.stderr
        self.start = time.perf_counter()
        self.last = -math.inf

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, file=self.stream, flush=True)

    def update(self, evaluations: int, best: float, improved: bool, extra: str = "") -> None:
        now = time.perf_counter()
        if improved and now - self.last >= 0.5 or now - self.last >= 10.0 or (improved and self.last < 0):
            self.last = now
            self.say(f"{self.label}[{evaluations:5d} evaluations {now - self.start:7.1f} s] "
                     f"best objective {best:.4f}{extra}")


class Search:
    """The objective as the optimisers see it: counts evaluations, keeps the best point,
    stops at the budget (raises _Budget), and lets a hook interrupt (tests)."""

    def __init__(self, evaluate: Callable[[list], list], budget: int, progress: Progress,
                 hook: Callable[[int, float], None] | None = None):
        self.evaluate, self.budget, self.progress, self.hook = evaluate, budget, progress, hook
        self.evaluations = 0
        self.best = (math.inf, None, None)  # objective, x, score
        self.cache: dict[bytes, float] = {}
        self.scores: dict[bytes, dict] = {}  #: every evaluated point's score

    def many(self, xs: list) -> list:
        """Objectives of the points xs (one batch; cached points are not rerun)."""
        xs = [np.asarray(x, dtype=float) for x in xs]
        todo = [x for x in xs if x.tobytes() not in self.cache]
        unique = list({x.tobytes(): x for x in todo}.values())
        if unique:
            room = self.budget - self.evaluations
            if room <= 0:
                raise _Budget()
            unique = unique[:room]
            scores = self.evaluate(unique)
            for x, score in zip(unique, scores):
                self.evaluations += 1
                value = score["objective"]
                self.cache[x.tobytes()] = value
                self.scores[x.tobytes()] = score
                improved = value < self.best[0]
                if improved:
                    self.best = (value, x.copy(), score)
                self.progress.update(self.evaluations, self.best[0], improved)
                if self.hook is not None:
                    self.hook(self.evaluations, value)
            if any(x.tobytes() not in self.cache for x in xs):
                raise _Budget()
        return [self.cache[x.tobytes()] for x in xs]

    def __call__(self, x) -> float:
        return self.many([x])[0]


def _minimise(search: Search, optimizer: str, n: int, bound: float, seed: int) -> None:
    """Runs `optimizer` from x = 0 (Table 1) within +-bound until it stops or the budget
    is spent (_Budget)."""
    x0 = np.zeros(n)
    if optimizer == "cma":
        cma = _cma()
        es = cma.CMAEvolutionStrategy(x0, bound / 4.0, {"bounds": [-bound, bound], "seed": seed + 1,
                                                        "verbose": -9, "maxfevals": search.budget})
        while not es.stop():
            xs = es.ask()
            es.tell(xs, search.many(xs))  # a generation in one batch of runs
        return
    optimize = _scipy_optimize()
    bounds = [(-bound, bound)] * n
    if optimizer == "powell":
        optimize.minimize(search, x0, method="Powell", bounds=bounds,
                          options={"maxfev": 10 * search.budget, "xtol": 1e-2, "ftol": 1e-3})
    else:  # nelder-mead, from a simplex of steps of a fifth of the range
        simplex = np.vstack([x0] + [x0 + 0.2 * bound * np.eye(n)[k] for k in range(n)])
        optimize.minimize(search, x0, method="Nelder-Mead", bounds=bounds,
                          options={"maxfev": 10 * search.budget, "xatol": 1e-2, "fatol": 1e-3,
                                   "initial_simplex": simplex})


# --- the paper's method: subsystem step responses -----------------------------------------

@dataclasses.dataclass(frozen=True)
class StepResponse:
    """A subsystem's step response under one set of gains."""

    itae: float  #: sum_i int t |e_i| / ref_i dt, references s^2
    overshoot: tuple  #: per DOF of the subsystem, fraction of its step
    max_thrust: float  #: N, largest commanded |f_j| over the response
    diverged: bool


def step_response(subsystem: str, gains: dict, *, duration: float = 30.0, control_period: float = CONTROL_PERIOD,
                  step: float = 0.001, law: str = "pdsmc", record: bool = False):
    """The step response of `subsystem` ("horizontal" or "vertical") controlled alone by
    PD-SMC with `gains` (eta-order mapping; any positive values, eq. 18 not enforced):
    from the paper's start restricted to the subsystem to the paper's set point, the other
    DOFs held there at rest, the thrusters resting in the subsystem's configuration.
    Returns a StepResponse (with record=True also (t, e) of the subsystem's DOFs)."""
    configuration, dofs = SUBSYSTEMS[subsystem]
    dofs = list(dofs)
    scenario = SCENARIOS["simulation"]
    eta_d = np.asarray(scenario.eta_d, dtype=float)
    eta = eta_d.copy()
    eta[dofs] = np.asarray(scenario.eta0, dtype=float)[dofs]
    g = {k: np.asarray(gains[k], dtype=float) for k in GAIN_NAMES}
    mask = np.zeros(6)
    mask[dofs] = 1.0
    alpha = _core.configuration_angle(configuration)
    plant_params = _core.PlantParams()
    plant_params.restrict_xy_in_vertical = configuration == _core.Configuration.VERTICAL
    plant = _core.Plant(plant_params)
    state = _core.PlantState()
    plant.command_tilt(state, alpha, -10.0)  # resting there long before t = 0
    state.eta = eta
    allocator = _core.Allocator()
    reference = np.array([0.1, 0.1, 0.1, math.radians(10.0), math.radians(10.0), math.radians(10.0)])
    substeps = int(round(control_period / step))
    ticks = int(round(duration / control_period))
    e0 = _core.SwitchingController.error(eta, eta_d)
    inv_e0 = np.zeros(6)
    inv_e0[dofs] = 1.0 / e0[dofs]
    weight = mask / reference  # |e_i| / ref_i on the subsystem's DOFs
    law_gains = _core.Gains()
    law_gains.kp, law_gains.kd, law_gains.p, law_gains.lambda_, law_gains.a = (
        g["kp"], g["kd"], g["p"], g["lambda"], g["a"])
    kind = CONTROLLERS[law]
    sigmoid = _core.SwitchingFunction.SIGMOID
    error, eta_dot, allocate, step_plant = _core.SwitchingController.error, _core.eta_dot, allocator.allocate, plant.step
    advance = getattr(plant, "advance", None)  # = substeps step() calls, in one
    held_values = eta_d * (1.0 - mask)
    itae, worst_thrust = 0.0, 0.0
    beyond = np.zeros(6)
    diverged = False
    rows = []
    pitch_limit = math.radians(85.0)
    for k in range(ticks):
        eta = state.eta
        e = error(eta, eta_d)
        e_dot = -eta_dot(eta, state.nu)
        t = k * control_period
        d = float(np.dot(np.abs(e), weight))
        itae += t * d * control_period
        np.maximum(beyond, -e * inv_e0, out=beyond)
        if record:
            rows.append((t, *e[dofs]))
        tau = _core.law_force(kind, sigmoid, law_gains, mask, e, e_dot)  # the controller's own law
        f = allocate(alpha, eta, tau)
        worst_thrust = max(worst_thrust, float(np.abs(f).max()))
        if advance is not None:
            advance(state, f, k * substeps, substeps, step)
        else:
            for j in range(substeps):
                step_plant(state, f, t + j * step, step)
        state.eta = state.eta * mask + held_values  # the other configuration's DOFs held at the set point
        state.nu = state.nu * mask
        if not (d < 1e3 and abs(state.eta[4]) < pitch_limit and _core.Plant.healthy(state)):
            diverged = True
            break
    beyond = beyond[dofs]
    if diverged:  # large, finite, and growing with how early it went
        remaining = (ticks - k) / ticks
        itae, beyond, worst_thrust = 1e6 * (1 + remaining), np.maximum(beyond, 10.0), max(worst_thrust, 1e4)
    response = StepResponse(float(itae), tuple(float(b) for b in np.maximum(beyond, 0.0)), float(worst_thrust),
                            diverged)
    if record:
        rows = np.array(rows)
        return response, rows[:, 0], rows[:, 1:]
    return response


class PaperProblem:
    """One subsystem's constrained problem in log-multipliers x of (names x dofs)."""

    def __init__(self, subsystem: str, base: dict, settings: TuneSettings, search_budget: int, progress: Progress,
                 hook=None):
        self.subsystem, self.base, self.settings = subsystem, base, settings
        self.dofs = list(SUBSYSTEMS[subsystem][1])
        self.names = tuple(settings.tune)
        self.n = len(self.names) * len(self.dofs)
        self.responses: dict[bytes, StepResponse] = {}
        self.rollouts = 0
        self.budget = search_budget
        self.progress, self.hook = progress, hook
        self.best = (math.inf, None, None)  # best feasible: itae, x, response

    def gains(self, x) -> dict:
        return scaled_gains(x, self.names, self.dofs, self.base)

    def feasible(self, x, r: StepResponse) -> bool:
        return (not r.diverged and max(r.overshoot) <= MAX_OVERSHOOT and r.max_thrust <= self.settings.max_thrust
                and bool(np.all(eq18_margins(self.gains(x))[self.dofs] > 0.0)))

    def response(self, x) -> StepResponse:
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key not in self.responses:
            if self.rollouts >= self.budget:
                raise _Budget()
            r = step_response(self.subsystem, self.gains(x), duration=self.settings.step_time)
            self.rollouts += 1
            self.responses[key] = r
            improved = self.feasible(x, r) and r.itae < self.best[0]
            if improved:
                self.best = (r.itae, x.copy(), r)
            self.progress.update(self.rollouts, self.best[0], improved,
                                 f" (ITAE, {self.subsystem}, feasible)" if math.isfinite(self.best[0]) else "")
            if self.hook is not None:
                self.hook(self.rollouts, r.itae)
        return self.responses[key]

    def _jacobian(self, x, fn) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        f0 = np.atleast_1d(fn(self.response(x)))
        jac = np.empty((f0.size, self.n))
        for k in range(self.n):
            xk = x.copy()
            xk[k] += FD_STEP
            jac[:, k] = (np.atleast_1d(fn(self.response(xk))) - f0) / FD_STEP
        return jac

    # objective and constraints, scaled to order one
    def objective(self, x) -> float:
        return self.response(x).itae / self.scale

    def objective_grad(self, x) -> np.ndarray:
        return self._jacobian(x, lambda r: r.itae / self.scale)[0]

    def constraint(self, x) -> np.ndarray:
        r = self.response(x)
        return np.array(list(r.overshoot) + [r.max_thrust / self.settings.max_thrust])

    def constraint_jac(self, x) -> np.ndarray:
        return self._jacobian(x, lambda r: np.array(list(r.overshoot) + [r.max_thrust / self.settings.max_thrust]))

    def eq18(self):
        """eq. 18 as A x <= b in the log-multipliers: log Lambda_i + log M_i - log Kd_i <= log(1 - margin)."""
        m = len(self.dofs)
        a = np.zeros((m, self.n))
        base_kd = np.asarray(self.base["kd"], float)[self.dofs]
        base_l = np.asarray(self.base["lambda"], float)[self.dofs]
        b = math.log(1.0 - EQ18_MARGIN) - np.log(base_l * model_mass()[self.dofs] / base_kd)
        for j in range(m):
            if "lambda" in self.names:
                a[j, self.names.index("lambda") * m + j] = 1.0
            if "kd" in self.names:
                a[j, self.names.index("kd") * m + j] = -1.0
        return a, b

    def solve(self) -> dict:
        optimize = _scipy_optimize()
        x0 = np.zeros(self.n)
        start = self.response(x0)
        self.scale = max(start.itae, 1e-9)
        self.table1 = start
        a, b = self.eq18()
        constraints = [optimize.NonlinearConstraint(self.constraint, -np.inf,
                                                    [MAX_OVERSHOOT] * len(self.dofs) + [1.0],
                                                    jac=self.constraint_jac, hess=optimize.BFGS()),
                       optimize.LinearConstraint(a, -np.inf, b)]
        bound = self.settings.log_range
        self.result = None
        try:
            self.result = optimize.minimize(self.objective, x0, method="trust-constr", jac=self.objective_grad,
                                            hess=optimize.BFGS(), constraints=constraints,
                                            bounds=optimize.Bounds(-bound, bound, keep_feasible=True),
                                            options={"maxiter": 10 * self.budget, "gtol": 1e-6, "xtol": 1e-6})
        except _Budget:
            pass
        return self.report()

    def report(self) -> dict:
        x = self.best[1] if self.best[1] is not None else np.zeros(self.n)
        r = self.best[2] if self.best[2] is not None else self.responses[np.zeros(self.n).tobytes()]
        gains = self.gains(x)
        at_bound = [f"{name} {DOF_NAMES[d]} {'max' if x[k * len(self.dofs) + j] > 0 else 'min'}"
                    for k, name in enumerate(self.names) for j, d in enumerate(self.dofs)
                    if abs(x[k * len(self.dofs) + j]) >= self.settings.log_range - AT_BOUND]

        def describe(resp: StepResponse, g: dict) -> dict:
            return {"itae": resp.itae, "overshoot": {DOF_NAMES[d]: o for d, o in zip(self.dofs, resp.overshoot)},
                    "max_thrust": resp.max_thrust, "diverged": resp.diverged,
                    "eq18_margin": {DOF_NAMES[d]: float(eq18_margins(g)[d]) for d in self.dofs}}

        out = {"table1": describe(self.table1, self.base), "tuned": describe(r, gains),
               "feasible_found": self.best[1] is not None, "rollouts": self.rollouts,
               "multipliers": {f"{name} {DOF_NAMES[d]}": float(math.exp(x[k * len(self.dofs) + j]))
                               for k, name in enumerate(self.names) for j, d in enumerate(self.dofs)},
               "at_bounds": at_bound}
        if self.result is not None:
            out["solver"] = {"status": int(self.result.status), "message": str(self.result.message),
                             "iterations": int(self.result.nit)}
        else:
            out["solver"] = {"status": None, "message": "stopped at the evaluation budget"}
        return out


# --- running a tuning --------------------------------------------------------------------

@dataclasses.dataclass
class TuneResult:
    gains: dict
    document: dict  #: what the gains file holds
    interrupted: bool


def _version() -> str:
    from .._version import __version__

    return __version__


def tune(settings: TuneSettings, *, executor=None, quiet: bool = True, hook=None, stream=None) -> TuneResult:
    """Runs the tuning `settings` describe (checked); returns the gains and the file's
    document. Ctrl-C (KeyboardInterrupt) returns the best so far with interrupted=True.
    hook(evaluations, value), called after each evaluation, may raise KeyboardInterrupt."""
    settings.check()
    training_specs(settings)  # every run checked (t_end, durations) before any work
    for policy in _validation_policies(settings):
        validation_specs(settings, policy)
    if settings.method == "closed-loop":
        return _tune_closed_loop(settings, executor, quiet, hook, stream)
    return _tune_paper(settings, executor, quiet, hook, stream)


def _validation_policies(settings: TuneSettings) -> list:
    return [settings.policy, *[p for p in dict.fromkeys(settings.validation_policies) if p != settings.policy]]


def _closed_loop_report(gains: dict, settings: TuneSettings, executor, progress: Progress,
                        train_scores: tuple | None = None) -> dict:
    """Training and validation objectives of Table 1 and `gains`."""
    workers = settings.workers
    train = training_specs(settings)
    if train_scores is None:
        progress.say(f"scoring on the training set ({len(train)} runs each) ...")
        train_scores = tuple(score_gains([table1(), gains], train, executor=executor, workers=workers,
                                         engine=settings.engine))
    report = {"train": {"table1": train_scores[0], "tuned": train_scores[1], "runs": len(train),
                        "policy": settings.policy},
              "validation": {}}
    for policy in _validation_policies(settings):
        specs = validation_specs(settings, policy)
        progress.say(f"validating on {settings.validation_starts} held-out starts (seed {settings.validation_seed}), "
                     f"{policy}: {len(specs)} runs each ...")
        t1, tuned = score_gains([table1(), gains], specs, executor=executor, workers=workers, engine=settings.engine)
        report["validation"][policy] = {"table1": t1, "tuned": tuned, "runs": len(specs)}
    return report


def _runs_per_evaluation(settings: TuneSettings, specs: list) -> str:
    """'21 runs per evaluation (7 starts x 3 durations, rate-gate)': in still water the
    paper's start and the random ones, in real water the random cases alone."""
    per_duration = len(specs) // len(settings.durations)
    what = "starts" if settings.water == "still" else "real-water cases"
    return (f"{len(specs)} runs per evaluation ({per_duration} {what} x {len(settings.durations)} durations, "
            f"{settings.policy})")


def _tune_closed_loop(settings, executor, quiet, hook, stream) -> TuneResult:
    progress = Progress(quiet, stream=stream)
    specs = training_specs(settings)
    names = settings.tune
    n = 6 * len(names)
    progress.say(f"tturt tune: closed loop, {settings.optimizer}, {n} log-multipliers of {', '.join(names)} "
                 f"within +-{settings.log_range:g}; {_runs_per_evaluation(settings, specs)}; at most "
                 f"{settings.max_evaluations} evaluations")

    def evaluate(xs):
        return score_gains([scaled_gains(x, names) for x in xs], specs, executor=executor, workers=settings.workers,
                           engine=settings.engine)

    search = Search(evaluate, settings.max_evaluations, progress, hook)
    interrupted = False
    try:
        search(np.zeros(n))  # Table 1, evaluation 1
        _minimise(search, settings.optimizer, n, settings.log_range, settings.seed)
    except _Budget:
        pass
    except KeyboardInterrupt:
        interrupted = True
    value, x, score = search.best
    if x is None:  # interrupted before the first evaluation finished
        x, score = np.zeros(n), None
    gains = scaled_gains(x, names)
    table1_score = search.scores.get(np.zeros(n).tobytes())
    wall = progress.elapsed()
    if interrupted:
        progress.say(f"interrupted after {search.evaluations} evaluations ({wall:.1f} s): keeping the best gains "
                     f"so far (objective {value:.4f}); no validation")
        objective = {"train": {"table1": table1_score, "tuned": score, "runs": len(specs),
                               "policy": settings.policy}, "validation": None}
    else:
        try:
            objective = _closed_loop_report(gains, settings, executor, progress, (table1_score, score))
        except KeyboardInterrupt:
            interrupted = True
            progress.say("interrupted while validating: keeping the tuned gains, without validation")
            objective = {"train": {"table1": table1_score, "tuned": score, "runs": len(specs),
                                   "policy": settings.policy}, "validation": None}
    document = _document(settings, gains, objective, search.evaluations, wall, interrupted,
                         {"multipliers": {f"{name} {DOF_NAMES[d]}": float(math.exp(x[k * 6 + d]))
                                          for k, name in enumerate(names) for d in range(6)}})
    return TuneResult(gains, document, interrupted)


def _tune_paper(settings, executor, quiet, hook, stream) -> TuneResult:
    progress = Progress(quiet, stream=stream)
    gains = table1()
    reports = {}
    interrupted = False
    progress.say(f"tturt tune --method paper: per subsystem, minimise the step response's ITAE subject to overshoot "
                 f"<= {MAX_OVERSHOOT:.0%}, eq. 18 and |f| <= {settings.max_thrust:g} N, trust-constr, "
                 f"{len(settings.tune) * 3} log-multipliers of {', '.join(settings.tune)} within "
                 f"+-{settings.log_range:g}; at most {settings.max_evaluations} rollouts per subsystem")
    for subsystem in SUBSYSTEMS:
        progress.label = f"{subsystem}: "
        problem = PaperProblem(subsystem, gains, settings, settings.max_evaluations, progress, hook)
        try:
            reports[subsystem] = problem.solve()
        except KeyboardInterrupt:
            interrupted = True
            if problem.best[1] is not None or problem.responses:
                reports[subsystem] = problem.report()
        if subsystem in reports and reports[subsystem]["feasible_found"]:
            gains = problem.gains(problem.best[1])
        rep = reports.get(subsystem)
        if rep:
            progress.say(f"{subsystem}: ITAE {rep['table1']['itae']:.3f} (Table 1) -> {rep['tuned']['itae']:.3f} after "
                         f"{rep['rollouts']} rollouts ({rep['solver']['message']})")
        if interrupted:
            break
    progress.label = ""
    wall = progress.elapsed()
    rollouts = sum(r["rollouts"] for r in reports.values())
    if interrupted:
        progress.say(f"interrupted after {rollouts} rollouts ({wall:.1f} s): keeping the best feasible gains so far; "
                     "no closed-loop scoring")
        objective = {"subsystems": reports, "train": None, "validation": None}
    else:
        try:
            objective = {"subsystems": reports, **_closed_loop_report(gains, settings, executor, progress)}
        except KeyboardInterrupt:
            interrupted = True
            progress.say("interrupted while scoring in the closed loop: keeping the gains, without closed-loop scores")
            objective = {"subsystems": reports, "train": None, "validation": None}
    document = _document(settings, gains, objective, rollouts, wall, interrupted, {})
    return TuneResult(gains, document, interrupted)


def _document(settings, gains, objective, evaluations, wall, interrupted, extra) -> dict:
    method = {"closed-loop": "retuned on the switching closed loop",
              "paper": "tuned by the paper's method (per-subsystem ITAE, <= 10 % overshoot, eq. 18, trust-constr)"}
    return {
        "description": f"PD-SMC gains {method[settings.method]} by `tturt tune --method {settings.method}` "
                       "(eta order [x, y, z, roll, pitch, yaw])",
        "gains": gains,
        "method": settings.method,
        "objective": objective,
        "objective_definition": (
            f"mean over runs of (mean dimensionless error norm, {DIVERGED_NORM:g} if diverged) + {PENALTY:g} per "
            f"run not converged (every |e_i|/ref_i < 1 over the last {CONVERGENCE_WINDOW:g} s); {INFEASIBLE:g} "
            "if eq. 18 is broken"),
        "settings": settings.as_dict(),
        "evaluations": evaluations,
        "wall_time_s": round(wall, 1),
        "interrupted": interrupted,
        **extra,
        "tturt_version": _version(),
    }


# --- files --------------------------------------------------------------------------------

def check_writable(option: str, path) -> Path:
    """A file that can be written, checked before any long work (nothing is created)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a folder; give a file name")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"{option} {path}: the folder {folder} does not exist")
    if (path.exists() and not os.access(path, os.W_OK)) or not os.access(folder, os.W_OK):
        raise ValueError(f"{option} {path}: not writable")
    return path


def _json(value):
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_gains(path, document: dict) -> Path:
    path = Path(path)
    try:
        path.write_text(json.dumps(_json(document), indent=2) + "\n")
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def yaml_gains(gains: dict, comment: str = "") -> str:
    """`gains` as a tturt-controller configuration snippet (YAML, config/controller.yaml's
    layout): `controller:` / `gains:` with kp, kd, p, lambda and a, each number written
    with repr() so that it reads back exactly. It is a configuration by itself
    (tturt-controller --config FILE), or its `gains:` block replaces the one under
    `controller:` of a full configuration."""
    units = {"kp": "Kp, proportional: N/m (x, y, z), N m/rad (roll, pitch, yaw)",
             "kd": "Kd, derivative: N s/m (x, y, z), N m s/rad (roll, pitch, yaw); kd - lambda M > 0 (eq. 18)",
             "p": "P, sliding term amplitude: N (x, y, z), N m (roll, pitch, yaw)",
             "lambda": "Lambda, sliding surface s = e_dot + Lambda e: 1/s",
             "a": "a, switching function slope: s/m (x, y, z), s/rad (roll, pitch, yaw)"}
    lines = [f"# {line}" if line else "#" for line in comment.splitlines()] if comment else []
    lines += ["# Per-DOF gains, 6 numbers in eta order [x, y, z, roll, pitch, yaw]: a tturt-controller",
              "# configuration (tturt-controller --config FILE), or paste its gains: block over the one",
              "# under controller: of a full configuration (config/controller.yaml).",
              "controller:", "  gains:"]
    for name in GAIN_NAMES:
        values = as_vector(f"gains[{name!r}]", gains[name])
        lines += [f"    # {units[name]}", f"    {name}: [{', '.join(repr(float(v)) for v in values)}]"]
    return "\n".join(lines) + "\n"


# --- the command --------------------------------------------------------------------------

def _fmt(score: dict | None) -> str:
    if not score or score.get("objective") is None:
        return "-"
    text = f"{score['objective']:.3f}"
    if "runs" in score and score.get("runs"):
        text += f" ({score['converged']}/{score['runs']} conv"
        text += f", {score['diverged']} div)" if score.get("diverged") else ")"
    elif score.get("eq18") == "broken":
        text += " (eq. 18 broken)"
    return text


def format_report(document: dict) -> str:
    """The objectives of a gains file, as a few lines of text."""
    o = document["objective"]
    lines = [f"tturt tune --method {document['method']}: {document['evaluations']} evaluations in "
             f"{document['wall_time_s']:.1f} s" + (" (interrupted)" if document["interrupted"] else "")]
    for name, rep in (o.get("subsystems") or {}).items():
        t, u = rep["table1"], rep["tuned"]
        lines.append(f"  {name:10s} ITAE {t['itae']:.3f} (Table 1) -> {u['itae']:.3f}; overshoot "
                     + ", ".join(f"{k} {v:.1%}" for k, v in u["overshoot"].items())
                     + f"; max |f| {u['max_thrust']:.1f} N; at bounds: {', '.join(rep['at_bounds']) or 'none'}")
    lines.append("  objective = mean error norm + 10 per non-converged run      Table 1 -> result")
    train = o.get("train")
    if train:
        lines.append(f"  training   ({train['runs']} runs, {train['policy']}): {_fmt(train['table1'])} -> "
                     f"{_fmt(train['tuned'])}")
    for policy, rep in (o.get("validation") or {}).items():
        lines.append(f"  validation ({rep['runs']} runs, {policy}): {_fmt(rep['table1'])} -> {_fmt(rep['tuned'])}")
    return "\n".join(lines)
