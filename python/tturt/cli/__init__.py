"""The `tturt` command line: the paper's sweep, single runs, and their figures."""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from ..scenarios import DEG, PAPER_TILT_DURATIONS, SCENARIOS
from ..simulation import NAMES, CONTROLLERS, CONVERGENCE_WINDOW, LAW_DISPLAY, LAW_TERMS, PRESETS, SWITCHING_FUNCTIONS, SWITCHING_POLICIES
from ..water import WATERS
from ..export import CSV_LINE_END
from ..runs import RunSpec, check_output_folder, to_json
from .args import (MAX_ANGLE_DEG, MAX_POSITION, MAX_TILT_DURATION, check_output_file, check_pose,  # noqa: F401
                      check_tilt_duration, default, given, simulate_default)
from ..sweep import (DEFAULT_VARIANTS, PRESET_GAINS, SWEEP_TILT_DURATIONS, check_variant, parse_variant, preset_variant,
                    sweep, trajectory_arrays)

#: Exit codes, the same for simulate, sweep, map and sil (documented in `tturt --help`).
EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_NOT_CONVERGED = 0, 1, 2, 3
EXIT_CODES = ("exit codes: 0 done (simulate, sil: converged; sweep, map, tune: every run made, non-convergence is "
              "their result; replay: the commands are the logged ones), 1 a process failed, 2 bad input (one line on "
              "stderr), 3 not converged or diverged (simulate, sil), or commands that differ (replay)")
def scenario_argument(text: str) -> str:
    """--scenario: a paper scenario's name or a scenario file (YAML or JSON)."""
    if text in SCENARIOS:
        return text
    path = Path(text)
    if path.suffix in (".yaml", ".yml", ".json") or os.sep in text or path.is_dir():
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: is a folder, not a scenario file")
        if not path.is_file():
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
    from ..simulation import VEHICLES

    parser.add_argument("--vehicle", metavar="NAME|FILE",
                        help=f"the vehicle: {', '.join(VEHICLES)} (shipped) or a vehicle file (YAML) "
                             "(default: the scenario's, tturt)")


