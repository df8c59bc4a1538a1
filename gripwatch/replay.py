"""Replay: archived plans and errors, in the order they happened, without re-planning.

``iter_replay`` is pure: it orders an Archive's plans and errors as they were archived
(the MCAP log time; the watcher archives each plan as it finishes) and pairs every plan
with the previous plan of the same part, so the logger says what changed exactly as the
watcher did live. Not by save time: a file's modification time can go backwards (a copy
that keeps it, an unzipped export, an older file renamed onto the part's name), and the
watcher compared each plan with the one it had planned before, whatever their mtimes.
``log_replay`` feeds those items to a plan logger (``gripwatch.rerun_log.PlanLogger``).
``gripwatch history`` reads the same iterator, so both agree on order and on "previous".
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from gripwatch.archive import Archive, ArchivedError, ArchivedEvent, ArchivedPlan
from gripwatch.summary import saved_at_text

__all__ = [
    "ReplayPlan",
    "ReplayError",
    "ReplayEvent",
    "Session",
    "ReplayItem",
    "ReplayCounts",
    "PlanLoggerLike",
    "RevisionTimeline",
    "part_name",
    "iter_replay",
    "iter_history",
    "log_replay",
]


@dataclass(frozen=True, slots=True)
class Session:
    """The session an item was archived in: its id and when it started."""

    session_id: str
    started_at_ns: int


@dataclass(frozen=True, slots=True)
class ReplayPlan:
    """One archived plan, with the previous archived plan of the same part (or None)."""

    name: str
    path: str
    content_hash: str
    revision: int
    saved_at_ns: int
    result: dict[str, Any]
    previous: dict[str, Any] | None
    file: Path
    session: Session | None = None


@dataclass(frozen=True, slots=True)
class ReplayError:
    """One archived error. ``saved_at_ns`` falls back to the time it was archived."""

    name: str
    path: str
    stage: str
    message: str
    revision: int | None
    saved_at_ns: int
    file: Path
    session: Session | None = None


@dataclass(frozen=True, slots=True)
class ReplayEvent:
    """A part file deleted, or moved to another name (``dest_name``, ``dest_path``).

    ``content_hash`` is that of the last content read (None when none was); ``time_ns``
    is when the change was seen.
    """

    name: str
    path: str
    kind: str  # "deleted" or "moved"
    content_hash: str | None
    time_ns: int
    dest_name: str | None
    dest_path: str | None
    file: Path
    session: Session | None = None


ReplayItem = ReplayPlan | ReplayError


@dataclass(frozen=True, slots=True)
class ReplayCounts:
    """What a replay logged."""

    plans: int
    errors: int
    parts: int


class PlanLoggerLike(Protocol):
    """The two calls of ``gripwatch.rerun_log.PlanLogger`` that replay makes."""

    def log_plan(
        self,
        result: dict[str, Any],
        *,
        revision: int,
        saved_at_ns: int,
        mesh: Any = None,
        previous: dict[str, Any] | None = None,
        note: str = "",
    ) -> Any: ...

    def log_error(
        self,
        *,
        part_name: str,
        path: str,
        stage: str,
        message: str,
        revision: int,
        saved_at_ns: int,
        note: str = "",
    ) -> Any: ...


def part_name(name: str | None, path: str) -> str:
    """A part's name: as archived, else the file's stem (errors before the name was known)."""
    return name if name is not None else Path(path).stem


def _time_ns(item: ArchivedPlan | ArchivedError) -> int:
    return item.saved_at_ns if item.saved_at_ns is not None else item.log_time_ns


def iter_replay(archive: Archive, *, part: str | None = None) -> Iterator[ReplayItem]:
    """The archive's plans and errors in the order they were saved.

    Parameters
    ----------
    archive : from ``read_archive``.
    part : only this part (by name; an error without a name matches its file's stem).

    Yields
    ------
    ReplayPlan or ReplayError, in archive order (log time, which increases within a
    session; equal times, from two sessions at once, keep file order); each plan
    carries the result of the part's previous plan as ``previous`` (None for its
    first), across sessions too. An error does not reset ``previous``: the next plan
    compares with the last good one. Each item names its ``session`` (None for a file
    without a session message).
    """
    for item in _in_order(archive, part, with_events=False):
        assert not isinstance(item, ReplayEvent)
        yield item


def iter_history(
    archive: Archive, *, part: str | None = None
) -> Iterator[ReplayItem | ReplayEvent]:
    """As ``iter_replay``, with each part file's deletes and moves (``ReplayEvent``) in
    their places. Neither changes ``previous``: a part saved again after a delete is
    compared with its last plan before it, as the watcher compares it."""
    return _in_order(archive, part, with_events=True)


Archived = ArchivedPlan | ArchivedError | ArchivedEvent


def _in_order(
    archive: Archive, part: str | None, *, with_events: bool
) -> Iterator[ReplayItem | ReplayEvent]:
    items: list[Archived] = [*archive.plans, *archive.errors]
    if with_events:
        items.extend(e for e in archive.events if e.kind in ("deleted", "moved"))
    items.sort(key=lambda i: i.log_time_ns)
    # every file of a session (a rotated one too) starts with its session message
    session_of = {s.file: Session(s.session_id, s.started_at_ns) for s in archive.sessions}
    # an event archived before events named their parts takes the name of the plans
    # and errors of its path
    name_of_path = {i.path: part_name(i.name, i.path) for i in items if i.name is not None}
    previous: dict[str, dict[str, Any]] = {}
    for item in items:
        session = session_of.get(item.file)
        if isinstance(item, ArchivedEvent):
            event = _event(item, name_of_path, session)
            if part is None or part in (event.name, event.dest_name):
                yield event
            continue
        name = part_name(item.name, item.path)
        if part is not None and name != part:
            continue
        if isinstance(item, ArchivedPlan):
            yield ReplayPlan(
                name=name,
                path=item.path,
                content_hash=item.content_hash,
                revision=item.revision,
                saved_at_ns=item.saved_at_ns,
                result=item.result,
                previous=previous.get(name),
                file=item.file,
                session=session,
            )
            previous[name] = item.result
        else:
            yield ReplayError(
                name=name,
                path=item.path,
                stage=item.stage,
                message=item.message,
                revision=item.revision,
                saved_at_ns=_time_ns(item),
                file=item.file,
                session=session,
            )


def _event(
    item: ArchivedEvent, name_of_path: dict[str, str], session: Session | None
) -> ReplayEvent:
    def name(archived: str | None, path: str) -> str:
        if archived is not None:
            return archived
        return name_of_path.get(path, Path(path).stem)

    dest = item.dest_path
    return ReplayEvent(
        name=name(item.name, item.path),
        path=item.path,
        kind=item.kind,
        content_hash=item.content_hash,
        time_ns=item.time_ns,
        dest_name=None if dest is None else name(item.dest_name, dest),
        dest_path=dest,
        file=item.file,
        session=session,
    )


class RevisionTimeline:
    """Where replay puts each item on the ``revision`` timeline: a part's revisions one
    after the other, session after session.

    A watcher session counts every part's revisions from 1, so logging them as archived
    put a later session's revision 3 on the earlier one's, and the viewer showed only
    one of them. A session's revisions therefore go after the part's last one so far,
    their gaps kept; numbers that already follow on (one session, or sessions numbered
    on) stay as archived. ``note`` says the archived number where it differs.
    """

    def __init__(self) -> None:
        self._latest: dict[str, int] = {}  # per part: the last place given
        self._offset: dict[str, tuple[str, int]] = {}  # per part: its session, the offset

    def place(
        self, name: str, session: Session | None, revision: int | None, file: Path | None = None
    ) -> int:
        """The timeline's revision for an item; one without a revision (a file that could
        not be read before it got one) at the part's latest, 0 before any. Items of a
        ``file`` without a session message count as a session of their own."""
        latest = self._latest.get(name, 0)
        if revision is None:
            return latest
        key = session.session_id if session is not None else f"file {file}"
        known = self._offset.get(name)
        if known is None or known[0] != key:  # the part's first item of this session
            offset = 0 if known is None else max(0, latest + 1 - revision)
            known = self._offset[name] = (key, offset)
        placed = known[1] + revision
        self._latest[name] = max(latest, placed)
        return placed

    @staticmethod
    def note(item: ReplayItem, placed: int) -> str:
        """The archived number, when the timeline's differs ("" otherwise)."""
        if item.revision is None or placed == item.revision:
            return ""
        if item.session is None:
            return f"Revision {item.revision} of its session (a file without a session record)."
        started = saved_at_text(item.session.started_at_ns)
        return f"Revision {item.revision} of the watcher session started {started}."


