"""The commands' shared options and parser: scenarios, plant options, policy options, exit codes."""
from __future__ import annotations

import argparse
import math
import os
from pathlib import Path


from ..model.scenarios import DEG, SCENARIOS
from ..model.library import PRESETS
from ..model.names import LAW_TERMS, SWITCHING_POLICIES, TILT_ALLOCATIONS
from ..model.water import WATERS
from ..run.runs import ENGINES, RunSpec
from .args import (MAX_ANGLE_DEG, check_pose, check_tilt_duration, default, given,
                      simulate_default)


#: Exit codes, the same for simulate, sweep, map and sil (documented in `tturt --help`).
EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_NOT_CONVERGED = 0, 1, 2, 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a Ctrl-C


EXIT_CODES = ("exit codes: 0 done (simulate, sil: converged; sweep, map, tune: every run made, non-convergence is "
              "their result; replay: the commands are the logged ones), 1 a process failed, 2 bad input (one line on "
              "stderr), 3 not converged or diverged (simulate, sil), or commands that differ (replay), 130 interrupted (Ctrl-C: "
              "what was finished is kept)")


def output_session(out, tool: str, force: bool = False, option: str = "--out"):
    """The `option` folder (--out) as tool's output folder for the command (files.outputs:
    a lock, a manifest, no file of another's overwritten unless --force), or nothing
    without one."""
    import contextlib

    from ..files.outputs import output_folder
    from ..run.runs import check_output_folder

    if not out:
        return contextlib.nullcontext()
    made = not Path(out).exists()
    return output_folder(check_output_folder(out, option), tool, force=force, made=made)


def add_force_option(parser: argparse.ArgumentParser, also: str = "") -> None:
    parser.add_argument("--force", action="store_true",
                        help="write into an --out folder that holds files tturt did not write there" + also)


def add_engine_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--engine", choices=list(ENGINES), default="auto",
                        help="batched: runs advance together in the core's SIMD lanes, each identical to its "
                             "scalar run; scalar: one after another (default: %(default)s, batched for a chunk of "
                             "two runs or more)")


def scenario_argument(text: str) -> str:
    """--scenario: a paper scenario's name or a scenario file (YAML or JSON)."""
    if text in SCENARIOS:
        return text
    path = Path(text)
    if path.suffix in (".yaml", ".yml", ".json") or os.sep in text or path.is_dir():
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: is a folder, not a scenario file")
        if not path.exists():  # a FIFO or a device exists: the reader refuses it, naming what it is
            raise argparse.ArgumentTypeError(f"{text}: no such scenario file")
        return text
    raise argparse.ArgumentTypeError(f"{text!r} is neither one of the paper's scenarios ({', '.join(sorted(SCENARIOS))}) "
                                     "nor a scenario file (.yaml, .yml or .json)")


def is_scenario_file(name: str) -> bool:
    return name not in SCENARIOS


def add_scenario_options(parser: argparse.ArgumentParser, what: str = "start and set point") -> None:
    parser.add_argument("--scenario", type=scenario_argument, default=default("simulation"), metavar="NAME|FILE",
                        help=f"{what}: one of the paper's scenarios ({', '.join(sorted(SCENARIOS))}), or a scenario "
                             "file (YAML or JSON, see tturt simulate --write-spec and docs/parameters.md), or a "
                             "tturt simulate --json report; the options "
                             "given besides it override it (default: %(default)s)")
    from ..model.library import VEHICLES

    parser.add_argument("--vehicle", metavar="NAME|FILE",
                        help=f"the vehicle: {', '.join(VEHICLES)} (shipped) or a vehicle file (YAML) "
                             "(default: the scenario's, tturt)")


