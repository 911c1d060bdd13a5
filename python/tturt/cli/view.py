"""`tturt view`: a run, a scenario or an LCM log in rerun's 3D timeline viewer (the
`viewer` extra: pip install 'tturt[viewer]')."""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from .args import check_output_file



#: --web's default HTTP port (rerun's).
WEB_PORT = 9090


def _port(text: str) -> int:
    import argparse

    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 1..65535, got {value}")
    return value


def _serve_web(stream, port: int, tool: str) -> None:
    """Serves the web viewer on this host, connected to the stream's gRPC server, and says where."""
    from urllib.parse import quote

    import rerun

    grpc = stream.serve_grpc()
    rerun.serve_web_viewer(open_browser=False, web_port=port, connect_to=grpc)  # the module's, not the stream's
    print(f"{tool}: the web viewer is at http://localhost:{port}/?url={quote(grpc, safe='')} ; Ctrl-C ends it",
          file=sys.stderr, flush=True)

#: The native viewer's gRPC port (rerun's): a viewer already listening there is reused.
VIEWER_PORT = 9876
#: rerun's own log lines, unless RUST_LOG says otherwise: errors only, and none from the
#: SDK's connection to the viewer, whose loss (a closed viewer) tturt says in one line.
RUST_LOG = "error,re_sdk=off,re_relay_client=off,re_grpc_client=off"


def _rerun():
    os.environ.setdefault("RUST_LOG", RUST_LOG)  # before rerun's logger starts; the viewer inherits it
    try:
        import rerun
    except ImportError:
        raise ValueError("tturt view needs the viewer extra: pip install 'tturt[viewer]' (rerun-sdk)") from None
    return rerun


#: What to do instead where no native viewer can open.
NO_VIEWER = "--web serves it to a browser, --save FILE.rrd writes the recording"


def _listening(port: int) -> bool:
    """A server (a viewer, or a rerun relay) accepts connections on this host's `port`."""
    import socket

    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


def _open_viewer(stream, port: int) -> None:
    """Connects `stream` to the native viewer on `port`: the one listening there, or a new
    one. ValueError (one line) where no viewer can open: no display, or it did not start."""
    if not _listening(port):
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ValueError(f"no display to open the viewer on (DISPLAY and WAYLAND_DISPLAY are unset): {NO_VIEWER}")
        stream.spawn(port=port)
        if not _listening(port):
            raise ValueError(f"the viewer did not start (nothing listens on port {port}): {NO_VIEWER}")
        return
    stream.connect_grpc(f"rerun+http://127.0.0.1:{port}/proxy")


def _hand_over(stream, port: int | None) -> bool:
    """Sends what `stream` holds to its viewer and lets it go; False if the viewer on `port`
    was closed first (the rest is dropped: nobody is there to see it)."""
    if port is not None and not _listening(port):
        return False
    try:
        stream.flush(timeout_sec=10.0)
    except RuntimeError:  # the connection was cut: the viewer closed meanwhile
        return False
    finally:
        stream.disconnect()
    return True


def _sweep_run(folder: Path, key: str | None):
    """The run of a `tturt sweep --out` folder by its key (runs.npz's: 'pdsmc-predictive-tuned_1500ms')."""
    from ..files.text import read_json
    from ..run.runs import RunSpec
    from ..studies.sweep import duration_tag, variant_key

    rows = read_json(folder / "results.json").get("results", [])
    keys = {f"{variant_key(r['controller'], r['switching_policy'], r['gains'])}_{duration_tag(r['tilt_duration'])}": r
            for r in rows if isinstance(r, dict) and "spec" in r}
    if key not in keys:
        shown = ", ".join(sorted(keys)[:12]) + (", ..." if len(keys) > 12 else "")
        raise ValueError(f"{folder}: a sweep of {len(keys)} runs; give --key KEY, one of {shown}"
                         if key is None else f"--key {key}: no such run in {folder}; its keys: {shown}")
    return RunSpec.from_dict(keys[key]["spec"], str(folder / "results.json")).run(), key


