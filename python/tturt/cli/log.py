"""`tturt log plot | export | metrics`."""
from __future__ import annotations

import json
import sys
from pathlib import Path


from ..run.runs import to_json
from .args import check_output_file
from .common import EXIT_OK, add_force_option, output_session


def _plot_log(path, out, key_file=None) -> None:
    from ..studies import plots
    from ..vehicle.lcmlog import read_log

    log = read_log(path, key_file=key_file)
    try:
        result = log.as_result()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    title = f"{Path(path).name}: {len(log.state_t)} states, {len(log.thrust_t)} thrust commands"
    fig = plots.run_plot(result, title, log.eta_d[-1])
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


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
    _plot_log(args.file, out, args.key_file)
    return 0


def cmd_log_export(args) -> int:
    from ..vehicle.lcmlog import export_csv

    _log_file(args.file)
    if not (args.csv or args.mcap):
        raise ValueError("give --csv DIR, --mcap FILE.mcap, or both")
    if args.mcap:
        from ..viewer.mcap_export import _modules, export_mcap

        check_output_file(args.mcap, "--mcap")
        _modules()  # the extra, before any work
        for topic, count in export_mcap(args.file, args.mcap, args.key_file).items():
            print(f"wrote {args.mcap}: {topic} ({count} messages)")
    if not args.csv:
        return EXIT_OK
    with output_session(args.csv, "tturt log export", args.force, "--csv") as folder:
        written = export_csv(args.file, folder, args.key_file)
    if not written["files"]:
        raise ValueError(f"{args.file}: no message of a TTURT type to export")
    for channel, (file, rows) in written["files"].items():
        print(f"wrote {file} ({rows} rows, {channel})")
    for channel, count in written["skipped"].items():
        print(f"tturt log export: {channel}: {count} messages of no TTURT type, not exported", file=sys.stderr)
    return EXIT_OK


def cmd_log_metrics(args) -> int:
    from ..vehicle.lcmlog import read_log

    _log_file(args.file)
    log = read_log(args.file, key_file=args.key_file)
    try:
        report = {"log": args.file, **log.metrics(), "run": log.run_bounds(), "messages": log.counts}
        if args.key_file:
            report["refused_by_signature"] = log.refused_by_signature
    except ValueError as exc:
        raise ValueError(f"{args.file}: {exc}") from None
    print(json.dumps(to_json(report), indent=2))
    return EXIT_OK


KEY_FILE_HELP = ("a signed log's key: take only the messages the daemons could accept (without it a signed "
                 "log is read unverified, with a warning)")


def _add_log_parser(sub) -> None:
    """`tturt log plot | export | metrics`."""
    p = sub.add_parser("log", help="LCM logs of TTURT runs")
    log_sub = p.add_subparsers(dest="log_command", required=True)
    q = log_sub.add_parser("plot", help="the simulator's time-series figure from an lcm-logger file")
    q.add_argument("file")
    q.add_argument("--out", metavar="PNG", help="default: the log's name with .png")
    q.add_argument("--key-file", metavar="FILE", help=KEY_FILE_HELP)
    q.set_defaults(func=cmd_log_plot)
    q = log_sub.add_parser("export", help="one CSV per channel (a header of field names, arrays as name_0..name_n), "
                                          "or MCAP for Foxglove, PlotJuggler and rerun (the mcap extra)")
    q.add_argument("file")
    q.add_argument("--csv", metavar="DIR", help="the folder to write CHANNEL.csv files into")
    q.add_argument("--mcap", metavar="FILE.mcap", help="an MCAP file: Foxglove's schemas and the TTURT messages as "
                                                        "JSON (docs/viewer.md; pip install 'tturt[mcap]')")
    q.add_argument("--key-file", metavar="FILE", help=KEY_FILE_HELP)
    add_force_option(q, " (--csv DIR)")
    q.set_defaults(func=cmd_log_export)
    q = log_sub.add_parser("metrics", help="the run's metrics (as tturt sil reports them) and where the run is")
    q.add_argument("file")
    q.add_argument("--key-file", metavar="FILE", help=KEY_FILE_HELP)
    q.set_defaults(func=cmd_log_metrics)
