"""watchdog wiring: file system events of the watched folder, as :class:`Notice` values.

The handler matches paths itself instead of using ``PatternMatchingEventHandler``: with
its default ignore policy that class drops a move whose source is ignored, which is how
many CAD tools save (write ``part.stl.tmp``, rename it to ``part.stl``). Here a move is
split: an ignored or foreign source means the destination *arrived*, an ignored or
foreign destination means the source *vanished*, and a move between two watched files
is a rename.

The observer is scheduled with an event filter that leaves out open and
close-without-write events, so the watcher's own reads produce no events at all. With
inotify, moves that cross the folder's edge are reported as half moves
(``generate_full_events``), so a file moved in from elsewhere is known to be complete.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from dataclasses import dataclass

from watchdog.events import (
    DirCreatedEvent,
    DirDeletedEvent,
    DirMovedEvent,
    EventsLostEvent,
    FileClosedEvent,
    FileCreatedEvent,
    FileDeletedEvent,
    FileModifiedEvent,
    FileMovedEvent,
    FileSystemEvent,
    FileSystemEventHandler,
)
from watchdog.observers.api import BaseObserver

from gripwatch.watch.decisions import Change
from gripwatch.watch.paths import PathRules

__all__ = ["Notice", "NoticeHandler", "RootGuard", "make_observer", "EVENT_FILTER"]

# Everything but opened, closed-without-write and attribute events: reading a file to
# hash it must not produce an event of its own.
EVENT_FILTER: list[type[FileSystemEvent]] = [
    FileCreatedEvent,
    FileModifiedEvent,
    FileClosedEvent,
    FileDeletedEvent,
    FileMovedEvent,
    DirCreatedEvent,
    DirDeletedEvent,
    DirMovedEvent,
    EventsLostEvent,
]


@dataclass(frozen=True, slots=True)
class Notice:
    """One thing the watcher must react to.

    ``what`` is "file" (``key`` had ``change``), "moved" (``key`` renamed to
    ``dest``), "dir_new" (scan the directory ``key``), "dir_gone" (every file under
    ``key`` may be gone), "root_gone" (the watched folder itself was deleted or moved)
    or "lost" (events were lost: rescan everything).
    """

    what: str
    key: str = ""
    change: Change | None = None
    dest: str = ""


class NoticeHandler(FileSystemEventHandler):
    """Turns watchdog events into notices for ``emit`` (called on the observer thread)."""

    def __init__(self, rules: PathRules, emit: Callable[[Notice], None]) -> None:
        super().__init__()
        self._rules = rules
        self._emit = emit

    def dispatch(self, event: FileSystemEvent) -> None:
        for notice in self.translate(event):
            self._emit(notice)

    def translate(self, event: FileSystemEvent) -> list[Notice]:
        """The notices one event gives (often none)."""
        if isinstance(event, EventsLostEvent):
            return [Notice("lost")]
        src = os.fsdecode(event.src_path) if event.src_path else ""
        dest = os.fsdecode(event.dest_path) if event.dest_path else ""
        if event.is_directory:
            return self._directory(event, src, dest)
        key = self._rules.key_of(src) if src else None
        if isinstance(event, FileMovedEvent):
            dkey = self._rules.key_of(dest) if dest else None
            if key and dkey:
                return [Notice("moved", key, dest=dkey)]
            if dkey:
                return [Notice("file", dkey, Change.ARRIVED)]
            return [Notice("file", key, Change.VANISHED)] if key else []
        if key is None:
            return []
        change = {
            FileCreatedEvent: Change.WRITTEN,
            FileModifiedEvent: Change.WRITTEN,
            FileClosedEvent: Change.CLOSED,
            FileDeletedEvent: Change.VANISHED,
        }.get(type(event))
        return [Notice("file", key, change)] if change is not None else []

    def _directory(self, event: FileSystemEvent, src: str, dest: str) -> list[Notice]:
        out: list[Notice] = []
        if isinstance(event, DirDeletedEvent | DirMovedEvent) and src:
            skey = self._rules.dir_key(src)
            if skey == "":  # the watched folder itself (inotify's watch of it ends here)
                out.append(Notice("root_gone"))
            elif skey is not None:
                out.append(Notice("dir_gone", skey))
        if isinstance(event, DirCreatedEvent | DirMovedEvent):
            target = dest if isinstance(event, DirMovedEvent) else src
            dkey = self._rules.dir_key(target) if target else None
            if dkey is not None:
                out.append(Notice("dir_new", dkey))
        return out


def make_observer(*, polling: bool, poll_interval_s: float) -> BaseObserver:
    """The platform's native observer, or the polling one (network shares)."""
    if polling:
        from watchdog.observers.polling import PollingObserver

        return PollingObserver(timeout=poll_interval_s)
    from watchdog.observers import Observer

    try:
        from watchdog.observers.inotify import InotifyObserver
    except ImportError:  # not Linux
        return Observer()
    if Observer is InotifyObserver:
        return InotifyObserver(generate_full_events=True)
    return Observer()


class RootGuard:
    """Keeps the observer on the watched folder when the folder itself goes and comes back.

    A designer may delete the export folder and export into a new one of the same name.
    inotify's watch of a deleted folder is gone for good, so without this the watcher
    would go on running and see nothing. :meth:`check`, called often, looks at the folder
    at most every ``every_s`` seconds and says when it went, came back, or was replaced
    by another folder between two looks (by device and inode); when there is a folder
    again, the observer is pointed at it (the caller then rescans it).
    """

    def __init__(
        self,
        observer: BaseObserver,
        handler: FileSystemEventHandler,
        root: str,
        *,
        every_s: float = 1.0,
    ) -> None:
        self._observer = observer
        self._handler = handler
        self._root = root
        self._every_s = every_s
        self._next = 0.0
        self._ident = self._identity()
        self.schedule()

    def _identity(self) -> tuple[int, int] | None:
        try:
            st = os.stat(self._root)
        except OSError:
            return None
        return (st.st_dev, st.st_ino) if stat.S_ISDIR(st.st_mode) else None

    def schedule(self) -> None:
        """(Re)point the observer at the folder, recursively, without open/close events."""
        self._observer.unschedule_all()
        self._observer.schedule(
            self._handler, self._root, recursive=True, event_filter=EVENT_FILTER
        )

    def lost(self) -> bool:
        """The observer saw the folder itself go: True unless that was known already.

        A folder made again at once can have the old one's inode, so the next look would
        find nothing changed; after this, it finds the folder "back".
        """
        known, self._ident = self._ident is None, None
        self._next = 0.0
        return not known

    def check(self, now: float) -> str | None:
        """"gone", "back" or "replaced" when the folder changed since the last look."""
        if now < self._next:
            return None
        self._next = now + self._every_s
        ident, before = self._identity(), self._ident
        if ident == before:
            return None
        self._ident = ident
        if ident is None:
            return "gone"
        try:
            self.schedule()
        except OSError:  # gone again at once: the next look tells
            self._ident = None
            return "gone" if before is not None else None
        return "back" if before is None else "replaced"
