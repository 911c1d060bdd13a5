"""tturt: switching PD / PD-SMC hovering control of the tilting-thruster underwater robot.

The compiled modules hold the model and the controller, in `tturt._ext` (the bottom
layer) and re-exported here: `tturt._core` (the dynamics, the switching controller, the
simulator, the parameter structs and their files), `tturt._node` (the daemons' logic, in
process) and `tturt._bus` (the live LCM bus). The package, by layer (import-linter holds them, pyproject.toml's [tool.importlinter]):

- `files`: `jsonio` (JSON of numbers and paths), `export` (the one CSV writer);
- `model`: `scenarios` (the paper's), `water` (real water's conditions);
- `run`: `simulation` (`simulate`, the vehicles, presets and gain sets, the checks of every
  argument), `runs` (`RunSpec`, `run_many`), `metrics` (the run metrics, the core's);
- `studies`: `sweep`, `stability_map` (`tturt map`), `tuning` (`tturt tune`), `plots`; each
  computes, stores and draws, none reads a command line;
- `vehicle`: `daemons` (where the daemons are, `LcmBus`), `sil`, `lcmlog` (logs and their
  metrics), `replay`, `keys` (signing keys), `config` (the daemon's files);
- `cli`: the `tturt` command line, on top: `cli.args` (the options' shared helpers) and one
  module per command (`cli.map`, `cli.tune`, `cli.config`, ...);
- `msgs` (the LCM types, generated) and `_ext` (the compiled modules) at the bottom.

The flat names of tturt 0.3 (`tturt.simulation`, `tturt.sweep`, ...) still import, with a
DeprecationWarning, for one release (`tturt._moved`).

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
from .run.runs import RunOutcome, RunSpec, run_many
from .model.scenarios import PAPER_TILT_DURATIONS, SCENARIOS, Scenario
from .run.simulation import ALLOWABLE_DIMLESS, CONVERGENCE_WINDOW, SimulationResult, simulate
from .studies.sweep import Case, CaseResult, sweep
from . import _moved

_moved.install()  # tturt.simulation, tturt.sweep, ...: the old paths, for one release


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
