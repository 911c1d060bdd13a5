"""`tturt replay`: a log through the controller."""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path


from ..run.runs import to_json
from .args import check_output_file
from .common import (EXIT_OK, EXIT_NOT_CONVERGED)
from .log import KEY_FILE_HELP, _log_file


def cmd_replay(args) -> int:
    from ..files.export import write_csv
    from ..vehicle.replay import replay

    _log_file(args.file)
    if args.controller_config is not None and not Path(args.controller_config).is_file():
        raise ValueError(f"--controller-config {args.controller_config}: no such file")
    for option, path in (("--json", args.json), ("--csv", args.csv)):
        check_output_file(path, option)
    if not (args.tolerance >= 0.0 and math.isfinite(args.tolerance)):
        raise ValueError(f"--tolerance must be finite and >= 0, got {args.tolerance:g}")
    start = time.perf_counter()
    result = replay(args.file, args.controller_config, tolerance=args.tolerance, key_file=args.key_file)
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


def _add_replay_parser(sub) -> None:
    """`tturt replay`: a log through the controller."""
    from ..vehicle.replay import DEFAULT_TOLERANCE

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
    p.add_argument("--key-file", metavar="FILE", help=KEY_FILE_HELP)
    p.add_argument("--json", metavar="FILE", help="write the summary")
    p.add_argument("--csv", metavar="FILE", help="write every tick's logged and replayed command")
    p.set_defaults(func=cmd_replay)
