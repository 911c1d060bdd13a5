"""Measured figures as the docs show them: a tool's tables, written by the tool itself.

`with measured.recorded("real-water-seed8", argv):` prints as usual and, when the tool was
asked to (`--write-docs`), writes what it printed to docs/measured/real-water-seed8.md,
under a line that dates it and names the command and the machine. The pages include these
files (pymdownx.snippets), so each figure appears once, in the page of its measure, as the
tool last measured it. Never edit them by hand: rerun the command.
"""
from __future__ import annotations

import contextlib
import datetime
import io
import os
import platform
import shlex
import sys
from pathlib import Path

DOCS_MEASURED = Path(__file__).resolve().parent.parent / "docs" / "measured"


class _Tee(io.TextIOBase):
    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for s in self.streams:
            s.write(text)
        return len(text)

    def flush(self):
        for s in self.streams:
            s.flush()


def header(command: str) -> str:
    import tturt

    machine = f"{os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, tturt {tturt.__version__}"
    return (f"<!-- Written by `{command}`; do not edit: rerun it. -->\n"
            f"*Measured on {datetime.date.today().isoformat()} by `{command}` ({machine}).*\n\n")


def command_line(argv: list[str] | None = None) -> str:
    script = Path(sys.argv[0]).name
    return "python tools/" + " ".join([script, *map(shlex.quote, argv if argv is not None else sys.argv[1:])])


def write(name: str, body: str, argv: list[str] | None = None) -> Path:
    """docs/measured/<name>.md: `body` (markdown) under the dated line."""
    DOCS_MEASURED.mkdir(parents=True, exist_ok=True)
    path = DOCS_MEASURED / f"{name}.md"
    path.write_text(header(command_line(argv)) + body.strip() + "\n")
    print(f"wrote {path.relative_to(DOCS_MEASURED.parent.parent)}", file=sys.stderr)
    return path


@contextlib.contextmanager
def recorded(name: str | None, argv: list[str] | None = None):
    """Tee stdout; with a `name`, write it to docs/measured/<name>.md on success."""
    if name is None:
        yield
        return
    buffer = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, buffer)):
        yield
    write(name, buffer.getvalue(), argv)
