"""When to read a watched file and what a read means: the watcher's pure decision logic.

Nothing here touches the file system, the clock or a thread. The service feeds in what
the observer reported (:meth:`Decider.notice`), what a ``stat`` showed
(:meth:`Decider.observed`) and what a read returned (:meth:`Decider.read_ok`,
:meth:`Decider.read_failed`), each with the current time ``now`` in seconds, and gets
back what to do. Tests drive it with scripted events and a hand-advanced clock.

The rules, per file (``key`` is the path relative to the watched folder):

1. Debounce: every change pushes the next look at the file to ``now + quiet_s``, so a
   burst of events gives one look after the burst.
2. Stability: a look records the file's size, mtime and inode; the file is *ready* when
   a later look, at least ``stable_s`` after, sees the same values. While a writer that
   the observer saw writing has not closed the file (only inotify reports closes) the
   wait is ``unclosed_stable_s`` instead.
3. Read once: a ready file is queued; reading happens when a worker is free. Any change
   withdraws a queued read, so the newest content of a part supersedes an older one
   that has not been read yet. At most one read or plan of a file is in flight; a newer
   content waits for it.
4. Unchanged: a content whose sha256 equals the last one read is reported as unchanged
   and not planned. A file whose size, mtime and inode equal the last read and that had
   no write event since (a scan, a look after a lost event) is not even read.
5. A read that fails, or whose file changed while it was read, is retried after
   ``stable_s``, up to ``read_retries`` times, then reported as a read error.
6. A file that is gone at its look is reported gone (a delete) if it had been seen;
   a delete followed by a new file within ``quiet_s`` is a save, not a delete.
"""

from __future__ import annotations

import enum
import heapq
from dataclasses import dataclass, field

from gripwatch.config import PartSettings, WatchSettings

__all__ = [
    "Change",
    "FileSig",
    "Known",
    "Timing",
    "Decider",
    "Ready",
    "Gone",
    "TooLarge",
    "Submit",
    "Unchanged",
    "Retry",
    "ReadFailed",
]


class Change(enum.Enum):
    """What the observer (or a scan) said about a file."""

    WRITTEN = "written"  # created or modified: a writer may still hold it open
    CLOSED = "closed"  # a writer closed it (inotify only)
    ARRIVED = "arrived"  # renamed or moved into place: its content is complete
    VANISHED = "vanished"  # deleted or moved away; confirmed by the next look
    SEEN = "seen"  # found by a scan; nothing known about writers


@dataclass(frozen=True, slots=True)
class FileSig:
    """What ``stat`` says about a file's content: equal signatures, same content (mostly)."""

    size: int
    mtime_ns: int
    inode: int


@dataclass(frozen=True, slots=True)
class Known:
    """The last content read from a file."""

    sha256: str
    sig: FileSig


@dataclass(frozen=True, slots=True)
class Timing:
    """Waits and limits of the decision rules (seconds, bytes)."""

    quiet_s: float
    stable_s: float
    unclosed_stable_s: float
    read_retries: int
    max_bytes: int
    closes_reported: bool

    @classmethod
    def from_settings(cls, watch: WatchSettings, part: PartSettings, *, polling: bool) -> Timing:
        """The timing for one observer: the polling observer reports no closes, so it
        waits ``polling_stable_s`` for stability instead of ``stable_s``."""
        stable = max(watch.stable_s, watch.polling_stable_s) if polling else watch.stable_s
        return cls(
            quiet_s=watch.debounce_s,
            stable_s=stable,
            unclosed_stable_s=max(stable, watch.unclosed_stable_s),
            read_retries=watch.read_retries,
            max_bytes=int(part.max_file_mb * 1_000_000),
            closes_reported=not polling,
        )


# ----------------------------------------------------------------------------- verdicts


@dataclass(frozen=True, slots=True)
class Ready:
    """The file was stable with ``sig``: read it when a worker is free."""

    key: str
    sig: FileSig


@dataclass(frozen=True, slots=True)
class Gone:
    """The file is gone; ``known`` is its last content read (None: never read)."""

    key: str
    known: Known | None


