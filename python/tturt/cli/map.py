"""`tturt map`: the stability map's command line (tturt.studies.stability_map computes, stores and
draws it)."""
from __future__ import annotations

import argparse
import os
import sys
import time

from ..run.runs import check_output_folder, load_scenario_file
from ..model.library import VEHICLES
from ..model.names import CONTROLLERS, SWITCHING_POLICIES
from ..run.simulation import CONVERGENCE_WINDOW
from ..studies.stability_map import (DEFAULT_CONTROLLERS, DEFAULT_DURATIONS, DEFAULT_POLICIES, SCENARIO_GAINS, MapSettings,
                             _subtitle, format_offsets, format_table, run_map, write_outputs)
from ..model.water import WATERS
from .args import check_tilt_duration, default, given
from .common import add_engine_option, add_force_option, output_session


def settings_from_args(args) -> MapSettings:
    for duration in args.durations:
        check_tilt_duration("--durations", duration)

    t_end, gains = args.t_end, args.gains
    if args.scenario is not None:  # the scenario's own, unless given on the command line
        if not given(t_end):
            t_end = load_scenario_file(args.scenario).simulation.t_end
        if not given(gains):
            gains = SCENARIO_GAINS
    return MapSettings(controllers=tuple(args.controllers), switching_policies=tuple(args.switching_policies),
                       durations=tuple(args.durations), starts=args.starts, seed=args.seed, t_end=t_end,
                       position=args.position, angle=args.angle, model_error=args.model_error,
                       current=None if args.current is None else tuple(args.current),
                       eta_noise=None if args.eta_noise is None else tuple(args.eta_noise), gains=gains,
                       scenario=args.scenario, vehicle=args.vehicle, water=args.water, preset=args.preset)


def cmd_map(args) -> int:
    settings = settings_from_args(args).checked()
    with output_session(args.out, "tturt map", args.force):
        return _map(args, settings)


def _map(args, settings) -> int:
    workers = args.workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be a whole number >= 1, got {workers!r}")
    out = check_output_folder(args.out)
    executor = None
    if args.scheduler:
        from ..run.runs import connect

        executor = connect(args.scheduler, timeout=args.scheduler_timeout)
    start = time.perf_counter()
    try:
        result = run_map(settings, out, workers=workers, executor=executor, force=args.force,
                         progress=not args.quiet, engine=args.engine)
    except KeyboardInterrupt:
        print(f"tturt map: interrupted; the finished runs are kept in {out / 'runs.jsonl'}: "
              "the same command resumes", file=sys.stderr)
        return 130
    finally:
        if executor is not None:
            executor.close()
    written = write_outputs(out, result)
    wall = time.perf_counter() - start
    document = result.document
    print(f"Stability map: {_subtitle(document)}")
    print(f"converged = every dimensionless error < 1 over the last {CONVERGENCE_WINDOW:g} s; "
          "convergence rate per switching policy and tilting duration:\n")
    print(format_table(document))
    print("\nsteady offset of the converged runs (median per DOF over the last 10 s; the largest position "
          "DOF in cm / angle DOF in deg):\n")
    print(format_offsets(document))
    timing = result.timing
    resumed = f", {timing['resumed']} of them resumed from {out / 'runs.jsonl'}" if timing["resumed"] else ""
    print(f"\n{timing['runs']} runs{resumed}, {wall:.1f} s wall "
          f"({'a Dask cluster' if executor is not None else f'{workers} workers'})")
    print(f"wrote {out}/: " + ", ".join(p.name for p in written))
    return 0