#: Python argument names in error messages -> the command-line options that set them.
_OPTION_NAMES = {"thrust_time_constant": "--thrust-lag", "thrust_deadband": "--thrust-deadband", "eta_noise_std": "--eta-noise",
                 "nu_noise_std": "--nu-noise", "max_thrust": "--max-thrust", "cg_offset": "--cg-offset",
                 "body_wrench": "--body-wrench", "tilt_duration": "--tilt-duration", "t_end": "--t-end",
                 "control_period": "--control-period", "record_every": "--record-every", "eta0": "--eta0",
                 "eta_d": "--eta-d"}


def option_message(message: str) -> str:
    """A message that starts with a Python argument's name, told with the option's name."""
    import re

    match = re.match(r"([a-z_0-9]+)\b", message)
    if match and match.group(1) in _OPTION_NAMES:
        return _OPTION_NAMES[match.group(1)] + message[match.end():]
    return message


def noise_std(option: str, values) -> list:
    """(linear std, angular std in degrees) from a command line -> simulate()'s 6 stds (SI, rad)."""
    linear, angular = values
    if not (math.isfinite(linear) and math.isfinite(angular)) or min(linear, angular) < 0:
        raise ValueError(f"{option}: the stds must be finite and >= 0, got {linear:g} {angular:g}")
    if angular > MAX_ANGLE_DEG:
        raise ValueError(f"{option}: angle std {angular:g} deg exceeds {MAX_ANGLE_DEG:g} deg; angles are in degrees")
    return [float(linear)] * 3 + [math.radians(angular)] * 3


def plant_options_from_args(args) -> dict:
    """simulate()'s disturbance and thruster arguments from the shared command-line
    options: those given (the others keep the scenario's values)."""
    options = {}
    for dest, name in (("cg_offset", "cg_offset"), ("current", "current"), ("body_wrench", "body_wrench"),
                       ("max_thrust", "max_thrust"), ("thrust_lag", "thrust_time_constant"),
                       ("thrust_deadband", "thrust_deadband"),
                       ("failed_thrusters", "failed_thrusters"), ("vehicle", "vehicle")):
        value = getattr(args, dest, None)
        if given(value):
            options[name] = value
    if given(getattr(args, "eta_noise", None)):
        options["eta_noise_std"] = noise_std("--eta-noise", args.eta_noise)
    return options


def sensor_options_from_args(args) -> dict:
    """tturt sil's state delay and link faults, for the scenario's sensors section."""
    sensors, faults = {}, {}
    if args.sensor_delay is not None:
        sensors["delay"] = args.sensor_delay
    for dest, key in (("loss", "loss"), ("duplicate", "duplicate"), ("reorder", "reorder"), ("fault_seed", "seed")):
        if getattr(args, dest) is not None:
            faults[key] = getattr(args, dest)
    if args.burst is not None:
        faults["burst"], length = args.burst
        if length != int(length) or length < 1:
            raise ValueError(f"--burst: N must be a whole number >= 1, got {length:g}")
        faults["burst_length"] = int(length)
    if faults:
        sensors["faults"] = faults
    return sensors


def add_plant_options(parser: argparse.ArgumentParser) -> None:
    """The disturbance and thruster options, by the same names in simulate and sweep (and tturt-sim)."""
    parser.add_argument("--max-thrust", type=float, default=simulate_default("max_thrust"),
                        help="N per thruster (inf: no limit)")
    parser.add_argument("--thrust-lag", type=float, default=simulate_default("thrust_time_constant"),
                        help="first-order thrust time constant, s")
    parser.add_argument("--thrust-deadband", type=float, default=simulate_default("thrust_deadband"),
                        help="N: a smaller |command| gives no thrust (default: none)")
    parser.add_argument("--failed-thrusters", "--failed", type=int, nargs="*", default=default([]), metavar="I",
                        help="failed thrusters, indices 0..3, e.g. --failed-thrusters 0 2")
    parser.add_argument("--cg-offset", type=float, nargs=3, metavar=("XG", "YG", "ZG"),
                        help="m (default: the scenario's)")
    parser.add_argument("--current", type=float, nargs=3, metavar=("N", "E", "D"),
                        help="earth-frame current, m/s (default: none)")
    parser.add_argument("--body-wrench", type=float, nargs=6, metavar=("X", "Y", "Z", "K", "M", "N"),
                        help="constant body-frame disturbance, N and N m (default: none)")
    parser.add_argument("--eta-noise", type=float, nargs=2, metavar=("M", "DEG"),
                        help="sensor noise std on eta: positions in m, angles in degrees (default: none)")