@dataclass(frozen=True, slots=True)
class TooLarge:
    """The file is larger than the limit; it is not read."""

    key: str
    sig: FileSig
    max_bytes: int
    kind: str = "created"  # the event it is: "created", or "modified" for a known file


@dataclass(frozen=True, slots=True)
class Submit:
    """New content: plan it. ``kind`` is "created" (first content seen) or "modified"."""

    key: str
    sig: FileSig
    sha256: str
    kind: str


@dataclass(frozen=True, slots=True)
class Unchanged:
    """The file was saved again with the content already read."""

    key: str
    sig: FileSig
    sha256: str


@dataclass(frozen=True, slots=True)
class Retry:
    """The read did not give a stable content; the file is looked at again later."""

    key: str
    attempt: int


@dataclass(frozen=True, slots=True)
class ReadFailed:
    """The read failed ``attempts`` times in a row; ``problem`` says why."""

    key: str
    problem: str
    attempts: int


# ----------------------------------------------------------------------------- state


@dataclass(slots=True)
class _Entry:
    due: float | None = None  # next look; None: nothing to do
    unclosed: bool = False  # a writer was seen writing and has not closed the file
    changed: bool = False  # a write event arrived since the last read
    candidate: FileSig | None = None  # signature of the last look
    since: float = 0.0  # when ``candidate`` was first seen
    retries: int = 0
    exists: bool = False  # seen on disk at least once
    known: Known | None = None
    rejected: FileSig | None = None  # too large or unreadable with this signature


