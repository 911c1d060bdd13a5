"""`tturt sil`: the real daemons over LCM."""
from __future__ import annotations

import json
import sys


from ..model.library import PRESETS
from ..model.names import NAMES, CONTROLLERS, SWITCHING_POLICIES
from ..run.runs import to_json
from .args import (check_output_file, check_tilt_duration, default, given, simulate_default)
from .common import (add_plant_options, add_scenario_options, add_tilt_options, add_water_option, plant_options_from_args,
                     sensor_options_from_args, EXIT_OK, EXIT_NOT_CONVERGED)
from .log import _plot_log


def cmd_sil(args) -> int:
    from ..vehicle.sil import SilOptions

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
                         lockstep=args.lockstep, key_file=args.key_file, publish_rollouts=args.publish_rollouts,
                         setpoint_rate_limit=not args.no_setpoint_rate_limit,
                         **{name: getattr(args, name) for name in ("tilt_duration", "rate", "controller")
                            if given(getattr(args, name))},
                         **{name: getattr(args, name) for name in ("tilt_control", "tilt_allocation")
                            if getattr(args, name) is not None})
    summary = options.validate()  # bad values: ValueError (exit 2), before any process
    if (args.view or args.view_save) and summary["switching_policy"] == "predictive":
        options.publish_rollouts = True  # the viewer shows why the controller switched
    viewer = _start_viewer(args, options)
    try:
        return _run_sil(args, options)
    finally:
        _stop_viewer(viewer)


def _start_viewer(args, options):
    """`--view` / `--view-save FILE.rrd`: `tturt view --live` on the SIL's URL, listening
    before the daemons start (so that it misses nothing)."""
    if not (args.view or args.view_save):
        return None
    import subprocess

    from ..vehicle.sil import private_sil_url

    if args.view_save:
        check_output_file(args.view_save, "--view-save")
    if options.lcm_url is None:
        options.lcm_url = private_sil_url()
    command = [sys.executable, "-m", "tturt.cli", "view", "--live", "--lcm-url", options.lcm_url]
    command += ["--key-file", args.key_file] if args.key_file else []
    command += ["--save", args.view_save] if args.view_save else []
    viewer = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
    line = viewer.stderr.readline()
    if "listening on" not in line:
        viewer.wait(timeout=30)
        raise ValueError(f"--view: tturt view did not start: {line.strip() or viewer.stderr.read().strip()}")
    return viewer


def _stop_viewer(viewer) -> None:
    if viewer is None:
        return
    import signal

    viewer.send_signal(signal.SIGTERM)  # it writes what it has and ends (SIGINT may be ignored in a background job)
    try:
        _, err = viewer.communicate(timeout=30)
    except Exception:
        viewer.kill()
        viewer.communicate()  # reaped, its pipes closed
        return
    for line in err.splitlines():
        if line.startswith("tturt view --live:"):
            print(line, file=sys.stderr)


def _run_sil(args, options) -> int:
    from tqdm import tqdm

    from ..vehicle.sil import SilError, run_sil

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
        _plot_log(args.log, args.plot, args.key_file)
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


def _add_sil_parser(sub) -> None:
    """`tturt sil`: the real daemons over LCM."""
    from ..vehicle.sil import default_switching_policy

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
    add_tilt_options(p)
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
    p.add_argument("--publish-rollouts", action="store_true",
                   help="the controller publishes each predictive evaluation's two rollouts (debug.publish_rollouts, "
                        "on TTURT_ROLLOUTS), for the log and the viewer; the predictive policy only")
    p.add_argument("--view", action="store_true", help="watch the run in tturt view --live (the viewer extra; with "
                                                       "the predictive policy, its rollouts too)")
    p.add_argument("--view-save", metavar="FILE.rrd", help="record what tturt view --live sees to this file")
    add_plant_options(p)  # the simulated plant's (tturt-sim's), by simulate's names and units
    p.set_defaults(func=cmd_sil)