def _angles_from_degrees(values):
    return [v * DEG if i >= 3 else v for i, v in enumerate(values)]


def base_spec_options(args) -> dict:
    """The run's base: a paper scenario's start, set point and options, or a scenario file."""
    if is_scenario_file(args.scenario):  # a scenario file, or a run specification of tturt 0.1
        return RunSpec.load(args.scenario).kwargs()
    scenario = SCENARIOS[args.scenario]
    return {"eta0": scenario.eta0, "eta_d": scenario.eta_d, **scenario.options}


def spec_from_args(args) -> RunSpec:
    """The run `tturt simulate`'s options describe: a scenario (a paper one or a file, or
    --spec FILE's) with the options given on the command line."""
    check_pose("--eta0", args.eta0)
    check_pose("--eta-d", args.eta_d)
    if given(args.tilt_duration):
        check_tilt_duration("--tilt-duration", args.tilt_duration)
    options = base_spec_options(args) if not args.spec else RunSpec.load(args.spec).kwargs()
    if args.eta0 is not None:
        options["eta0"] = _angles_from_degrees(args.eta0)
    if args.eta_d is not None:
        options["eta_d"] = _angles_from_degrees(args.eta_d)
    for dest, name in (("controller", "controller"), ("tilt_duration", "tilt_duration"), ("t_end", "t_end"),
                       ("control_period", "control_period"), ("step", "step"),
                       ("switching_function", "switching_function"), ("seed", "seed"),
                       ("restrict_xy_in_vertical", "restrict_xy_in_vertical"),
                       ("switching_policy", "switching_policy"), ("tilt_control", "tilt_control"),
                       ("tilt_allocation", "tilt_allocation"),
                       ("controller_failed", "controller_failed_thrusters"), ("gains", "gains")):
        if given(getattr(args, dest)):
            options[name] = getattr(args, dest)
    if given(args.nu_noise):
        options["nu_noise_std"] = noise_std("--nu-noise", args.nu_noise)
    if args.policy_option:
        options["policy_options"] = _policy_options(args.policy_option)
    if args.law_term:
        options["law_terms"] = _law_terms(args.law_term)
    for dest in ("preset", "water"):
        if given(getattr(args, dest)):
            options[dest] = getattr(args, dest)
    options.update(plant_options_from_args(args))
    return RunSpec(**options)


def _policy_options(items) -> dict:
    """["gate=0.2", ...] -> {"gate": 0.2}; the core checks that each belongs to the policy."""
    options = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        try:
            options[key.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not key.strip():
            raise ValueError(f"--policy-option expects KEY=NUMBER, got {item!r}")
    return options


def _law_terms(items) -> dict:
    """["observer_bandwidth=1", "restoring=true"] -> the law_terms mapping (the core checks the values)."""
    terms = {}
    for item in items or ():
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or not key or not value:
            raise ValueError(f"--law-term expects KEY=VALUE, got {item!r}")
        if key not in LAW_TERMS:
            raise ValueError(f"--law-term {key}: unknown law term; the terms: {', '.join(LAW_TERMS)}")
        if isinstance(LAW_TERMS[key], bool):
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError(f"--law-term {key}: expects true or false, got {value!r}")
            terms[key] = value.lower() in ("true", "1")
        else:
            try:
                terms[key] = float(value)
            except ValueError:
                raise ValueError(f"--law-term {key}: expects a number, got {value!r}") from None
    return terms


def add_water_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--water", choices=list(WATERS), default=simulate_default("water"),
                        help="the plant's conditions: still (the paper's) or realistic (60 N thrusters with a "
                             "0.15 s lag, a current, a bottom-heavy CG, noise, model error; drawn from --seed; "
                             "the options given override them; docs/real-water.md) (default: %(default)s)")