def log_replay(items: Iterable[ReplayItem], logger: PlanLoggerLike) -> ReplayCounts:
    """Log replay items through the live plan logger, on their original timelines.

    Plans are logged exactly as archived (the logger names the part from the result, as
    it did live), each at its place on the ``revision`` timeline
    (:class:`RevisionTimeline`) and its save time on ``saved_at``. An error archived
    without a revision (the file could not be read before one was given) is logged at
    the part's latest revision so far, 0 before any.
    """
    plans = errors = 0
    timeline = RevisionTimeline()
    parts: set[str] = set()
    for item in items:
        placed = timeline.place(item.name, item.session, item.revision, item.file)
        note = timeline.note(item, placed)
        parts.add(item.name)
        if isinstance(item, ReplayPlan):
            logger.log_plan(
                item.result,
                revision=placed,
                saved_at_ns=item.saved_at_ns,
                mesh=None,
                previous=item.previous,
                note=note,
            )
            plans += 1
        else:
            logger.log_error(
                part_name=item.name,
                path=item.path,
                stage=item.stage,
                # an archived message names its file; the error line names it already
                message=item.message.removeprefix(f"{item.path}: "),
                revision=placed,
                saved_at_ns=item.saved_at_ns,
                note=note,
            )
            errors += 1
    return ReplayCounts(plans=plans, errors=errors, parts=len(parts))
