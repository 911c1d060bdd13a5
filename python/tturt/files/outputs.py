"""A command's output folder: a manifest of what tturt wrote there, a lock against a second
writer, no overwriting of files tturt did not write, and its own stale outputs removed.

    with output_folder(folder, "tturt sweep", force=args.force):
        ...write into folder...

- The lock (flock on the folder itself): a second command writing to the folder is
  refused at once, naming it.
- The manifest (`.tturt-manifest.json`): the names of what tturt wrote there. A folder that
  holds anything else is refused before any work, unless force.
- At a successful end, what the manifest held but this command did not write again (an
  earlier run's outputs that no longer apply) is removed, but for the runs store
  (`runs.jsonl`, which a rerun reads and may leave as it was, and the records it set aside). After an interrupt nothing is
  removed, and the manifest keeps what was written, so the same command resumes there.
- A folder the command made and left empty (interrupted before writing) is removed.

Only the folder's own entries count (a subfolder is one entry, and never removed)."""
from __future__ import annotations

import contextlib
import fcntl
import json
import os
from pathlib import Path
from typing import Iterator

MANIFEST = ".tturt-manifest.json"
_OWN = (MANIFEST, MANIFEST + ".new")
#: Never stale: the runs store a rerun resumes from (unchanged when nothing new ran) and
#: the records of another study it set aside (runs.jsonl.TIME.old).
_KEPT = "runs.jsonl"


def _entries(folder: Path) -> dict[str, int]:
    """The folder's entries and their modification times, ns (tturt's own files left out)."""
    out = {}
    with os.scandir(folder) as it:
        for entry in it:
            if entry.name not in _OWN:
                with contextlib.suppress(FileNotFoundError):
                    out[entry.name] = entry.stat(follow_symlinks=False).st_mtime_ns
    return out


def _read_manifest(folder: Path) -> set[str]:
    path = folder / MANIFEST
    if not path.exists():
        return set()
    from .text import read_text

    try:
        data = json.loads(read_text(path, 16 * 2**20, "output manifest"))
        names = data["written"]
        if not (isinstance(names, list) and all(isinstance(n, str) and "/" not in n for n in names)):
            raise TypeError
    except (ValueError, KeyError, TypeError):
        raise ValueError(f"{path}: not an output manifest of tturt; remove it (and check the folder) "
                         "to write there") from None
    return set(names)


def _write_manifest(folder: Path, tool: str, names: set[str]) -> None:
    path = folder / MANIFEST
    temporary = path.with_name(MANIFEST + ".new")
    temporary.write_text(json.dumps({"tool": tool, "written": sorted(names)}, indent=1) + "\n")
    os.replace(temporary, path)


@contextlib.contextmanager
def output_folder(folder, tool: str, force: bool = False, made: bool = False) -> Iterator[Path]:
    """The folder (which exists) as `tool`'s output folder for the block; see the module.
    made: the command made the folder just now (removed again if nothing is written).
    ValueError, naming the folder, for a second writer or files tturt did not write."""
    folder = Path(folder)
    lock = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)  # a lock file would outlive the lock
    try:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(f"{folder}: another tturt command is writing there; wait for it or use another "
                             "folder") from None
        ours = _read_manifest(folder)
        before = _entries(folder)
        foreign = sorted(set(before) - ours)
        if foreign and not force:
            shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
            raise ValueError(f"{folder}: holds files tturt did not write ({shown}); use another folder, "
                             "or --force to write there anyway")
        finished = False
        try:
            yield folder
            finished = True
        finally:
            after = _entries(folder)
            written = {n for n, mtime in after.items() if before.get(n) != mtime}
            kept = (ours & set(after)) | written
            if finished:
                for name in sorted(n for n in (ours & set(after)) - written if not n.startswith(_KEPT)):
                    path = folder / name
                    if path.is_file() or path.is_symlink():
                        path.unlink()
                        kept.discard(name)
            if made and not after:
                (folder / MANIFEST).unlink(missing_ok=True)
                with contextlib.suppress(OSError):
                    folder.rmdir()
            else:
                _write_manifest(folder, tool, kept)
    finally:
        os.close(lock)
