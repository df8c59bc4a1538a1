"""Whether an ``.rrd`` path can be written, found out before any planning.

A file that cannot be written would otherwise show only once the recording is written,
after the planning (``gripwatch.rrd_pump``): gripwatch asks first, and names the flag (or
the setting) and the path.
"""

from __future__ import annotations

import contextlib
import os
import stat
from pathlib import Path

from gripwatch.errors import SinkError

__all__ = ["check_rrd_target"]


def check_rrd_target(path: Path, *, option: str = "--rrd") -> None:
    """Make ``path``'s folder and check that the file can be written, before any planning.

    For a file, one byte is appended and flushed, the one test every kind of refusal
    answers (a path under /proc, a full or read-only file system, permissions); the file
    is then cut back to its size, or removed when it did not exist. A pipe or a terminal
    is only checked for permission.

    Raises
    ------
    SinkError
        naming ``option`` and the path.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SinkError(option, str(path), f"cannot create its folder: {exc.strerror}") from exc
    if path.is_dir():
        raise SinkError(option, str(path), "is a folder, expected a file name")
    existed = os.path.lexists(path)
    if existed and not _probe_safe(path):
        # a pipe (/dev/stdout into `rerun -`) or a terminal: a probe byte would go into the
        # stream, and opening a pipe waits for its reader; rerun's own error is caught later
        if not os.access(path, os.W_OK):
            raise SinkError(option, str(path), "cannot be written: permission denied")
        return
    try:
        with open(path, "ab") as f:
            size = f.tell()
            # a byte written and flushed: a full file system (or /dev/full) opens fine
            f.write(b"\0")
            f.flush()
            if not f.isatty() and stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                f.truncate(size)
    except OSError as exc:
        raise SinkError(option, str(path), f"cannot be written: {exc.strerror}") from exc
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
