"""Whether an output file can be written, found out before any planning, leaving it as
it was.

Each output (the ``.rrd`` recording, the SVG pictures) is written after the planning; a
file that cannot be written would show only then, after the user has waited for it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from pathlib import Path

__all__ = ["probe_writable", "make_folders"]


def make_folders(folder: Path) -> None:
    """``folder`` and its missing parents, as ``mkdir -p``; where a file stands in the
    way, the error names it (``a.mcap is a file, not a folder``) instead of the system's
    bare "File exists" or "Not a directory".

    Raises
    ------
    OSError
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        blocker = next((p for p in (folder, *folder.parents) if p.exists() and not p.is_dir()),
                       None)
        if blocker is None:
            raise
        raise NotADirectoryError(
            errno.ENOTDIR, f"{blocker} is a file, not a folder", str(folder)
        ) from exc


def probe_writable(path: Path) -> None:
    """Check that the file ``path`` (in an existing folder) can be written.

    For a file, one byte is appended and flushed, the one test every kind of refusal
    answers (a path under /proc, a full or read-only file system, permissions); the file
    is then cut back to its size, or removed when it did not exist. A pipe or a terminal
    is only checked for permission.

    Raises
    ------
    OSError
        the error writing the file would have met (EACCES for a pipe or a terminal that
        may not be written).
    """
    existed = os.path.lexists(path)
    if existed and not _probe_safe(path):
        # a pipe (/dev/stdout into `rerun -`) or a terminal: a probe byte would go into the
        # stream, and opening a pipe waits for its reader; a later error is caught later
        if not os.access(path, os.W_OK):
            raise PermissionError(errno.EACCES, "permission denied", str(path))
        return
    try:
        with open(path, "ab") as f:
            size = f.tell()
            # a byte written and flushed: a full file system (or /dev/full) opens fine
            f.write(b"\0")
            f.flush()
            if not f.isatty() and stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                f.truncate(size)
    finally:
        if not existed:
            with contextlib.suppress(OSError):
                path.unlink()


def _probe_safe(path: Path) -> bool:
    """Whether a byte may be written to ``path`` to test it: a file, or a device such as
    /dev/null or /dev/full, but not a pipe, a socket or a terminal."""
    mode = path.stat().st_mode
    if stat.S_ISREG(mode):
        return True
    if not stat.S_ISCHR(mode):
        return False
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
    except OSError:
        return True  # the probe's own open names the problem
    try:
        return not os.isatty(fd)
    finally:
        os.close(fd)
