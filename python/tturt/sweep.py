"""The paper's sweep: PD and PD-SMC over tilting durations, one C++ run per case.

Runs go to a thread pool: the C++ simulator releases the GIL, so workers run in
parallel without process start-up costs. No printing here; pass `on_done` for progress.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

from .scenarios import PAPER_TILT_DURATIONS, SCENARIOS, paper_expects_convergence
from .simulation import CONTROLLERS, SimulationResult, as_duration, choice, simulate

DEFAULT_CONTROLLERS = ("pd", "pdsmc")


@dataclass(frozen=True)
class Case:
    scenario: str
    controller: str
    tilt_duration: float


@dataclass(frozen=True)
class CaseResult:
    case: Case
    result: SimulationResult
    wall_time: float  #: s

    def record(self) -> dict:
        """The row of results.json / results.csv."""
        expected = paper_expects_convergence(self.case.scenario, self.case.controller, self.case.tilt_duration)
        return {
            "scenario": self.case.scenario,
            "controller": self.case.controller,
            "tilt_duration": self.case.tilt_duration,
            **self.result.metrics(),
            "paper_claim": SCENARIOS[self.case.scenario].claim(self.case.controller, self.case.tilt_duration),
            "paper_converged": expected,
            "t_end": self.result.options["t_end"],
            "restrict_xy_in_vertical": self.result.options["restrict_xy_in_vertical"],
            "wall_time_s": self.wall_time,
        }


def run_case(case: Case, **options) -> CaseResult:
    scenario = SCENARIOS[case.scenario]
    start = time.perf_counter()
    result = simulate(scenario.eta0, scenario.eta_d, controller=case.controller,
                      tilt_duration=case.tilt_duration, **{**scenario.options, **options})
    return CaseResult(case, result, time.perf_counter() - start)


def sweep(
    scenario: str = "simulation",
    *,
    controllers: Sequence[str] = DEFAULT_CONTROLLERS,
    tilt_durations: Iterable[float] = PAPER_TILT_DURATIONS,
    workers: int = 1,
    on_done: Callable[[CaseResult], None] | None = None,
    **options,
) -> list[CaseResult]:
    """Runs every (controller, tilt_duration) case of `scenario`; returns them in
    controller-then-duration order. `options` go to tturt.simulate (e.g. t_end)."""
    choice("scenario", scenario, SCENARIOS)
    # Once each (to the microsecond: 0.3 and 0.1 + 0.2 are one case), -0.0 as 0.
    durations = list(dict.fromkeys(round(as_duration("tilt_duration", d), 6) + 0.0 for d in tilt_durations))
    if not durations:
        raise ValueError("tilt_durations must not be empty")
    if not controllers:
        raise ValueError("controllers must not be empty")
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    controllers = list(dict.fromkeys(controllers))
    for controller in controllers:
        choice("controller", controller, CONTROLLERS)
    cases = [Case(scenario, c, d) for c in controllers for d in durations]
    done: dict[Case, CaseResult] = {}
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_case, case, **options) for case in cases]
        for future in as_completed(futures):
            result = future.result()
            done[result.case] = result
            if on_done is not None:
                on_done(result)
    return [done[case] for case in cases]