def _map_run(folder: Path, key: str | None):
    """The run of a `tturt map --out` folder by its spec key (runs.jsonl's "key")."""
    import json

    from ..run.runs import RunSpec

    from ..files.text import MAX_RUNS_BYTES, read_text

    records = {}
    for number, line in enumerate(read_text(folder / "runs.jsonl", MAX_RUNS_BYTES, "runs.jsonl file").splitlines(), 1):
        try:
            record = json.loads(line)
        except (json.JSONDecodeError, RecursionError):
            raise ValueError(f"{folder / 'runs.jsonl'}:{number}: not JSON") from None
        if isinstance(record, dict) and "key" in record and "spec" in record:
            records[record["key"]] = record
    if key not in records:
        shown = ", ".join(list(records)[:5]) + (", ..." if len(records) > 5 else "")
        raise ValueError(f"{folder}: a map of {len(records)} runs; give --key KEY (runs.jsonl's \"key\"), e.g. {shown}"
                         if key is None else f"--key {key}: no such run in {folder / 'runs.jsonl'}")
    return RunSpec.from_dict(records[key]["spec"], str(folder / "runs.jsonl")).run(), key


def load_source(text: str, key: str | None = None):
    """(result, name, extras) of what `tturt view` was given: a `tturt simulate --out` folder
    (its scenario.yaml, rerun), one run of a `tturt sweep --out` or `tturt map --out` folder
    by its key (rerun), an LCM log, or a scenario or report file (rerun). extras: what
    recording.log_run takes beyond the run; a log's set point, the controller's mode and
    faults and the evaluations it published."""
    from ..run.runs import RunSpec

    path = Path(text)
    if key is not None and not (path / "results.json").is_file() and not (path / "runs.jsonl").is_file():
        raise ValueError(f"--key picks a run of a sweep or map folder; {text} is neither")
    if path.is_dir():
        if (path / "results.json").is_file():
            result, name = _sweep_run(path, key)
            return result, name, {}
        if (path / "runs.jsonl").is_file():
            result, name = _map_run(path, key)
            return result, name, {}
        scenario = path / "scenario.yaml"
        if not scenario.is_file():
            raise ValueError(f"{text}: a folder without scenario.yaml, results.json or runs.jsonl (what `tturt "
                             "simulate --out`, `tturt sweep --out` and `tturt map --out` write)")
        return RunSpec.load(scenario).run(), path.name or "run", {}
    if not path.is_file():
        raise ValueError(f"{text}: no such file")
    from ..vehicle.lcmlog import is_lcm_log

    if is_lcm_log(path):
        from ..vehicle.lcmlog import read_log

        log = read_log(path)
        if len(log.state_t) == 0:
            raise ValueError(f"{text}: an LCM log without TTURT_STATE messages: nothing to show")
        extras = {"eta_d": log.eta_d[-1] if len(log.eta_d) else None, "status": log.status_series(),
                  "evaluations": log.evaluations()}
        return log.as_result(), path.stem, extras
    return RunSpec.load(path).run(), path.stem, {}


def cmd_view(args) -> int:
    rr = _rerun()
    from ..viewer import recording

    if args.save:
        check_output_file(args.save, "--save")
    if not (args.rate_3d > 0):
        raise ValueError(f"--rate-3d must be > 0 Hz, got {args.rate_3d:g}")
    if args.live:
        return _view_live(rr, args)
    if args.source is None:
        raise ValueError("give a SOURCE (a run folder, a scenario or a log), or --live")
    replayed = _replay(args)  # first: --replay of a file that is no log is refused before any work
    result, name, extras = load_source(args.source, args.key)
    if args.save:
        counts = recording.save(result, args.save, name=name, rate_3d=args.rate_3d, replayed=replayed, **extras)
        print(f"wrote {args.save}: {counts['ticks']} ticks, {counts['frames_3d']} 3D frames"
              + (f", {counts['replayed_ticks']} replayed ticks" if "replayed_ticks" in counts else ""), file=sys.stderr)
        return 0
    stream = rr.RecordingStream(f"tturt_{name}")
    if args.web:
        _serve_web(stream, args.web_port, "tturt view")
    else:
        _open_viewer(stream, args.viewer_port)
    rr.set_thread_local_data_recording(stream)
    counts = recording.log_run(rr, result, rate_3d=args.rate_3d, **extras)
    if replayed is not None:
        recording.log_replay(rr, replayed)
    stream.send_blueprint(recording.blueprint(replay=replayed is not None, rollouts=counts["evaluations"] > 0,
                                              status="status" in extras))
    if args.web:
        try:
            import time

            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        return 0
    if not _hand_over(stream, args.viewer_port):
        print("tturt view: the viewer was closed before it had the whole run", file=sys.stderr)
    return 0


