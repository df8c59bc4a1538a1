"""What reading an archive returns: one frozen record per message, and the Archive.

The converters turn one decoded JSON message into its record and raise ``Malformed``
(with the reason) for a message that lacks a key or has a key of the wrong type.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gripwatch.archive.schemas import TOPIC_ERRORS, TOPIC_EVENTS, TOPIC_PLANS, TOPIC_SESSION

__all__ = [
    "Archive",
    "ArchivedSession",
    "ArchivedEvent",
    "ArchivedPlan",
    "ArchivedError",
    "Malformed",
    "CONVERTERS",
]


class Malformed(ValueError):
    """A message that does not have the shape its schema gives (the reason is the text)."""


@dataclass(frozen=True, slots=True)
class ArchivedSession:
    """One ``/gripwatch/session`` message; ``data`` is the whole message as written."""

    session_id: str
    file_index: int
    started_at_ns: int
    command: str
    config: dict[str, Any]
    versions: dict[str, str | None]
    data: dict[str, Any]
    log_time_ns: int
    file: Path


@dataclass(frozen=True, slots=True)
class ArchivedEvent:
    """One ``/gripwatch/events`` message: a change seen in the watched folder."""

    path: str
    content_hash: str | None
    size: int | None
    kind: str
    time_ns: int
    dest_path: str | None
    log_time_ns: int
    file: Path
    name: str | None = None  # the part; None in archives written before it was recorded
    dest_name: str | None = None


@dataclass(frozen=True, slots=True)
class ArchivedPlan:
    """One ``/gripwatch/plans`` message; ``result`` is the plan result as planned."""

    name: str
    path: str
    content_hash: str
    revision: int
    saved_at_ns: int
    result: dict[str, Any]
    log_time_ns: int
    file: Path


@dataclass(frozen=True, slots=True)
class ArchivedError:
    """One ``/gripwatch/errors`` message: a part that could not be planned."""

    path: str
    stage: str
    message: str
    name: str | None
    revision: int | None
    saved_at_ns: int | None
    log_time_ns: int
    file: Path


@dataclass(frozen=True, slots=True)
class Archive:
    """Everything read from some archive files, in file order then message order.

    ``notes`` holds one line per problem met while reading (a file not closed, not MCAP,
    from a newer gripwatch, an unknown channel, ...); a note never stops the reading.
    ``files`` are all the files found, in reading order; ``unread`` those of them that
    could not be read as MCAP at all (missing, unreadable, empty, foreign).
    """

    files: list[Path]
    unread: list[Path]
    sessions: list[ArchivedSession]
    events: list[ArchivedEvent]
    plans: list[ArchivedPlan]
    errors: list[ArchivedError]
    notes: list[str]


def _get(
    msg: dict[str, Any], key: str, kinds: type | tuple[type, ...], *, optional: bool = False
) -> Any:
    if key not in msg:
        if optional:
            return None
        raise Malformed(f"missing key {key!r}")
    value = msg[key]
    if value is None and optional:
        return None
    if isinstance(value, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
        raise Malformed(f"{key!r} has the wrong type (bool)")
    if not isinstance(value, kinds):
        raise Malformed(f"{key!r} has the wrong type ({type(value).__name__})")
    return value


def _session(msg: dict[str, Any], log_time_ns: int, file: Path) -> ArchivedSession:
    return ArchivedSession(
        session_id=_get(msg, "session_id", str),
        file_index=_get(msg, "file_index", int),
        started_at_ns=_get(msg, "started_at_ns", int),
        command=_get(msg, "command", str),
        config=_get(msg, "config", dict),
        versions=_get(msg, "versions", dict),
        data=msg,
        log_time_ns=log_time_ns,
        file=file,
    )


def _event(msg: dict[str, Any], log_time_ns: int, file: Path) -> ArchivedEvent:
    return ArchivedEvent(
        path=_get(msg, "path", str),
        content_hash=_get(msg, "content_hash", str, optional=True),
        size=_get(msg, "size", int, optional=True),
        kind=_get(msg, "kind", str),
        time_ns=_get(msg, "time_ns", int),
        dest_path=_get(msg, "dest_path", str, optional=True),
        log_time_ns=log_time_ns,
        file=file,
        name=_get(msg, "name", str, optional=True),
        dest_name=_get(msg, "dest_name", str, optional=True),
    )


def _plan(msg: dict[str, Any], log_time_ns: int, file: Path) -> ArchivedPlan:
    return ArchivedPlan(
        name=_get(msg, "name", str),
        path=_get(msg, "path", str),
        content_hash=_get(msg, "content_hash", str),
        revision=_get(msg, "revision", int),
        saved_at_ns=_get(msg, "saved_at_ns", int),
        result=_get(msg, "result", dict),
        log_time_ns=log_time_ns,
        file=file,
    )


def _error(msg: dict[str, Any], log_time_ns: int, file: Path) -> ArchivedError:
    return ArchivedError(
        path=_get(msg, "path", str),
        stage=_get(msg, "stage", str),
        message=_get(msg, "message", str),
        name=_get(msg, "name", str, optional=True),
        revision=_get(msg, "revision", int, optional=True),
        saved_at_ns=_get(msg, "saved_at_ns", int, optional=True),
        log_time_ns=log_time_ns,
        file=file,
    )


CONVERTERS: dict[str, Callable[[dict[str, Any], int, Path], Any]] = {
    TOPIC_SESSION: _session,
    TOPIC_EVENTS: _event,
    TOPIC_PLANS: _plan,
    TOPIC_ERRORS: _error,
}
