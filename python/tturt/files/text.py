"""Parameter and JSON files as text: at most 1 MiB, UTF-8, with a ValueError naming the
file for a folder, a missing file or bytes that are not text."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from .._ext import _core

def not_utf8(path, exc: UnicodeDecodeError, what: str = "a scenario file is YAML or JSON text") -> ValueError:
    """The error of a file that is not UTF-8 text, naming it."""
    return ValueError(f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at position {exc.start}); {what}")


def read_file_text(path, what: str = "scenario file") -> str:
    """The text of a parameter file (YAML or JSON, at most 1 MiB): ValueError naming the
    file if it is a folder, missing, too large or not UTF-8 text."""

    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a folder, not a {what}")
    try:
        return _core.read_yaml_file(str(path))  # "X: cannot read: No such file or directory", ...
    except UnicodeDecodeError as exc:
        raise not_utf8(path, exc, f"a {what} is YAML or JSON text") from None


def is_empty_document(text: str) -> bool:
    """True for YAML or JSON text that holds nothing: blank, comments only, {} or null."""
    body = [line.strip() for line in text.lstrip("\ufeff").splitlines()]
    body = [line for line in body if line and not line.startswith("#") and line not in ("---", "...")]
    return not body or body in (["{}"], ["null"], ["Null"], ["NULL"], ["~"])


def read_json(path) -> Any:
    """The JSON document in `path`, or a ValueError naming the file (and the line)."""
    import json

    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a folder, not a JSON file")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise not_utf8(path, exc, "a JSON file is text") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}:{exc.lineno}: not JSON: {exc.msg}") from None