def _replay(args):
    """`--replay`: the log through the controller (tturt replay), or None."""
    if not args.replay:
        return None
    path = Path(args.source)
    if not path.is_file():
        raise ValueError(f"--replay replays an LCM log; {args.source} is not one (no such file)")
    from ..vehicle.lcmlog import is_lcm_log

    if not is_lcm_log(path):
        raise ValueError(f"--replay replays an LCM log; {args.source} is not one")
    if args.controller_config is not None and not Path(args.controller_config).is_file():
        raise ValueError(f"--controller-config {args.controller_config}: no such file")
    from ..vehicle.replay import replay

    return replay(path, args.controller_config)


def _view_live(rr, args) -> int:
    from ..viewer import recording
    from ..viewer.live import LiveView
    from ..vehicle.daemons import DEFAULT_LCM_URL

    if args.source is not None:
        raise ValueError("--live listens to the bus: give no SOURCE")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise ValueError(f"--duration must be finite and > 0 s, got {args.duration:g}")
    link = None
    if args.key_file is not None:
        from .._ext import _node

        if not Path(args.key_file).is_file():
            raise ValueError(f"--key-file {args.key_file}: no such file")
        try:
            link = _node.SignedLink(args.key_file, 0)  # a bad key file: refused before any recording
        except ValueError as exc:
            raise ValueError(f"--key-file: {exc}") from None
    stream = rr.RecordingStream("tturt")
    viewer_port = None  # the native viewer's, watched: closing it ends the view
    if args.save:
        stream.save(args.save)
    elif args.web:
        _serve_web(stream, args.web_port, "tturt view --live")
    else:
        _open_viewer(stream, args.viewer_port)
        viewer_port = args.viewer_port
    rr.set_thread_local_data_recording(stream)
    stream.send_blueprint(recording.blueprint(live=True))
    url = args.lcm_url or DEFAULT_LCM_URL
    view = LiveView(rr, url, link, rate_3d=args.rate_3d)
    print(f"tturt view --live: listening on {url}", file=sys.stderr, flush=True)
    counts = view.run(args.duration, alive=None if viewer_port is None else lambda: _listening(viewer_port))
    closed = view.viewer_closed or not _hand_over(stream, viewer_port)
    print("tturt view --live: " + ("the viewer was closed; " if closed else "")
          + ", ".join(f"{v} {k}" for k, v in counts.items()), file=sys.stderr)
    return 0


def _add_view_parser(sub) -> None:
    p = sub.add_parser("view", help="a run, a scenario or a log in rerun's 3D viewer (the viewer extra)",
                       description="Shows a run on one timeline: the vehicle in 3D (hull, thrusters, thrust "
                                   "arrows at the measured tilt angle), the set point and its allowable box, the "
                                   "current and the path, and the errors, thrusts, tilt angle and configuration "
                                   "as time series. SOURCE: a `tturt simulate --out` folder, a `tturt sweep --out` "
                                   "or `tturt map --out` folder with --key, an LCM log, or a scenario or report "
                                   "file (rerun). docs/viewer.md.")
    p.add_argument("source", metavar="SOURCE", nargs="?")
    p.add_argument("--key", help="the run of a sweep folder (runs.npz's key, e.g. pdsmc-predictive-tuned_1500ms) "
                                 "or of a map folder (runs.jsonl's key)")
    p.add_argument("--replay", action="store_true", help="a log: also replay it through the controller (tturt "
                                                         "replay) and show the replayed commands and differences")
    p.add_argument("--controller-config", metavar="FILE", help="--replay: the controller's configuration "
                                                               "(default: the one the log holds)")
    p.add_argument("--live", action="store_true", help="listen to a running daemon's channels instead")
    p.add_argument("--lcm-url", help="--live: the bus (default: the daemons' default URL)")
    p.add_argument("--key-file", metavar="FILE", help="--live: show only messages signed with this key")
    p.add_argument("--duration", type=float, help="--live: s to listen (default: until Ctrl-C)")
    p.add_argument("--save", metavar="FILE.rrd", help="write the recording to this file, no viewer")
    p.add_argument("--web", action="store_true", help="serve the web viewer (no display needed)")
    p.add_argument("--viewer-port", type=_port, default=VIEWER_PORT, metavar="PORT",
                   help="the native viewer's gRPC port on this host: a viewer (or `rerun --serve-relay`) already "
                        "listening there is used, else one is started (default: %(default)s)")
    p.add_argument("--web-port", type=_port, default=WEB_PORT, metavar="PORT",
                   help="--web: the viewer's HTTP port on this host (the data go over rerun's gRPC port, 9876) "
                        "(default: %(default)s)")
    p.add_argument("--rate-3d", type=float, default=50.0, help="Hz: the 3D frames at most this often "
                                                                   "(the time series keep every tick)")
    p.set_defaults(func=cmd_view)
