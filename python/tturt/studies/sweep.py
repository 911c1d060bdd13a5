"""The sweep: controller variants (law + switching policy) over tilting durations, one
C++ run per case.

Each case is a tturt.RunSpec run through tturt.run_many: a thread pool by default (the
C++ simulator releases the GIL), or a Dask cluster. No printing here; pass `on_done` for
progress.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from ..model.scenarios import PAPER_TILT_DURATIONS, SCENARIOS, paper_expects_convergence
from ..run.runs import RunSpec, run_many
from ..model.checks import as_duration, choice
from ..model.library import GAIN_SETS, PRESET_GAINS, check_preset_gains, load_gains, load_preset
from ..model.names import CONTROLLERS, LAW_DISPLAY, SWITCHING_POLICIES, policy_name
from ..run.simulation import SimulationResult

#: The paper's tilting durations and beyond them, s.
SWEEP_TILT_DURATIONS = PAPER_TILT_DURATIONS + (2.0, 2.5, 3.0, 3.5)
#: (controller, switching policy, gain set): the paper's PD and PD-SMC (Table 1), and
#: PD-SMC with the policies that hold beyond the paper's 1.5 s, with the gains retuned on
#: the closed loop (tools/tune_gains.py).
DEFAULT_VARIANTS = (("pd", "paper", "table1"), ("pdsmc", "paper", "table1"),
                    ("pdsmc", "predictive", "tuned"), ("pdsmc", "rate-gate", "tuned"))
#: Kept for callers that name controllers only: each with the paper's rule.
DEFAULT_CONTROLLERS = ("pd", "pdsmc")


def variant_label(controller: str, policy: str, gains: str = "table1") -> str:
    law = LAW_DISPLAY.get(controller, controller)
    label = law if policy == "paper" else f"{law} + {policy}"
    gains = Path(gains).stem if gains not in (*GAIN_SETS, PRESET_GAINS) else gains
    return label if gains == "table1" else f"{label} ({gains} gains)"


def variant_key(controller: str, policy: str, gains: str = "table1") -> str:
    """A file-name-safe key: 'pdsmc' for the paper's rule and Table 1, else e.g.
    'pdsmc-predictive-tuned'."""
    gains = Path(gains).stem if gains not in (*GAIN_SETS, PRESET_GAINS) else gains  # a file: its name
    return "-".join([controller] + ([policy] if policy != "paper" else []) + ([gains] if gains != "table1" else []))


def milliseconds(seconds: float) -> str:
    """A tilting duration in ms as text: '300', '1500', '300.4', '3500.125'. Whole
    milliseconds without decimals (the names of tturt 0.1), others with the decimals they
    need down to the microsecond, the resolution at which sweep() tells durations apart:
    two distinct durations of a sweep never share it."""
    text = f"{seconds * 1000.0:.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def duration_tag(seconds: float) -> str:
    """A file-name-safe tag of a tilting duration: '300ms', '300.4ms' (see milliseconds)."""
    return f"{milliseconds(seconds)}ms"


def run_key(case: "Case") -> str:
    """The key of a case's trajectory in runs.npz: 'pdsmc-predictive-tuned_1500ms'.
    Distinct cases of one sweep have distinct keys."""
    return f"{variant_key(*case.variant)}_{duration_tag(case.tilt_duration)}"


#: The arrays of a trajectory that runs.npz keeps, as f"{run_key(case)}/{name}".
TRAJECTORY_ARRAYS = ("t", "eta", "nu", "alpha", "thrust", "configuration", "tilting", "dimless")


def trajectory_arrays(results: Sequence["CaseResult"]) -> dict:
    """Every trajectory of a sweep, for np.savez (runs.npz): f"{run_key(case)}/{name}" ->
    array. Raises if two cases would share a key (nothing computed is silently lost)."""
    arrays = {}
    for r in results:
        key = run_key(r.case)
        if f"{key}/t" in arrays:
            raise ValueError(f"two runs of the sweep share the key {key!r}")
        for name in TRAJECTORY_ARRAYS:
            arrays[f"{key}/{name}"] = getattr(r.result, name)
    return arrays


def parse_variant(text: str, preset: Any = None) -> tuple[str, str, str]:
    """'pdsmc/predictive/tuned' -> (controller, policy, gains), checked. 'pd' alone: the
    paper's rule; gains left out: Table 1's, or the preset's (PRESET_GAINS) under `preset`."""
    parts = text.split("/")
    if len(parts) > 3 or not parts[0]:
        raise ValueError(f"a variant is LAW[/POLICY[/GAINS]], e.g. pdsmc/predictive/tuned, got {text!r}")
    gains = "table1" if preset is None else PRESET_GAINS
    controller, policy, gains = (parts + ["paper", gains][len(parts) - 1:])[:3]
    check_variant(controller, policy, gains, preset)
    return controller, policy, gains


def check_variant(controller: str, policy: str, gains: str, preset: Any = None) -> None:
    choice("controller", controller, CONTROLLERS)
    choice("switching_policy", policy, SWITCHING_POLICIES)
    check_preset_gains(gains, preset)
    if gains != PRESET_GAINS and gains not in GAIN_SETS:
        if not Path(gains).is_file():
            raise ValueError(f"unknown gains {gains!r}; choose one of {list(GAIN_SETS)} or a gains JSON file")
        load_gains(gains)  # a readable gains file, or a ValueError naming it


