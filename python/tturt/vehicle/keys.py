"""Signing keys for signed messages (docs/signing.md): ``tturt key new FILE`` writes a
fresh 32-byte key as 64 hex digits, readable by its owner only, and never overwrites one."""
from __future__ import annotations

import os
import secrets
from pathlib import Path


class KeyFileError(ValueError):
    """A key file that cannot be written (it exists, or its folder does not)."""


def new_key_file(path: str | os.PathLike) -> Path:
    """Writes a new random key to `path` with mode 600 (created so: never readable by
    others, not even for a moment). Refuses an existing file."""
    text = os.fspath(path)
    path = Path(path)
    if path.is_dir() or text == "" or text.endswith(("/", os.sep)) or path.name in ("", ".", ".."):
        what = "is a folder" if path.is_dir() or text == "" else "names a folder (it ends in /)"
        raise KeyFileError(f"{text or repr(text)}: {what}, not a key file; give a file name, e.g. "
                           f"{path / 'tturt.key'}")
    if not path.parent.is_dir():
        raise KeyFileError(f"{path}: folder {path.parent} does not exist")
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise KeyFileError(f"{path}: exists; a key is never overwritten (remove it first to replace it)") from None
    except OSError as exc:
        raise KeyFileError(f"{path}: cannot create it ({exc.strerror})") from None
    with os.fdopen(fd, "w") as f:
        f.write("# tturt message signing key (docs/signing.md): keep it secret, mode 600\n")
        f.write(secrets.token_hex(32) + "\n")
    os.chmod(path, 0o600)  # whatever the umask did
    return path
