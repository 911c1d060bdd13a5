"""The commands the docs show are the programs' own: every `tturt ...` in a code block or
a code span of the README and docs/ parses with tturt's parser, and every option given to
tturt-controller, tturt-sim or a tool under tools/ is one its --help names. The docs
cannot drift from the command line unseen (renamed options, removed commands)."""
from __future__ import annotations

import contextlib
import io
import re
import shlex
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(?:bash|sh|shell|console)\n(.*?)```", re.S)
SPAN = re.compile(r"(?<!`)`((?:tturt|tturt-controller|tturt-sim|python tools/\w+\.py)(?: [^`]*)?)`(?!`)")
SEPARATORS = {"&&", "||", ";", "|", "&"}
REDIRECTIONS = {">", ">>", "2>", "<", "2>&1"}
#: A file argument the docs name by example (run.yaml): argparse checks that it exists.
MISSING_FILE = re.compile(r"no such (?:scenario )?file|cannot read")


def _commands_of(text: str):
    """(line number, shell text, whole) of each command in a page's code blocks (whole:
    a command as typed) and code spans (which may name a command or an option alone)."""
    for block in BLOCK.finditer(text):
        first = text[:block.start()].count("\n") + 2
        joined, start = "", None
        for k, line in enumerate(block.group(1).split("\n")):
            start = first + k if start is None else start
            if line.rstrip().endswith("\\"):
                joined += line.rstrip()[:-1] + " "
                continue
            yield start, joined + line, True
            joined, start = "", None
    outside = BLOCK.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    for span in SPAN.finditer(outside):
        yield outside[:span.start()].count("\n") + 1, span.group(1), False


def _invocations(shell: str):
    """Each program's argv in a shell line: split at ; && | &, without redirections or the
    docs' elisions ('...')."""
    try:
        tokens = shlex.split(shell, comments=True)
    except ValueError:
        return
    split = []
    for token in tokens:  # "a;" is "a" then ";"
        split += [token[:-1], ";"] if token.endswith(";") and token != ";" else [token]
    argv, skip = [], False
    for token in split + [";"]:
        if skip:
            skip = False
        elif token in REDIRECTIONS:
            skip = token != "2>&1"
        elif token in SEPARATORS:
            if argv:
                yield argv
            argv = []
        elif token != "...":
            argv.append(token)


def _all():
    found = []
    for page in PAGES:
        for line, shell, whole in _commands_of(page.read_text()):
            for argv in _invocations(shell):
                program = argv[1] if argv[0] == "python" and len(argv) > 1 else argv[0]
                if program == "tturt" or program.startswith(("tturt-", "tools/")):
                    found.append((f"{page.relative_to(ROOT)}:{line}", program, argv, whole))
    return found


COMMANDS = _all()


def test_the_docs_show_many_commands():
    programs = {program for _, program, _, _ in COMMANDS}
    assert sum(program == "tturt" and whole for _, program, _, whole in COMMANDS) >= 30
    assert {"tturt-controller", "tturt-sim"} <= programs and any(p.startswith("tools/") for p in programs)


def _subparser(parser, words):
    """The parser of the subcommand `words` begin with, and the words after it."""
    import argparse

    while words:
        actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not actions or words[0] not in actions[0].choices:
            break
        parser, words = actions[0].choices[words[0]], words[1:]
    return parser, words


def test_every_tturt_command_in_the_docs_parses():
    """A command as typed (a code block) parses whole; a code span names a command and
    options of it."""
    from tturt.cli import build_parser

    parser, bad = build_parser(), []
    for where, program, argv, whole in COMMANDS:
        if program != "tturt" or len(argv) < 2:
            continue
        if not whole:
            if not re.fullmatch(r"[a-z-]+", argv[1]):
                continue  # "tturt sweep: interrupted": what it prints, not a command
            sub, rest = _subparser(parser, argv[1:])
            if sub is parser and not argv[1].startswith("-"):
                continue  # "`tturt message signature v1`": a name in prose (a block would say)
            options = {o for a in sub._actions for o in a.option_strings}
            bad += [f"{where}: {shlex.join(argv)}\n    {t}: not an option of {sub.prog}" for t in rest
                    if t.startswith("--") and t.split("=")[0] not in options]
            continue
        said = io.StringIO()
        try:
            with contextlib.redirect_stderr(said), contextlib.redirect_stdout(io.StringIO()):
                parser.parse_args(argv[1:])
        except SystemExit as exc:
            last = (said.getvalue().strip().splitlines() or [""])[-1]
            if exc.code not in (0, None) and not MISSING_FILE.search(last):
                bad.append(f"{where}: {shlex.join(argv)}\n    {last}")
    assert not bad, "\n".join(bad)


@lru_cache(maxsize=None)
def _help(program: str) -> str:
    argv = [sys.executable, str(ROOT / program)] if program.startswith("tools/") else [program]
    done = subprocess.run([*argv, "--help"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0, (program, done.stderr[-500:])
    return done.stdout + done.stderr


@pytest.mark.slow  # each program's --help is a process
def test_every_option_the_docs_give_a_daemon_or_a_tool_is_one_it_takes():
    bad = []
    for where, program, argv, _ in COMMANDS:
        if program == "tturt":
            continue
        if program.startswith("tools/") and not (ROOT / program).is_file():
            bad.append(f"{where}: {program}: no such tool")
            continue
        for option in (t.split("=")[0] for t in argv if t.startswith("--") and t != "--help"):
            if not re.search(rf"{re.escape(option)}(?![\w-])", _help(program)):
                bad.append(f"{where}: {program} {option}: not in its --help")
    assert not bad, "\n".join(bad)