@dataclass(frozen=True)
class Case:
    scenario: str
    controller: str
    tilt_duration: float
    switching_policy: str = "paper"
    gains: str = "table1"

    @property
    def variant(self) -> tuple[str, str, str]:
        return self.controller, self.switching_policy, self.gains


@dataclass(frozen=True)
class CaseResult:
    case: Case
    result: SimulationResult
    wall_time: float  #: s

    def record(self) -> dict:
        """The row of results.json / results.csv (deterministic: no timing)."""
        c = self.case
        paper = (c.switching_policy == "paper" and c.gains == "table1" and c.scenario in SCENARIOS
                 and self.result.spec.vehicle in (None, "tturt")  # the paper's claims are of its TTURT
                 and self.result.spec.preset is None)  # and of its law
        scenario = self.result.spec.scenario_of()
        return {
            "scenario": c.scenario,
            "controller": c.controller,
            "switching_policy": c.switching_policy,
            "gains": c.gains,
            "tilt_duration": c.tilt_duration,
            **self.result.metrics(),
            "paper_claim": SCENARIOS[c.scenario].claim(c.controller, c.tilt_duration) if paper else "beyond the paper",
            "paper_converged": paper_expects_convergence(c.scenario, c.controller, c.tilt_duration) if paper else None,
            "t_end": scenario.simulation.t_end,
            "restrict_xy_in_vertical": scenario.plant.restrict_xy_in_vertical,
        }


def case_spec(case: Case, **options) -> RunSpec:
    """The run of a case: its scenario (start, set point, CG offset), its variant, `options`
    (with options' preset, a variant's gains PRESET_GAINS are the preset's)."""
    gains = {} if case.gains == PRESET_GAINS else {"gains": case.gains}
    return RunSpec.from_scenario(case.scenario, controller=case.controller, tilt_duration=case.tilt_duration,
                                 switching_policy=case.switching_policy, **gains, **options)


def preset_variant(preset: Any) -> tuple[str, str, str]:
    """The variant a preset is: its law, its policy, its gains (PRESET_GAINS)."""
    params = load_preset(preset)
    law = next(name for name, entry in CONTROLLERS.items() if entry == params.law)
    return law, policy_name(params.policy), PRESET_GAINS


def sweep(
    scenario: str = "simulation",
    *,
    variants: Sequence[tuple[str, ...]] | None = None,
    controllers: Sequence[str] | None = None,
    tilt_durations: Iterable[float] = SWEEP_TILT_DURATIONS,
    workers: int = 1,
    executor: Any = None,
    on_done: Callable[[int], None] | None = None,
    engine: str = "auto",
    **options,
) -> list[CaseResult]:
    """Runs every (variant, tilt_duration) case of `scenario` (a paper scenario's name or
    a scenario file); returns them in
    variant-then-duration order. variants: (controller, switching policy[, gain set])
    (default DEFAULT_VARIANTS, or the preset's own with options' preset; a variant naming
    no gains takes the preset's); controllers: shorthand for each with the paper's rule.
    executor, engine: as tturt.run_many's (a Dask Client, say). on_done(runs done) for progress.
    `options` go to tturt.simulate (e.g. t_end)."""
    if scenario not in SCENARIOS:
        RunSpec.from_scenario(scenario)  # a readable, valid scenario file, or a ValueError naming it
    # Once each (to the microsecond: 0.3 and 0.1 + 0.2 are one case), -0.0 as 0.
    durations = list(dict.fromkeys(round(as_duration("tilt_duration", d), 6) + 0.0 for d in tilt_durations))
    if not durations:
        raise ValueError("tilt_durations must not be empty")
    if variants is not None and controllers is not None:
        raise ValueError("give variants or controllers, not both")
    if controllers is not None:
        variants = [(c, "paper") for c in controllers]
    preset = options.get("preset")
    if variants is None:
        variants = DEFAULT_VARIANTS if preset is None else [preset_variant(preset)]
    gains = "table1" if preset is None else PRESET_GAINS  # a variant's, when it names none
    variants = [tuple(v) + ("paper", gains)[len(v) - 1:] if 1 <= len(v) < 3 else tuple(v) for v in variants]
    variants = list(dict.fromkeys(variants))
    if not variants:
        raise ValueError("variants (or controllers) must not be empty")
    for variant in variants:
        if len(variant) != 3:
            raise ValueError(f"a variant is (controller, switching policy, gains), got {variant!r}")
        check_variant(*variant, preset=preset)
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    cases = [Case(scenario, c, d, p, g) for c, p, g in variants for d in durations]
    specs = [case_spec(case, **options) for case in cases]
    progress = (lambda done, total: on_done(done)) if on_done is not None else False
    outcomes = run_many(specs, workers=workers, executor=executor, keep_results=True, progress=progress,
                        engine=engine)
    return [CaseResult(case, o.result, o.wall_time) for case, o in zip(cases, outcomes)]
