"""tturt: switching PD / PD-SMC hovering control of the tilting-thruster underwater robot.

The compiled modules hold the model and the controller, in `tturt._ext` (the bottom
layer) and re-exported here: `tturt._core` (the dynamics, the switching controller, the
simulator, the parameter structs and their files), `tturt._node` (the daemons' logic, in
process) and `tturt._bus` (the live LCM bus). The package, by layer (import-linter holds them, pyproject.toml's [tool.importlinter]):

- leaves: `scenarios` (the paper's), `water` (real water), `metrics`, `jsonio`, `export`,
  `keys`, `msgs` (the LCM types);
- the engine: `simulation` (`simulate`, the vehicles, presets and gain sets), `daemons`
  (where the daemons are, `LcmBus`);
- the spec layer: `runs` (`RunSpec`, `run_many`), `lcmlog` (logs and their metrics);
- studies and tools: `sweep`, `stability_map`, `tuning`, `plots`, `sil`, `replay`,
  `config` (each computes, stores and draws; none reads a command line);
- `cli`: the `tturt` command line, on top: `cli.args` (the options' shared helpers) and one
  module per command (`cli.map`, `cli.tune`, `cli.config`, ...).

Exported here: `simulate`, `RunSpec`, `run_many`, `sweep`, the paper's `SCENARIOS`, and the
core's main types.
"""
from ._ext import _bus, _core, _node  # tturt._core, tturt._node, tturt._bus
from ._version import __version__
from ._ext._core import (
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
