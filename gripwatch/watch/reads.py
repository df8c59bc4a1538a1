"""Reading a part's file once, whole and unchanged, with its signature."""

from __future__ import annotations

import os
from pathlib import Path

from gripwatch.watch.decisions import FileSig

__all__ = ["Unstable", "file_sig", "read_stable"]


class Unstable(Exception):
    """The file changed while it was read."""


def file_sig(st: os.stat_result) -> FileSig:
    return FileSig(st.st_size, st.st_mtime_ns, st.st_ino)


def read_stable(path: Path) -> tuple[FileSig, bytes]:
    """The file's bytes and signature; :class:`Unstable` when it changed meanwhile (an
    exporter still writing it), so the hash and the planner never see a torn save."""
    with open(path, "rb") as f:
        before = os.fstat(f.fileno())
        data = f.read()
        after = os.fstat(f.fileno())
    sig = file_sig(before)
    if sig != file_sig(after) or len(data) != sig.size:
        raise Unstable(path)
    return sig, data