#: Python argument names in error messages -> the command-line options that set them.
_OPTION_NAMES = {"thrust_time_constant": "--thrust-lag", "eta_noise_std": "--eta-noise",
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


TABLE_COLUMNS = ("controller", "switching", "gains", "T_tilt [ms]", "converged", "final max |d|", "mean |d| norm", "switches", "paper")


def format_table(records: list[dict]) -> str:
    rows = [TABLE_COLUMNS]
    for r in records:
        rows.append((
            LAW_DISPLAY.get(r["controller"], r["controller"]),
            r.get("switching_policy", "paper"),
            r.get("gains", "table1"),
            f"{r['tilt_duration'] * 1000:.0f}",
            "yes" if r["converged"] else ("DIVERGED" if r["diverged"] else "no"),
            f"{r['final_max_dimless']:.3f}",
            f"{r['mean_error_norm']:.3f}",
            str(r["switches"]),
            r["paper_claim"],
        ))
    widths = [max(len(row[i]) for row in rows) for i in range(len(TABLE_COLUMNS))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def format_comparison(records: list[dict]) -> str:
    """PD-SMC's mean error norm relative to PD per tilting duration (the paper's Fig 9 claim)."""
    by_key = {(r["controller"], r["tilt_duration"]): r for r in records
              if r.get("switching_policy") == "paper" and r.get("gains") == "table1"}
    lines = []
    for duration in sorted({r["tilt_duration"] for r in records}):
        pd, smc = by_key.get(("pd", duration)), by_key.get(("pdsmc", duration))
        if not (pd and smc):
            continue
        failed = [name for name, r in (("PD", pd), ("PD-SMC", smc))
                  if r["diverged"] or not math.isfinite(r["mean_error_norm"])]
        if failed or not pd["mean_error_norm"] > 0:
            why = f"{' and '.join(failed)} diverged" if failed else "PD's error norm is 0"
            lines.append(f"  {duration * 1000:5.0f} ms: n/a ({why})")
            continue
        change = 100.0 * (smc["mean_error_norm"] / pd["mean_error_norm"] - 1.0)
        lines.append(f"  {duration * 1000:5.0f} ms: PD-SMC error norm {change:+.0f}% vs PD")
    return "\n".join(lines)


def write_sweep_outputs(out: Path, scenario: str, results) -> list[Path]:
    from .. import plots  # matplotlib only when figures are wanted

    from .._version import __version__
    from ..runs import SCHEMA_VERSION

    out.mkdir(parents=True, exist_ok=True)
    records = [r.record() for r in results]
    written = [out / "results.json", out / "results.csv", out / "runs.npz", out / "timing.json"]
    # Deterministic files (identical reruns, identical bytes); wall-clock times apart.
    document = {"schema_version": SCHEMA_VERSION, "tturt_version": __version__, "scenario": scenario,
                "results": [{**to_json(rec), "spec": r.result.spec.to_dict()} for rec, r in zip(records, results)]}
    with open(written[0], "w") as f:
        json.dump(document, f, indent=2)
    with open(written[1], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(records[0]), lineterminator=CSV_LINE_END)
        writer.writeheader()
        writer.writerows(records)
    with open(written[3], "w") as f:
        json.dump({"runs": [{"controller": r.case.controller, "switching_policy": r.case.switching_policy,
                             "gains": r.case.gains, "tilt_duration": r.case.tilt_duration,
                             "wall_time_s": r.wall_time} for r in results]}, f, indent=2)
    # Every trajectory, so nothing computed is lost (keys never collide: sweep.run_key).
    np.savez_compressed(written[2], **trajectory_arrays(results))

    figures = plots.sweep_figures(results, scenario)  # names never collide either
    for name, fig in figures.items():
        fig.savefig(out / name, dpi=110)
        written.append(out / name)
    return written


def cmd_sweep(args) -> int:
    from tqdm import tqdm

    options = {name: getattr(args, name) for name in ("t_end", "restrict_xy_in_vertical", "water", "preset")
               if given(getattr(args, name))}
    options.update(plant_options_from_args(args))
    if args.preset is not None and not given(args.variants):  # the preset's own variant, its gains
        variants = [preset_variant(args.preset)]
    else:
        gains = "table1" if args.preset is None else PRESET_GAINS  # a variant naming none
        variants = ([(c, "paper", gains) for c in args.controllers] if args.controllers
                    else [parse_variant(v, gains) for v in args.variants])
    if args.gains:  # one gain set (a name or a file, e.g. tturt tune's) for every variant
        variants = list(dict.fromkeys((c, p, args.gains) for c, p, _ in variants))
        for variant in variants:
            check_variant(*variant, preset=args.preset)
    for duration in args.durations:
        check_tilt_duration("--durations", duration)
    if args.out:
        check_output_folder(args.out, "--out")  # before the runs, not after
    t_end = args.t_end if given(args.t_end) or args.scenario in SCENARIOS else \
        RunSpec.from_scenario(args.scenario).scenario_of().simulation.t_end
    check_sweep_memory(t_end, len(set(variants)) * len(set(args.durations)))
    executor = None
    if args.scheduler:
        from ..runs import connect

        executor = connect(args.scheduler)
    total = len(set(variants)) * len(args.durations)
    start = time.perf_counter()
    with tqdm(total=total, desc=f"sweep ({args.scenario})", unit="run", disable=args.quiet, file=sys.stderr) as bar:
        results = sweep(args.scenario, variants=variants, tilt_durations=args.durations, workers=args.workers,
                        executor=executor, on_done=lambda done: bar.update(done - bar.n), **options)
    wall = time.perf_counter() - start
    records = [r.record() for r in results]
    steps = sum(r.result.rk4_steps for r in results)
    description = SCENARIOS[args.scenario].description if args.scenario in SCENARIOS else "a scenario file"
    print(f"Scenario '{args.scenario}': {description}" + (f", vehicle {args.vehicle}" if args.vehicle else ""))
    if args.restrict_xy_in_vertical:
        print("Plant: the paper's simplification, x and y held while the thrusters are vertical")
    print(f"converged = every dimensionless error < 1 over the last {CONVERGENCE_WINDOW:g} s of {t_end:g} s\n")
    print(format_table(records))
    comparison = format_comparison(records)
    if comparison:
        print("\nMean error norm, PD-SMC relative to PD (paper, experiments: -25%):")
        print(comparison)
    print(f"\n{len(results)} runs, {steps:,} RK4 steps in {wall:.2f} s wall ({args.workers} workers)")
    if args.out:
        written = write_sweep_outputs(Path(args.out), args.scenario, results)
        print(f"wrote {len(written)} files to {args.out}/: " + ", ".join(p.name for p in written))
    return 0


def check_sweep_memory(t_end: float, runs: int, control_period: float = 0.01) -> None:
    """sweep keeps every trajectory for its figures: refuse up front what would not fit."""
    from .. import _core

    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"--t-end must be a finite number > 0, got {t_end:g}")
    rows = math.ceil(t_end / control_period - 1e-9)
    need = rows * _core.RECORD_BYTES_PER_TICK * runs
    if need > _core.MAX_RECORD_BYTES:
        raise ValueError(f"--t-end {t_end:g}: the sweep keeps all {runs} trajectories for its figures "
                         f"({rows:,} rows each) and would need {need / 2**20:,.1f} MiB, more than the "
                         f"{_core.MAX_RECORD_BYTES / 2**20:,.0f} MiB allowed: lower --t-end or run fewer cases")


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


LONG_RUN_NOTE = 10.0  #: s of estimated wall time from which simulate shows a progress bar


def _long_run_progress(spec, record_every: int = 1):
    """A progress bar for a long single run (estimated from a 2 s sample run of the same
    specification, metrics only), else None."""
    from tqdm import tqdm

    from .. import _core

    scenario = spec.scenario_of()
    t_end, control_period = scenario.simulation.t_end, scenario.controller.control_period
    sample = min(2.0, t_end)
    if t_end <= 10.0 * sample:
        return None
    ticks = math.ceil(t_end / control_period - 1e-9)
    if record_every > 0 and math.ceil(ticks / record_every) * _core.RECORD_BYTES_PER_TICK > _core.MAX_RECORD_BYTES:
        return None  # the core refuses it at once, with the size it would need
    start = time.perf_counter()
    spec.replace(t_end=sample).run(record_every=0)
    estimate = (time.perf_counter() - start) * t_end / sample
    if estimate < LONG_RUN_NOTE:
        return None
    bar = tqdm(total=ticks, desc=f"simulate (about {estimate:.0f} s)", unit="tick", unit_scale=True,
               file=sys.stderr, smoothing=0.1)

    def progress(done, total):
        bar.update(done - bar.n)

    progress.bar = bar
    return progress


def run_document(spec, result) -> dict:
    """What `tturt simulate --json` (and --out's metrics.json) writes: the run's spec (its
    fields, as RunSpec.to_dict), its complete scenario (every parameter: vehicle, limits,
    thrust lag, current, noise and seed, failed thrusters, gains, ...) and its metrics.
    `tturt simulate --scenario FILE` and tturt.RunSpec.load rerun it exactly."""
    from .._version import __version__
    from ..runs import SCHEMA_VERSION, SIMULATE_REPORT_KIND

    # The spec's fields that are None (simulate's "the scenario's") are left out: the
    # complete scenario beside them says what they were, and a reader finds no null.
    fields = {k: v for k, v in spec.to_dict().items() if v is not None}
    return {"kind": SIMULATE_REPORT_KIND, "schema_version": SCHEMA_VERSION, "tturt_version": __version__,
            **fields, "scenario": to_json(spec.scenario_of().to_dict()), **to_json(result.metrics())}


def write_simulate_outputs(out: Path, spec, result, document: dict) -> list[Path]:
    """--out DIR: trajectory.npz and trajectory.csv (the recorded rows), metrics.json (the
    run's document) and scenario.yaml (the run's scenario file)."""
    from ..export import write_trajectory

    written = []
    if len(result.t):
        written += write_trajectory(out, result)
    with open(out / "metrics.json", "w") as f:
        json.dump(document, f, indent=2)
    written += [out / "metrics.json", spec.save(out / "scenario.yaml")]
    return written


def cmd_simulate(args) -> int:
    from .. import plots

    if args.out:
        check_output_folder(args.out, "--out")
        if not given(args.plot):  # the figure goes with the rest
            args.plot = "" if args.record_every == 0 else str(Path(args.out) / "run.png")
    for option, path in (("--plot", args.plot), ("--json", args.json), ("--write-spec", args.write_spec)):
        check_output_file(path, option)  # before the run, not after it
    if args.record_every == 0 and args.plot:
        raise ValueError("--record-every 0 records no trajectory to plot: give --plot '' too")
    spec = spec_from_args(args)
    if args.write_spec:
        print(f"wrote {spec.save(args.write_spec)}")
    progress = None if args.quiet else _long_run_progress(spec, args.record_every)
    try:
        result = spec.run(record_every=args.record_every, progress=progress)
    finally:
        if progress is not None:
            progress.bar.close()
    metrics = result.metrics()
    print(json.dumps(to_json(metrics), indent=2))
    document = run_document(spec, result) if args.json or args.out else None
    if args.json:
        with open(args.json, "w") as f:
            json.dump(document, f, indent=2)
    if args.out:
        for path in write_simulate_outputs(Path(args.out), spec, result, document):
            print(f"wrote {path}")
        if not len(result.t):
            print("tturt simulate: --record-every 0 kept no trajectory: the metrics and the scenario only",
                  file=sys.stderr)
    if args.plot:
        scenario = spec.scenario_of().to_dict()
        controller = scenario["controller"]
        title = (f"{plots.LABELS[controller['law']]}, {controller['policy']['name']} switching, tilting duration "
                 f"{controller['tilt_duration'] * 1000:.0f} ms ({'converged' if result.converged else 'not converged'})")
        fig = plots.run_plot(result, title, scenario["eta_d"])
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    if not result.converged:
        why = (f"diverged at t = {result.diverged_at:g} s" if result.diverged_at is not None
               else f"not converged (final max |d| = {result.final_max_dimless:.3g})")
        print(f"tturt simulate: {why}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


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
    parser.add_argument("--tilt-control", action="store_true",
                        help="control through B(alpha)^+ while tilting (thrusters that may thrust while rotating)")
    parser.add_argument("--gains", default=None, help="'table1' (default), 'tuned', or a gains JSON file")


def cmd_key_new(args) -> int:
    from ..keys import new_key_file

    print(f"wrote {new_key_file(args.file)} (mode 600): give it to tturt-controller and tturt-sim with --key-file")
    return 0


def cmd_sil(args) -> int:
    from tqdm import tqdm

    from ..sil import SilError, SilOptions, run_sil

    if args.plot and not args.log:
        raise ValueError("--plot plots the run's log: give --log FILE too")
    for option, path in (("--log", args.log), ("--json", args.json), ("--plot", args.plot)):
        check_output_file(path, option)
    if given(args.tilt_duration):
        check_tilt_duration("--tilt-duration", args.tilt_duration)
    plant = plant_options_from_args(args)
    plant.update({name: getattr(args, name) for name in ("water", "seed") if given(getattr(args, name))})
    options = SilOptions(duration=args.duration, scenario=args.scenario, lcm_url=args.lcm_url, log=args.log,
                         realtime=not args.no_realtime, switching_policy=args.switching_policy, preset=args.preset,
                         plant=plant, sensors=sensor_options_from_args(args),
                         lockstep=args.lockstep, key_file=args.key_file,
                         setpoint_rate_limit=not args.no_setpoint_rate_limit,
                         **{name: getattr(args, name) for name in ("tilt_duration", "rate", "controller")
                            if given(getattr(args, name))})
    options.validate()  # bad values: ValueError (exit 2), before any process
    with tqdm(total=round(args.duration, 1), desc="sil", unit="s", disable=args.quiet, file=sys.stderr,
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s") as bar:
        def progress(elapsed):
            bar.update(round(elapsed, 1) - bar.n)
        try:
            report = run_sil(options, progress)
        except SilError as exc:
            print(f"tturt sil: {exc}", file=sys.stderr)
            return 1
        except KeyboardInterrupt as exc:
            bar.close()  # the message on a line of its own, not after the progress bar
            partial = getattr(exc, "report", None)
            if args.json and partial is not None:
                with open(args.json, "w") as f:
                    json.dump(to_json(partial), f, indent=2)
            print("tturt sil: interrupted; processes stopped, the controller first"
                  + (f"; the run so far in {args.json} (interrupted: true)" if args.json and partial else ""),
                  file=sys.stderr)
            return 130
    report = to_json(report)
    # stdout: the results; the file: everything, the scenario and configuration besides
    print(json.dumps({k: v for k, v in report.items() if k not in ("spec", "controller_config")}, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    if args.plot:
        _plot_log(args.log, args.plot)
    if report.get("diverged_at") is not None:  # tturt-sim stopped as its vehicle left the model's domain
        print(f"tturt sil: diverged at t = {report['diverged_at']:.1f} s (the simulated vehicle left the "
              "model's domain)", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    if any(code != 0 for code in report["exit_codes"].values()):
        print(f"tturt sil: a process failed: {report['exit_codes']}", file=sys.stderr)
        return 1
    if not report["converged"]:
        print(f"tturt sil: not converged (final max |d| = {report['final_max_dimless']:.3g})", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _plot_log(path, out) -> None:
    from .. import plots
    from ..lcmlog import read_log

    log = read_log(path)
    try:
        result = log.as_result()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    title = f"{Path(path).name}: {len(log.state_t)} states, {len(log.thrust_t)} thrust commands"
    fig = plots.run_plot(result, title, log.eta_d[-1])
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def cmd_spy(args) -> int:
    from ..daemons import spy

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("lcm-spy needs a display and DISPLAY is not set (use ssh -X, or run it on a desktop)")

    return spy(args.lcm_url)


def _log_file(text: str) -> Path:
    path = Path(text)
    if path.is_dir():
        raise ValueError(f"{text}: is a folder, not an LCM log file")
    if not path.is_file():
        raise ValueError(f"{text}: no such file")
    return path


def cmd_log_plot(args) -> int:
    path = _log_file(args.file)
    out = args.out or str(path.with_suffix(".png"))
    check_output_file(out, "--out")
    _plot_log(args.file, out)
    return 0


def cmd_log_export(args) -> int:
    from ..lcmlog import export_csv

    _log_file(args.file)
    folder = check_output_folder(args.csv, "--csv")
    written = export_csv(args.file, folder)
    if not written["files"]:
        raise ValueError(f"{args.file}: no message of a TTURT type to export")
    for channel, (file, rows) in written["files"].items():
        print(f"wrote {file} ({rows} rows, {channel})")
    for channel, count in written["skipped"].items():
        print(f"tturt log export: {channel}: {count} messages of no TTURT type, not exported", file=sys.stderr)
    return EXIT_OK


def cmd_log_metrics(args) -> int:
    from ..lcmlog import read_log

    _log_file(args.file)
    log = read_log(args.file)
    try:
        report = {"log": args.file, **log.metrics(), "run": log.run_bounds(), "messages": log.counts}
    except ValueError as exc:
        raise ValueError(f"{args.file}: {exc}") from None
    print(json.dumps(to_json(report), indent=2))
    return EXIT_OK


def cmd_replay(args) -> int:
    from ..export import write_csv
    from ..replay import replay

    _log_file(args.file)
    if args.controller_config is not None and not Path(args.controller_config).is_file():
        raise ValueError(f"--controller-config {args.controller_config}: no such file")
    for option, path in (("--json", args.json), ("--csv", args.csv)):
        check_output_file(path, option)
    if not (args.tolerance >= 0.0 and math.isfinite(args.tolerance)):
        raise ValueError(f"--tolerance must be finite and >= 0, got {args.tolerance:g}")
    start = time.perf_counter()
    result = replay(args.file, args.controller_config, tolerance=args.tolerance)
    summary = {**result.summary(), "wall_time_s": time.perf_counter() - start}
    print(json.dumps(to_json(summary), indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(to_json(summary), f, indent=2)
    if args.csv:
        write_csv(args.csv, result.columns())
        print(f"wrote {args.csv}", file=sys.stderr)  # stdout: the summary alone, JSON
    ticks = summary["ticks"]
    if summary["same"]:
        print(f"tturt replay: the {ticks} commands are the logged ones (largest difference "
              f"{summary['largest_difference']:.3g})", file=sys.stderr)
        return EXIT_OK
    first = summary["first_difference"]
    print(f"tturt replay: {summary['differing_ticks']} of {ticks} commands differ, the first at tick {first['tick']} "
          f"(t = {first['t']:.3f} s); largest difference {summary['largest_difference']:.3g}", file=sys.stderr)
    return EXIT_NOT_CONVERGED


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_restrict_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--restrict-xy-in-vertical", action="store_true",
                        help="the paper's simplification: x, y held while the thrusters are vertical "
                             "(default: the full coupled 6-DOF model)")


def _add_sweep_parser(sub) -> None:
    """`tturt sweep`: controller variants over tilting durations."""
    p = sub.add_parser("sweep", help="controllers and switching policies over tilting durations (Figs 5 and 9)")
    add_scenario_options(p, "start and set point, or a whole run whose controller, policy and tilt the sweep varies")
    p.add_argument("--durations", type=float, nargs="+", default=list(SWEEP_TILT_DURATIONS),
                   metavar="SECONDS", help="tilting durations, s (default: %(default)s; the paper's: "
                   + " ".join(f"{d:g}" for d in PAPER_TILT_DURATIONS) + ")")
    p.add_argument("--variants", nargs="+", metavar="LAW[/POLICY]",
                   default=default(["/".join(v) for v in DEFAULT_VARIANTS]),
                   help="controller/switching policy/gain set, e.g. pdsmc/predictive/tuned (default: %(default)s; "
                        f"laws: {', '.join(sorted(CONTROLLERS))}; policies: {', '.join(SWITCHING_POLICIES)}; "
                        "gains: table1, tuned)")
    p.add_argument("--controllers", nargs="+", choices=sorted(CONTROLLERS),
                   help="shorthand: these controllers with the paper's switching rule (replaces --variants)")
    p.add_argument("--t-end", type=float, default=simulate_default("t_end"), help="simulated time per run, s")
    p.add_argument("--workers", type=_positive_int, default=min(4, os.cpu_count() or 1),
                   help="parallel runs (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", help="write results.json, results.csv, runs.npz, timing.json and "
                   "figures here")
    p.add_argument("--gains", metavar="NAME|FILE", help="one gain set for every variant: 'table1', 'tuned' or a "
                   "gains JSON file such as tturt tune writes (default: each variant's own)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler (the distributed extra)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--preset", metavar="NAME|FILE",
                   help=f"a controller preset ({', '.join(PRESETS)}, or a YAML file) under every variant: the "
                        "variants' law and policy over it, its gains unless a variant or --gains names some "
                        "(default variant: the preset's own)")
    add_plant_options(p)
    add_water_option(p)
    add_restrict_option(p)
    p.set_defaults(func=cmd_sweep)


def _add_simulate_parser(sub) -> None:
    """`tturt simulate`: one closed-loop run."""
    p = sub.add_parser("simulate", help="one closed-loop run, with a figure")
    add_scenario_options(p, "start and set point (and CG offset), or the whole run")
    p.add_argument("--eta0", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="start pose: m and degrees (default: the scenario's)")
    p.add_argument("--eta-d", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="set point: m and degrees (default: the scenario's)")
    p.add_argument("--controller", choices=sorted(CONTROLLERS), default=simulate_default("controller"))
    p.add_argument("--tilt-duration", type=float, default=simulate_default("tilt_duration"), help="s")
    p.add_argument("--t-end", type=float, default=simulate_default("t_end"), help="s")
    p.add_argument("--control-period", type=float, default=simulate_default("control_period"), help="s")
    p.add_argument("--step", type=float, default=simulate_default("step"), help="RK4 step, s")
    p.add_argument("--switching-function", choices=sorted(SWITCHING_FUNCTIONS),
                   default=simulate_default("switching_function"))
    add_plant_options(p)
    p.add_argument("--controller-failed", type=int, nargs="*", default=default([]), metavar="I",
                   help="thrusters the controller knows have failed and leaves out of the allocation, 0..3")
    p.add_argument("--nu-noise", type=float, nargs=2, metavar=("M_S", "DEG_S"),
                   help="sensor noise std on nu: m/s and deg/s (default: none)")
    p.add_argument("--seed", type=int, default=simulate_default("seed"))
    p.add_argument("--quiet", action="store_true", help="no progress bar for a long run")
    p.add_argument("--record-every", type=int, default=1, metavar="N",
                   help="keep every Nth control tick's row (0: the metrics alone, no figure); for long runs")
    p.add_argument("--plot", default=default("tturt_simulate.png"), metavar="FILE",
                   help="figure, a file name (a folder is refused; '' for none; with --out: DIR/run.png)")
    p.add_argument("--json", metavar="FILE", help="write the run's spec, its complete scenario and its metrics "
                   "(--scenario FILE reruns it)")
    p.add_argument("--out", metavar="DIR", help="write trajectory.npz, trajectory.csv, metrics.json (as --json), "
                   "scenario.yaml and run.png here")
    p.add_argument("--spec", metavar="FILE", help="the same as --scenario FILE (a scenario file, or a run "
                   "specification of tturt 0.1)")
    p.add_argument("--write-spec", metavar="FILE", help="write the run's scenario file (YAML; .json: JSON) before "
                   "running it: every parameter of the run, for --scenario, tturt-sim --config, RunSpec.load")
    add_restrict_option(p)
    add_policy_options(p)
    add_water_option(p)
    p.set_defaults(func=cmd_simulate)


def _add_sil_parser(sub) -> None:
    """`tturt sil`: the real daemons over LCM."""
    from ..sil import default_switching_policy

    p = sub.add_parser("sil", help="software in the loop: tturt-sim + tturt-controller over LCM")
    p.add_argument("--duration", type=float, default=30.0, help="s of closed loop (default: 30)")
    p.add_argument("--tilt-duration", type=float, default=simulate_default("tilt_duration"),
                   help="s (default: the scenario's, %(default)g for the paper's)")
    p.add_argument("--rate", type=float, default=default(100.0),
                   help="controller rate, Hz (default: %(default)g, or a scenario file's 1 / control_period)")
    p.add_argument("--controller", choices=sorted(CONTROLLERS), default=simulate_default("controller"),
                   help="(default: the scenario's, %(default)s for the paper's)")
    p.add_argument("--switching-policy", choices=list(SWITCHING_POLICIES), default=None, metavar="NAME",
                   help=f"tturt-controller's switching policy: {', '.join(SWITCHING_POLICIES)} "
                        f"(default: a scenario file's, else the controller's own, {default_switching_policy()})")
    add_scenario_options(p, "the run, passed whole to both daemons")
    p.add_argument("--preset", metavar="NAME|FILE",
                   help=f"a controller preset ({', '.join(PRESETS)}, or a YAML file) for tturt-controller; "
                        "--switching-policy overrides its policy")
    add_water_option(p)
    p.add_argument("--seed", type=int, default=simulate_default("seed"),
                   help="seed of the sensor noise and of --water's draw (default: %(default)s)")
    p.add_argument("--sensor-delay", type=float, metavar="S", help="transport delay of the states, s (default: the "
                   "scenario's, 0)")
    p.add_argument("--loss", type=float, metavar="P", help="tturt-sim loses each state with probability P (default: 0)")
    p.add_argument("--burst", type=float, nargs=2, metavar=("P", "N"),
                   help="a burst of N lost states starts with probability P (default: none)")
    p.add_argument("--duplicate", type=float, metavar="P", help="states sent twice with probability P (default: 0)")
    p.add_argument("--reorder", type=float, metavar="P",
                   help="states overtaken by the next one with probability P (default: 0)")
    p.add_argument("--fault-seed", type=int, metavar="N", help="seed of the injected faults (default: 0)")
    p.add_argument("--lockstep", action="store_true",
                   help="the controller ticks on each state, the simulator waits for each command: deterministic, "
                        "faster than real time, the run tturt simulate makes (default: both on their clocks)")
    p.add_argument("--lcm-url", default=None,
                   help="default: a private URL per run, a random port in {}-{}, so concurrent runs do "
                        "not interfere (never the vehicle's port)".format(*NAMES["sil_ports"]))
    p.add_argument("--log", metavar="FILE", help="record the run as an LCM log, with its description for tturt "
                   "replay (lcm-logger; a lockstep run: tturt sil itself, every message of the TTURT channels)")
    p.add_argument("--json", metavar="FILE", help="write the run's report, with the scenario both daemons read "
                   "(spec) and the controller's configuration (controller_config)")
    p.add_argument("--plot", metavar="FILE", help="with --log: plot the logged run")
    p.add_argument("--no-setpoint-rate-limit", action="store_true",
                   help="the controller takes the set point at once (limits.setpoint_speed, setpoint_turn_rate .inf), "
                        "as tturt simulate does: a lockstep run is then the report's spec in simulate")
    p.add_argument("--key-file", metavar="FILE",
                   help="signed messages (docs/signing.md): both daemons and the set points signed with this key "
                        "(make one with tturt key new FILE)")
    p.add_argument("--no-realtime", action="store_true", help="controller at normal priority")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_plant_options(p)  # the simulated plant's (tturt-sim's), by simulate's names and units
    p.set_defaults(func=cmd_sil)


def _add_key_parser(sub) -> None:
    """`tturt key new`: a signing key."""
    p = sub.add_parser("key", help="signing keys for signed messages (docs/signing.md)")
    key_sub = p.add_subparsers(dest="key_command", required=True)
    q = key_sub.add_parser("new", help="write a new random key (64 hex digits, mode 600); never overwrites a file")
    q.add_argument("file")
    q.set_defaults(func=cmd_key_new)


def _add_studies_parser(sub) -> None:
    """`tturt map`, `tturt tune` and `tturt config`: each in a module of its own."""
    from . import config, map, tune

    map.add_parser(sub)
    tune.add_parser(sub)
    config.add_parser(sub)


def _add_spy_parser(sub) -> None:
    """`tturt spy`: lcm-spy with the TTURT types."""
    from ..daemons import DEFAULT_LCM_URL

    p = sub.add_parser("spy", help="lcm-spy with the TTURT message types (needs a display)")
    p.add_argument("--lcm-url", default=DEFAULT_LCM_URL, help="default: %(default)s")
    p.set_defaults(func=cmd_spy)


def _add_log_parser(sub) -> None:
    """`tturt log plot | export | metrics`."""
    p = sub.add_parser("log", help="LCM logs of TTURT runs")
    log_sub = p.add_subparsers(dest="log_command", required=True)
    q = log_sub.add_parser("plot", help="the simulator's time-series figure from an lcm-logger file")
    q.add_argument("file")
    q.add_argument("--out", metavar="PNG", help="default: the log's name with .png")
    q.set_defaults(func=cmd_log_plot)
    q = log_sub.add_parser("export", help="one CSV per channel: a header of field names, arrays as name_0..name_n")
    q.add_argument("file")
    q.add_argument("--csv", metavar="DIR", required=True, help="the folder to write CHANNEL.csv files into")
    q.set_defaults(func=cmd_log_export)
    q = log_sub.add_parser("metrics", help="the run's metrics (as tturt sil reports them) and where the run is")
    q.add_argument("file")
    q.set_defaults(func=cmd_log_metrics)


def _add_replay_parser(sub) -> None:
    """`tturt replay`: a log through the controller."""
    from ..replay import DEFAULT_TOLERANCE

    p = sub.add_parser("replay", help="feed a log's states and set points through the controller and compare its "
                                      "commands with the logged ones",
                       description="Replays an LCM log through tturt-controller's logic at the logged tick times "
                                   "(no clock: faster than real time) and compares each command with the logged one. "
                                   "Lockstep logs replay exactly; fixed-rate ones up to when each message reached "
                                   "the controller, which is not logged (docs/logs.md).")
    p.add_argument("file", metavar="LOG")
    p.add_argument("--controller-config", metavar="FILE",
                   help="replay with this configuration (tturt-controller --config's YAML) and show what it would "
                        "have commanded given the same states (default: the one the log recorded, tturt sil's)")
    p.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE, metavar="X",
                   help="N and rad: a smaller difference counts as the same command")
    p.add_argument("--json", metavar="FILE", help="write the summary")
    p.add_argument("--csv", metavar="FILE", help="write every tick's logged and replayed command")
    p.set_defaults(func=cmd_replay)


def build_parser() -> argparse.ArgumentParser:
    from .._version import __version__

    parser = Parser(prog="tturt", description=__doc__ + " Angles on every command line are in "
                                     "degrees, positions in m, times in s.", epilog=EXIT_CODES)
    parser.add_argument("--version", action="version", version=f"tturt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_sweep_parser(sub)
    _add_simulate_parser(sub)
    _add_sil_parser(sub)
    _add_key_parser(sub)
    _add_studies_parser(sub)
    _add_spy_parser(sub)
    _add_log_parser(sub)
    _add_replay_parser(sub)
    for name in ("simulate", "sweep", "sil", "map", "replay"):  # the commands whose exit code says something
        if sub.choices[name].epilog is None:
            sub.choices[name].epilog = EXIT_CODES
    _use_defaults_formatter(parser)
    return parser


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


def main(argv=None) -> int:
    """Errors are one line on stderr: exit 2 for bad input (ValueError, a bad path), 1 for a
    process failure; a closed pipe (`| head`) ends quietly. TTURT_DEBUG=1 shows tracebacks."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        _show_input_warnings()
        return _main(parser, args)


def _show_input_warnings() -> None:
    """InputWarnings (an empty scenario, a log with an unreadable end) as one line each on
    stderr, each once, however often the input is read; other warnings as Python shows them."""
    from ..simulation import InputWarning

    shown: set = set()
    python_show = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, InputWarning):
            return python_show(message, category, filename, lineno, file, line)
        if str(message) not in shown:
            shown.add(str(message))
            print(f"tturt: warning: {message}", file=sys.stderr)

    warnings.simplefilter("always", InputWarning)
    warnings.showwarning = show


def _main(parser, args) -> int:
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler
        return code
    except BrokenPipeError:
        try:  # `tturt ... | head`: the reader has gone, stop quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_OK
    except (ValueError, OSError) as exc:
        if os.environ.get("TTURT_DEBUG"):
            raise
        message = str(exc).replace("\n", " ")
        if args.command == "simulate":  # its options are simulate()'s arguments, one to one
            message = option_message(message)
        if isinstance(exc, OSError) and exc.filename is not None:
            message = f"{exc.filename}: {exc.strerror}"
        parser.exit(EXIT_BAD_INPUT, f"tturt: error: {message}\n")
    except MemoryError:
        parser.exit(EXIT_BAD_INPUT, "tturt: error: out of memory: lower --t-end or raise --record-every\n")
    except Exception as exc:  # noqa: BLE001 - a process failure, one line, not a traceback
        if os.environ.get("TTURT_DEBUG"):
            raise
        message = str(exc).replace("\n", " ") or type(exc).__name__
        parser.exit(EXIT_FAILURE, f"tturt: failed: {type(exc).__name__}: {message}\n")


if __name__ == "__main__":
    sys.exit(main())