def _format_list(values) -> str:
    return " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Registers `tturt map` on the CLI's subparsers (its func returns the exit code)."""
    p = subparsers.add_parser(
        "map", help="stability map: convergence over tilting durations x random starts, per switching policy",
        description="Runs every (controller, switching policy, tilting duration) on the same seeded random "
                    "starts (at rest, to the paper's set point [0, 0, 0.3 m, 0, 0, 0]) and writes map.json, "
                    "map.csv, timing.json and figures to --out. Resumable: rerun the same command after an "
                    "interruption.")
    p.add_argument("--durations", type=float, nargs="*", default=list(DEFAULT_DURATIONS), metavar="SECONDS",
                   help=f"tilting durations T_tilt, s (default: {_format_list(DEFAULT_DURATIONS)})")
    p.add_argument("--starts", type=int, default=50, metavar="N", help="random starts per cell (default: %(default)s)")
    p.add_argument("--seed", type=int, default=1, metavar="N",
                   help="seed of the starts; model errors use seed + 1000, the sensor noise one seed per start "
                        "derived from it (default: %(default)s)")
    p.add_argument("--t-end", type=float, default=default(60.0), metavar="S",
                   help="simulated time per run, s (default: %(default)g, or a --scenario's)")
    p.add_argument("--position", type=float, default=0.5, metavar="M",
                   help="start x, y, z uniform within +-M metres (default: %(default)g)")
    p.add_argument("--angle", type=float, default=30.0, metavar="DEG",
                   help="start roll, pitch, yaw uniform within +-DEG DEGREES (default: %(default)g)")
    p.add_argument("--model-error", type=float, default=0.0, metavar="SIZE",
                   help="plant M and D diagonals scaled per DOF by factors uniform in [1 - SIZE, 1 + SIZE], "
                        "drawn per start; the controller keeps the nominal model (default: %(default)g, none)")
    p.add_argument("--current", type=float, nargs=3, metavar=("N", "E", "D"), default=None,
                   help="constant earth-frame current, m/s (default: none)")
    p.add_argument("--eta-noise", type=float, nargs=2, metavar=("M", "DEG"), default=None,
                   help="sensor noise std on the pose seen by the controller: position in m, angles in DEGREES, "
                        "e.g. 0.005 0.5; seeded per start (default: none)")
    p.add_argument("--controllers", nargs="*", default=list(DEFAULT_CONTROLLERS), metavar="LAW",
                   help=f"control laws: {', '.join(CONTROLLERS)} (default: {_format_list(DEFAULT_CONTROLLERS)})")
    p.add_argument("--switching-policies", nargs="*", default=list(DEFAULT_POLICIES), metavar="NAME",
                   help=f"switching policies: {', '.join(SWITCHING_POLICIES)} "
                        f"(default: {_format_list(DEFAULT_POLICIES)})")
    p.add_argument("--gains", default=None, metavar="NAME|FILE",
                   help="'table1', 'tuned' or a gains JSON file (default: table1, the --preset's with a "
                        "preset, or a --scenario's)")
    p.add_argument("--scenario", metavar="FILE", help="a scenario file (YAML or JSON, or a tturt simulate --json "
                   "report: what simulate and sweep take): the base of every run, its set "
                   "point, vehicle, plant and controller; the map varies the start, controller, policy and tilt "
                   "(default: the paper's simulation set point)")
    p.add_argument("--vehicle", metavar="NAME|FILE", help=f"the vehicle: {', '.join(VEHICLES)} or a vehicle file "
                   "(default: the scenario's, tturt)")
    p.add_argument("--water", choices=list(WATERS), default="still",
                   help="the plant's conditions, drawn per start (tturt.model.water; realistic: real water) "
                        "(default: %(default)s)")
    p.add_argument("--preset", metavar="NAME|FILE", help="a controller preset under every cell; the cells' "
                   "controller and policy over it (default: none)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                   help="parallel runs on this machine (default: %(default)s, the CPU count)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run on this Dask scheduler instead (the distributed extra) (default: none, local threads)")
    p.add_argument("--scheduler-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the scheduler to answer (default: %(default)g)")
    p.add_argument("--out", metavar="DIR", default="map",
                   help="output folder; its runs.jsonl makes a rerun resume (default: %(default)s)")
    add_force_option(p, "; start over in one that holds runs of another map (default: refuse both)")
    add_engine_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: a bar on stderr)")
    p.set_defaults(func=cmd_map)
    return p
