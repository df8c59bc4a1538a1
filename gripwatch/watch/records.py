"""What the watcher reports, and the interface of everything it reports to.

The service builds one record per happening and hands it to each :class:`Output` in
turn (the MCAP archive, the rerun recording, the terminal view, ...). Records are plain
frozen values; outputs must not change them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gripwatch.changes import RevisionChange

__all__ = [
    "EventRecord",
    "PlanRecord",
    "ErrorRecord",
    "NoteRecord",
    "Output",
    "STAGE_WORDS",
    "WHOLE_MESSAGE_STAGES",
]

# An error's stage in the words a part designer reads.
STAGE_WORDS: dict[str, str] = {
    "read": "could not read the file",
    "load": "could not load the part",
    "com": "could not find the center of mass",
    "slice": "could not slice the part",
    "plan": "could not plan grips",
    "timeout": "planning took too long",
}

# Stages whose message the watcher writes itself as a whole sentence (``planning took
# longer than 60 s (watch.part_timeout_s); cancelled``): the words above would say it twice.
WHOLE_MESSAGE_STAGES: frozenset[str] = frozenset({"timeout"})


@dataclass(frozen=True, slots=True)
class EventRecord:
    """A file event: ``kind`` is created, modified, unchanged, deleted or moved."""

    key: str
    name: str
    path: Path
    kind: str
    content_hash: str
    size: int
    dest_path: Path | None = None
    dest_name: str | None = None


@dataclass(frozen=True, slots=True)
class PlanRecord:
    """One plan of one saved content of a part."""

    key: str
    name: str
    path: Path
    revision: int
    content_hash: str
    size: int
    saved_at_ns: int
    result: dict[str, Any]
    mesh: Any  # (vertices, faces) in part coordinates, or None
    previous: dict[str, Any] | None  # the part's previous plan in this session
    change: RevisionChange
    seconds: float  # planning time in the worker
    # ``result`` encoded for the archive, when the worker did it; ``result`` is then a
    # light copy of it (gripwatch.watch.payload)
    result_json: bytes | None = None


@dataclass(frozen=True, slots=True)
class ErrorRecord:
    """A saved content of a part that could not be planned."""

    key: str
    name: str
    path: Path
    revision: int
    saved_at_ns: int
    stage: str
    message: str
    content_hash: str = ""
    detail: str = ""  # a traceback when the failure was a bug, not the part


@dataclass(frozen=True, slots=True)
class NoteRecord:
    """Something the user should know that is neither a plan nor a part error."""

    key: str
    text: str


class Output:
    """Receives the watcher's records, in order, on the watcher's thread.

    Every method does nothing by default; an output overrides what it needs.
    ``status`` says what the watcher is doing with a part right now ("waiting",
    "planning"); ``tick`` is called at least twice a second.
    """

    def event(self, rec: EventRecord) -> None:
        """A file event."""

    def plan(self, rec: PlanRecord) -> None:
        """A plan."""

    def error(self, rec: ErrorRecord) -> None:
        """A part error."""

    def note(self, rec: NoteRecord) -> None:
        """A note."""

    def status(self, key: str, name: str, status: str) -> None:
        """The watcher's current activity on a part."""

    def tick(self, now: float) -> None:
        """Time passes (for outputs that redraw)."""

    def close(self) -> None:
        """The session ends: flush and close."""
