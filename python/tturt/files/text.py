"""Files as the tools read them: regular files only (a device, FIFO or socket is refused
before it is read, and nothing blocks), of bounded size (at most the limit + 1 bytes are
ever read), UTF-8, with a ValueError naming the file. One reader, the core's
(`read_regular_file`), for the daemons and Python alike."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from .._ext import _core

def not_utf8(path, exc: UnicodeDecodeError, what: str = "a scenario file is YAML or JSON text") -> ValueError:
    """The error of a file that is not UTF-8 text, naming it."""
    return ValueError(f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at position {exc.start}); {what}")


#: Largest JSON document read (a map's map.json, a sweep's results.json), bytes.
MAX_JSON_BYTES = 256 << 20
#: Largest runs.jsonl read (about 200,000 runs), bytes.
MAX_RUNS_BYTES = 1 << 30


def read_bytes(path, limit: int, what: str) -> bytes:
    """The bytes of the regular file `path` (at most `limit`): ValueError naming it."""
    return _core.read_regular_file(str(path), int(limit), what)


def read_text(path, limit: int, what: str) -> str:
    """read_bytes as UTF-8 text: ValueError naming the file and the first bad byte."""
    try:
        return read_bytes(path, limit, what).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise not_utf8(path, exc, f"a {what} is text") from None


def read_file_text(path, what: str = "scenario file") -> str:
    """The text of a parameter file (YAML or JSON, at most the core's 1 MiB): ValueError
    naming the file if it is not a regular file, missing, too large or not UTF-8 text."""
    return read_text(path, _core.MAX_PARAMETER_FILE_BYTES, what)


def is_empty_document(text: str) -> bool:
    """True for YAML or JSON text that holds nothing: blank, comments only, {} or null."""
    body = [line.strip() for line in text.lstrip("\ufeff").splitlines()]
    body = [line for line in body if line and not line.startswith("#") and line not in ("---", "...")]
    return not body or body in (["{}"], ["null"], ["Null"], ["NULL"], ["~"])


def read_json(path) -> Any:
    """The JSON document in `path`, or a ValueError naming the file (and the line)."""
    import json

    path = Path(path)
    text = read_text(path, MAX_JSON_BYTES, "JSON file")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}:{exc.lineno}: not JSON: {exc.msg}") from None
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply to be a tturt JSON document") from None
