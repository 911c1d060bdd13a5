"""`tturt tune`: gain tuning's command line (tturt.studies.tuning tunes and reports)."""
from __future__ import annotations

import argparse
import os
import sys

from ..studies import tuning
from ..model.names import SWITCHING_POLICIES
from ..studies.tuning import (DEFAULTS, MAX_EVALUATIONS, METHODS, TuneSettings, _scipy_optimize, _version, check_writable,
                      format_report, tune, write_gains, yaml_gains)
from ..model.water import SETPOINTS, WATERS
from .args import check_tilt_duration
from .common import add_engine_option


def _settings_from_args(args) -> TuneSettings:
    for duration in args.durations:
        check_tilt_duration("--durations", duration)
    return TuneSettings(method=args.method, optimizer=args.optimizer, policy=args.policy,
                        durations=tuple(args.durations), starts=args.starts, seed=args.seed,
                        validation_starts=args.validation_starts, validation_seed=args.validation_seed,
                        validation_policies=tuple(args.validation_policies or ()), t_end=args.t_end,
                        max_evaluations=args.max_evaluations, tune=tuple(args.tune) if args.tune else None,
                        log_range=args.log_range, max_thrust=args.max_thrust, step_time=args.step_time,
                        workers=args.workers, water=args.water, setpoints=args.setpoints, preset=args.preset,
                        engine=args.engine)


def cmd_tune(args, *, hook=None) -> int:
    if getattr(args, "toml", None) is not None:  # before 0.2: the daemon's [gains] TOML table
        raise ValueError(f"--toml {args.toml}: the daemon's configuration is YAML since tturt 0.2; "
                         "use --yaml FILE (its controller: gains: snippet) instead")
    settings = _settings_from_args(args).check()
    _scipy_optimize()  # before any work: a clear error when scipy is missing
    out = check_writable("--out", args.out)
    snippet = check_writable("--yaml", args.yaml) if args.yaml else None
    if snippet is not None and snippet.resolve() == out.resolve():
        raise ValueError("--yaml and --out name the same file")
    executor = None
    if args.scheduler:
        from ..run.runs import connect

        executor = connect(args.scheduler, timeout=args.scheduler_timeout)
    try:
        result = tune(settings, executor=executor, quiet=args.quiet, hook=hook)
    finally:
        if executor is not None:
            executor.close()
    write_gains(out, result.document)
    written = [str(out)]
    if snippet is not None:
        comment = (f"from `tturt tune --method {settings.method}` ({out.name}), tturt {_version()}"
                   + (" (interrupted: the best so far)" if result.interrupted else ""))
        try:
            snippet.write_text(yaml_gains(result.gains, comment))
        except OSError as exc:
            raise ValueError(f"cannot write {snippet}: {exc.strerror or exc}") from None
        written.append(str(snippet))
    print(format_report(result.document))
    if result.interrupted:
        print(f"interrupted: wrote the best gains so far to {', '.join(written)}", file=sys.stderr)
        return 130
    print(f"wrote {', '.join(written)}")
    return 0


def _whole(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Registers `tune` on the `tturt` command's subparsers (func returns the exit code)."""
    p = subparsers.add_parser(
        "tune", help="tune the PD-SMC gains: on the switching closed loop, or by the paper's method",
        description=tuning.__doc__.split("\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--method", default=DEFAULTS["method"],
                   help=f"{' or '.join(METHODS)} (default: %(default)s; paper: per-subsystem ITAE under 10 %% "
                        "overshoot and eq. 18, trust-constr)")
    p.add_argument("--out", default="tturt_tuned_gains.json", metavar="FILE",
                   help="gains JSON to write (default: %(default)s); tturt simulate/sweep --gains FILE read it")
    p.add_argument("--yaml", metavar="FILE",
                   help="also write the gains as a tturt-controller configuration snippet (YAML, "
                        "controller: gains:) here")
    p.add_argument("--toml", metavar="FILE", help=argparse.SUPPRESS)  # before 0.2: refused, naming --yaml
    p.add_argument("--optimizer", default=DEFAULTS["optimizer"],
                   help="closed loop: powell, nelder-mead or cma (needs the cma package) (default: %(default)s)")
    p.add_argument("--policy", default=DEFAULTS["policy"],
                   help=f"switching policy of the closed-loop runs: {', '.join(SWITCHING_POLICIES)} "
                        "(default: %(default)s)")
    p.add_argument("--durations", type=float, nargs="+", default=list(DEFAULTS["durations"]), metavar="SECONDS",
                   help="tilting durations of the closed-loop runs, s (default: %(default)s)")
    p.add_argument("--starts", type=_whole, default=DEFAULTS["starts"],
                   help="random training starts besides the paper's (default: %(default)s)")
    p.add_argument("--seed", type=_whole, default=DEFAULTS["seed"], help="of the training starts (default: %(default)s)")
    p.add_argument("--validation-starts", type=_whole, default=DEFAULTS["validation_starts"],
                   help="held-out starts the result is scored on (default: %(default)s)")
    p.add_argument("--validation-seed", type=_whole, default=DEFAULTS["validation_seed"],
                   help="of the held-out starts; not --seed (default: %(default)s)")
    p.add_argument("--validation-policies", nargs="+", metavar="POLICY",
                   help="also validate with these switching policies (e.g. predictive)")
    p.add_argument("--t-end", type=float, default=DEFAULTS["t_end"], help="s per closed-loop run (default: %(default)s)")
    p.add_argument("--max-evaluations", type=_whole, metavar="N",
                   help="closed loop: objective evaluations (default: %d); paper: step-response rollouts per "
                        "subsystem (default: %d)" % (MAX_EVALUATIONS["closed-loop"], MAX_EVALUATIONS["paper"]))
    p.add_argument("--tune", nargs="+", metavar="GAIN",
                   help="gains to tune, of kp kd p lambda a (default: closed loop kp kd p, 18 multipliers; "
                        "paper: all five)")
    p.add_argument("--log-range", type=float, default=DEFAULTS["log_range"],
                   help="each tuned gain within Table 1 x exp(+-R) (default: %(default)s)")
    p.add_argument("--max-thrust", type=float, default=DEFAULTS["max_thrust"],
                   help="paper: thrust bound, N per thruster (default: %(default)s, the daemon's)")
    p.add_argument("--step-time", type=float, default=DEFAULTS["step_time"],
                   help="paper: length of the step responses, s (default: %(default)s)")
    p.add_argument("--workers", type=_whole, default=os.cpu_count() or 1,
                   help="parallel runs on this machine (default: the CPU count, %(default)s)")
    add_engine_option(p)
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler (the distributed extra)")
    p.add_argument("--scheduler-timeout", type=float, default=10.0, help="s to wait for it (default: %(default)s)")
    p.add_argument("--water", default="still", choices=list(WATERS),
                   help="closed loop: still (the paper's set point) or realistic (random cases in real water, "
                        "tturt.model.water; --starts of them) (default: %(default)s)")
    p.add_argument("--setpoints", default="level", choices=list(SETPOINTS),
                   help="with --water realistic: level or pitched random set points (default: %(default)s)")
    p.add_argument("--preset", metavar="NAME|FILE",
                   help="the controller preset of the runs (and its policy, unless --policy names another "
                        "than the default)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_tune)
    return p
