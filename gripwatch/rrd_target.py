"""Whether an ``.rrd`` path can be written, found out before any planning.

A file that cannot be written would otherwise show only once the recording is written,
after the planning (``gripwatch.rrd_pump``): gripwatch asks first, and names the flag (or
the setting) and the path.
"""

from __future__ import annotations

import os
from pathlib import Path

from gripwatch.errors import SinkError
from gripwatch.write_probe import make_folders, probe_writable

__all__ = ["check_rrd_target"]


def check_rrd_target(path: str | Path, *, option: str = "--rrd") -> None:
    """Make ``path``'s folder and check that the file can be written, before any planning
    (:func:`gripwatch.write_probe.probe_writable`: the file is left as it was).

    Raises
    ------
    SinkError
        naming ``option`` and the path.
    """
    shown, path = str(path), Path(path)
    if path.is_dir():
        raise SinkError(option, shown, "is a folder, expected a file name")
    # "out/" names a folder; pathlib drops the slash, and a file "out" was written
    if os.path.basename(shown) in ("", ".", ".."):
        raise SinkError(option, shown, "names a folder, expected a file name")
    try:
        make_folders(path.parent)
    except OSError as exc:
        raise SinkError(option, shown, f"cannot create its folder: {exc.strerror}") from exc
    try:
        probe_writable(path)
    except OSError as exc:
        raise SinkError(option, shown, f"cannot be written: {exc.strerror}") from exc