def add_policy_options(parser: argparse.ArgumentParser) -> None:
    names = ", ".join(SWITCHING_POLICIES)
    parser.add_argument("--preset", metavar="NAME|FILE",
                        help=f"a controller preset ({', '.join(PRESETS)}, or a YAML file): law, terms, policy, "
                             "tilt control and gains; the options given override it")
    parser.add_argument("--law-term", action="append", metavar="KEY=VALUE",
                        help=f"a term of the law, repeatable ({', '.join(LAW_TERMS)})")
    parser.add_argument("--switching-policy", choices=list(SWITCHING_POLICIES),
                        default=simulate_default("switching_policy"), metavar="NAME",
                        help=f"when to switch configurations: {names} (default: %(default)s)")
    options = "; ".join(f"{name}: " + (", ".join(o["name"] for o in entry["options"]) or "none")
                        for name, entry in SWITCHING_POLICIES.items())
    parser.add_argument("--policy-option", action="append", metavar="KEY=VALUE",
                        help=f"an option of the chosen policy, repeatable ({options})")
    add_tilt_options(parser)
    parser.add_argument("--gains", default=None, help="'table1' (default), 'tuned', or a gains JSON file")


def add_tilt_options(parser: argparse.ArgumentParser) -> None:
    """--tilt-control and --tilt-allocation (None where not given: the scenario's or preset's)."""
    parser.add_argument("--tilt-control", action="store_true", default=None,
                        help="control through B(alpha)^+ while tilting (thrusters that may thrust while rotating)")
    parser.add_argument("--tilt-allocation", choices=list(TILT_ALLOCATIONS), default=None, metavar="NAME",
                        help="with --tilt-control, the allocation while the servo moves: "
                             f"{', '.join(TILT_ALLOCATIONS)} (default: least-squares)")


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_restrict_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--restrict-xy-in-vertical", action="store_true",
                        help="the paper's simplification: x, y held while the thrusters are vertical "
                             "(default: the full coupled 6-DOF model)")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: `tturt simulate: error: ... (see tturt simulate --help)`,
    and no abbreviated options (`--duration` is not `--durations`: a typo is an error)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        """argparse's, but an unknown option is told by the subcommand it was given to
        (`tturt simulate: error: unrecognized arguments: ... (see tturt simulate --help)`)."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            self.chosen(parsed).error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed

    def chosen(self, parsed) -> argparse.ArgumentParser:
        """The (sub)command parser that `parsed` went to last: tturt log plot's, say."""
        parser: argparse.ArgumentParser = self
        while True:
            action = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
            name = getattr(parsed, action.dest, None) if action is not None else None
            if name not in (action.choices if action is not None else {}):
                return parser
            parser = action.choices[name]


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Every option's default in --help, unless its text already states it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" not in text and action.default is not None and action.default is not False
                and action.default is not argparse.SUPPRESS and action.option_strings and action.nargs != 0):
            default = action.default
            if isinstance(default, (list, tuple)):
                shown = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in default) or "none"
            else:
                shown = f"{default:g}" if isinstance(default, float) else str(default)
            text += f" (default: {shown.replace('%', '%%')})"
        return text


def _use_defaults_formatter(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = DefaultsHelpFormatter
    for action in parser._actions:
        if (action.help is None and action.option_strings and action.nargs != 0
                and isinstance(action.default, (str, int, float)) and not isinstance(action.default, bool)):
            action.help = "(default: %(default)s)"  # argparse shows no line for an option without help
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _use_defaults_formatter(sub)
