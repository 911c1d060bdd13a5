"""The `tturt` command line: the paper's sweep, single runs, studies, the daemons' tools,
and their figures; one module per command (tturt.cli.sweep, .simulate, .sil, .map, ...)."""
from __future__ import annotations

import argparse
import errno
import os
import sys
import warnings

from .common import (EXIT_BAD_INPUT, EXIT_CODES, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, Parser, _use_defaults_formatter,
                     option_message)
from .common import plant_options_from_args  # noqa: F401 (tturt.cli.plant_options_from_args, as before)
from .key import _add_key_parser
from .log import _add_log_parser
from .replay import _add_replay_parser
from .sil import _add_sil_parser
from .simulate import _add_simulate_parser
from .spy import _add_spy_parser
from .sweep import _add_sweep_parser, format_comparison, format_table  # noqa: F401 (as before)
from .view import _add_view_parser


def _add_studies_parser(sub) -> None:
    """`tturt map`, `tturt tune` and `tturt config`: each in a module of its own."""
    from . import config, map, tune

    map.add_parser(sub)
    tune.add_parser(sub)
    config.add_parser(sub)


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
    _add_view_parser(sub)
    for name in ("simulate", "sweep", "sil", "map", "replay"):  # the commands whose exit code says something
        if sub.choices[name].epilog is None:
            sub.choices[name].epilog = EXIT_CODES
    _use_defaults_formatter(parser)
    return parser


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
    from ..model.checks import InputWarning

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


#: errnos of a write that failed for want of room or a broken disk (exit 1, not bad input).
_WRITE_FAILURES = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG)


def _main(parser, args) -> int:
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler
        return code
    except KeyboardInterrupt:  # Ctrl-C: one line and 130; a command that keeps work says what it kept
        print(f"tturt {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        try:  # `tturt ... | head`: the reader has gone, stop quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_OK
    except OSError as exc:
        if os.environ.get("TTURT_DEBUG"):
            raise
        if exc.errno in _WRITE_FAILURES:  # the disk, not the input: a failure, never "wrote"
            where = f"{exc.filename}: " if exc.filename else ""
            parser.exit(EXIT_FAILURE, f"tturt: failed: cannot write: {where}{exc.strerror}\n")
        message = f"{exc.filename}: {exc.strerror}" if exc.filename is not None else str(exc).replace("\n", " ")
        parser.exit(EXIT_BAD_INPUT, f"tturt: error: {message}\n")
    except ValueError as exc:
        if os.environ.get("TTURT_DEBUG"):
            raise
        message = str(exc).replace("\n", " ")
        if args.command == "simulate":  # its options are simulate()'s arguments, one to one
            message = option_message(message)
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
