"""tturt: switching PD / PD-SMC hovering control of the tilting-thruster underwater robot.

The C++ core (`tturt._core`) holds the model, the controller and the simulator;
this package adds the `simulate` contract, the paper's scenarios and sweep, and plots.
"""
from . import _core
from ._version import __version__
from ._core import (
    Configuration,
    ControlLaw,
    ControllerParams,
    ControllerState,
    Gains,
    Plant,
    PlantParams,
    PlantState,
    SwitchingController,
    SwitchingFunction,
    TiltServo,
    TiltServoParams,
    TiltServoState,
    VehicleParams,
    jacobian,
    rotation,
    thrust_matrix,
)
from .runs import RunOutcome, RunSpec, run_many
from .scenarios import PAPER_TILT_DURATIONS, SCENARIOS, Scenario
from .simulation import ALLOWABLE_DIMLESS, CONVERGENCE_WINDOW, SimulationResult, simulate
from .sweep import Case, CaseResult, sweep


__all__ = [
    "ALLOWABLE_DIMLESS",
    "CONVERGENCE_WINDOW",
    "Case",
    "CaseResult",
    "Configuration",
    "ControlLaw",
    "ControllerParams",
    "ControllerState",
    "Gains",
    "PAPER_TILT_DURATIONS",
    "Plant",
    "RunOutcome",
    "RunSpec",
    "PlantParams",
    "PlantState",
    "SCENARIOS",
    "Scenario",
    "SimulationResult",
    "SwitchingController",
    "SwitchingFunction",
    "TiltServo",
    "TiltServoParams",
    "TiltServoState",
    "VehicleParams",
    "jacobian",
    "rotation",
    "run_many",
    "simulate",
    "sweep",
    "thrust_matrix",
]
