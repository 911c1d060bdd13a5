"""The command-line options' shared helpers: argparse's defaults marked apart from values
given, and the checks of paths, tilting durations and poses every command applies. Below
the commands (tturt.cli, and the studies' parsers), above the engine (simulate's signature gives
the defaults)."""
from __future__ import annotations

import math
import os
from pathlib import Path

from .._ext import _core

#: m, deg: a larger start or set point on a command line is a typo (or radians for degrees)
MAX_POSITION, MAX_ANGLE_DEG = _core.MAX_TYPED_POSITION, _core.MAX_TYPED_ANGLE_DEG


class _Default:
    """A default argparse filled in: with a scenario file, only options given on the
    command line override it (a value equal to the default, given, still does)."""


class _DefaultFloat(float, _Default):
    pass


class _DefaultInt(int, _Default):
    pass


class _DefaultStr(str, _Default):
    pass


class _DefaultList(list, _Default):
    pass


def default(value):
    """`value` marked as argparse's default (see given)."""
    if isinstance(value, bool) or value is None:
        return value
    for kind, marked in ((float, _DefaultFloat), (int, _DefaultInt), (str, _DefaultStr), (list, _DefaultList)):
        if isinstance(value, kind):
            return marked(value)
    raise TypeError(f"no default marker for {value!r}")


def given(value) -> bool:
    """True for an option set on the command line (a flag: set)."""
    return value is not None and value is not False and not isinstance(value, _Default)


def simulate_default(name: str):
    """simulate()'s default of argument `name`, marked: the one place defaults are written."""
    import inspect

    from ..run.simulation import simulate  # the engine, below every command

    return default(inspect.signature(simulate).parameters[name].default)


#: Output paths that are streams, not files, taken as given.
_STREAMS = (os.devnull, "/dev/stdout", "/dev/stderr")


def check_output_file(path, option: str, folder_ok: bool = False) -> None:
    """Refuses an output file path that cannot be written, before any long work: a
    folder, a missing parent folder, an unwritable place (ValueError naming the option)."""
    if path is None or path == "":
        return
    text = str(path)
    target = Path(text)
    if target.is_dir() or text.endswith(("/", os.sep)) or target.name in ("", ".", ".."):
        example = {"--plot": "run.png", "--log": "run.lcm", "--out": "run.png", "--csv": "replay.csv"}.get(option,
                                                                                                      "run.json")
        raise ValueError(f"{option} {text}: is a folder; give a file name, e.g. {option} {target / example}")
    parent = target.parent
    if not parent.is_dir():
        raise ValueError(f"{option} {text}: the folder {parent} does not exist")
    if target.exists() and not target.is_file() and text not in _STREAMS:
        # a device (/dev/full swallowed a figure and "wrote" it), a FIFO, a socket
        raise ValueError(f"{option} {text}: is not a regular file; outputs are files ({', '.join(_STREAMS)} "
                         "excepted)")
    if not os.access(parent, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise ValueError(f"{option} {text}: not writable")


#: s: the longest tilting duration the core takes (its registry: kMaxTiltDuration).
MAX_TILT_DURATION = _core.MAX_TILT_DURATION


def check_tilt_duration(option: str, value) -> None:
    """A tilting duration from a command line: one over the core's limit is most likely
    milliseconds for seconds, said with the option's name (not the core's field's)."""
    if value is not None and math.isfinite(value) and value > MAX_TILT_DURATION:
        raise ValueError(f"{option} {value:g}: {value:g} s is over {MAX_TILT_DURATION:g} s; durations are in "
                         f"seconds ({value / 1000:g} for {value:g} ms)")


def check_pose(option: str, values) -> None:
    """m and degrees from a command line: magnitudes that cannot be right are refused with
    a hint (the core's check, the one tturt-sim applies too)."""
    if values is not None:
        _core.check_typed_pose(option, [float(v) for v in values])