@dataclass(slots=True)
class Decider:
    """The decision state of every watched file. Not thread-safe: one caller."""

    timing: Timing
    _entries: dict[str, _Entry] = field(default_factory=dict)
    _heap: list[tuple[float, str]] = field(default_factory=list)
    _ready: dict[str, FileSig] = field(default_factory=dict)  # insertion order = queue order
    _busy: dict[str, FileSig] = field(default_factory=dict)  # read or plan in flight

    # -- inputs from the observer ---------------------------------------------------

    def notice(self, key: str, change: Change, now: float) -> None:
        """The observer (or a scan) reported ``change`` for ``key`` at ``now``."""
        e = self._entries.get(key)
        if e is None:
            e = self._entries[key] = _Entry()
        self._ready.pop(key, None)  # any change withdraws a queued read: newest wins
        if change is Change.WRITTEN:
            e.unclosed = self.timing.closes_reported
            e.changed = True
        elif change in (Change.CLOSED, Change.ARRIVED):
            e.unclosed = False
            e.changed = True
        e.candidate = None
        self._schedule(key, e, now + self.timing.quiet_s)

    def moved(self, src: str, dest: str, now: float) -> Known | None:
        """``src`` was renamed to ``dest``. Returns ``src``'s last content read.

        ``dest`` is looked at like a new file: its part is planned under its own name.
        """
        e = self._entries.pop(src, None)
        self._ready.pop(src, None)
        self.notice(dest, Change.ARRIVED, now)
        return e.known if e is not None else None

    def forget(self, key: str) -> None:
        """Stop tracking ``key`` (for example a link that points outside the folder)."""
        self._entries.pop(key, None)
        self._ready.pop(key, None)

    def tracked(self) -> list[str]:
        """Every tracked file."""
        return list(self._entries)

    # -- looks ----------------------------------------------------------------------

    def next_due(self) -> float | None:
        """The earliest time a look is due, or None when nothing waits."""
        while self._heap:
            t, key = self._heap[0]
            e = self._entries.get(key)
            if e is not None and e.due == t:
                return t
            heapq.heappop(self._heap)  # stale: the entry was rescheduled or dropped
        return None

    def due(self, now: float) -> list[str]:
        """Files whose look is due at ``now`` (``stat`` them, then call :meth:`observed`)."""
        out: list[str] = []
        while self._heap and self._heap[0][0] <= now:
            t, key = heapq.heappop(self._heap)
            e = self._entries.get(key)
            if e is not None and e.due == t:
                e.due = None
                out.append(key)
        return out

    def observed(self, key: str, sig: FileSig | None, now: float) -> Ready | Gone | TooLarge | None:
        """The look at ``key`` found ``sig`` (None: no such file). None: keep waiting."""
        e = self._entries.get(key)
        if e is None:
            return None
        e.due = None
        if sig is None:
            self._ready.pop(key, None)
            del self._entries[key]
            return Gone(key, e.known) if (e.exists or e.known is not None) else None
        e.exists = True
        if not e.changed and sig in (e.rejected, e.known.sig if e.known else None):
            e.candidate = None
            return None  # as last read (or refused): a scan or a lost event, not a save
        if sig != e.candidate:
            e.candidate, e.since = sig, now
            self._schedule(key, e, now + self._window(e))
            return None
        if now < e.since + self._window(e):
            self._schedule(key, e, e.since + self._window(e))
            return None
        if sig.size > self.timing.max_bytes:
            e.rejected, e.changed = sig, False
            kind = "created" if e.known is None else "modified"
            return TooLarge(key, sig, self.timing.max_bytes, kind)
        self._ready[key] = sig
        return Ready(key, sig)

    # -- reads ----------------------------------------------------------------------

    def take_ready(self) -> Ready | None:
        """The oldest queued read whose file has nothing in flight; it is now in flight."""
        for key, sig in self._ready.items():
            if key not in self._busy:
                del self._ready[key]
                self._busy[key] = sig
                return Ready(key, sig)
        return None

    def queued(self) -> int:
        """Reads waiting for a worker."""
        return len(self._ready)

    def pending(self) -> list[str]:
        """Every file with work not yet begun: reads waiting for a worker (oldest first),
        then files waiting for their next look (settling, or not yet closed)."""
        looks = [
            k for k, e in self._entries.items()
            if e.due is not None and k not in self._ready and k not in self._busy
        ]
        return [*self._ready, *looks]

    def read_ok(
        self, key: str, sig: FileSig, sha256: str, now: float
    ) -> Submit | Unchanged | Retry:
        """A read of ``key`` taken from :meth:`take_ready` returned content ``sha256``.

        ``sig`` is what ``fstat`` said before and after reading; a signature other than
        the ready one means the file changed since it was stable: look again.
        """
        expected = self._busy.pop(key, None)
        e = self._entries.get(key)
        if e is None or sig != expected:
            if e is not None:
                e.candidate = None
                self._schedule(key, e, now + self.timing.quiet_s)
            return Retry(key, e.retries if e is not None else 0)
        e.changed, e.retries, e.rejected = False, 0, None
        previous = e.known
        e.known = Known(sha256, sig)
        if previous is not None and previous.sha256 == sha256:
            return Unchanged(key, sig, sha256)
        self._busy[key] = sig  # in flight until finished()
        return Submit(key, sig, sha256, "created" if previous is None else "modified")

    def read_failed(self, key: str, problem: str, now: float) -> Retry | ReadFailed:
        """A read of ``key`` failed with ``problem`` (or its file changed while read)."""
        failed_sig = self._busy.pop(key, None)
        e = self._entries.get(key)
        if e is None:
            return ReadFailed(key, problem, 0)
        e.retries += 1
        if e.retries > self.timing.read_retries:
            attempts, e.retries = e.retries, 0
            e.rejected, e.changed = failed_sig, False
            return ReadFailed(key, problem, attempts)
        e.candidate = None
        self._schedule(key, e, now + self.timing.stable_s)
        return Retry(key, e.retries)

    def finished(self, key: str) -> None:
        """The plan of ``key`` submitted after :meth:`read_ok` is done (or failed)."""
        self._busy.pop(key, None)

    def in_flight(self) -> int:
        """Files with a read or plan in flight."""
        return len(self._busy)

    # -- helpers --------------------------------------------------------------------

    def _window(self, e: _Entry) -> float:
        return self.timing.unclosed_stable_s if e.unclosed else self.timing.stable_s

    def _schedule(self, key: str, e: _Entry, t: float) -> None:
        e.due = t
        heapq.heappush(self._heap, (t, key))
