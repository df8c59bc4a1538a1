"""The watcher's outputs to the MCAP archive and to the rerun recording."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gripwatch.archive.errors import ArchiveError
from gripwatch.watch.records import ErrorRecord, EventRecord, Output, PlanRecord

__all__ = ["ArchiveOutput", "RerunOutput"]


class ArchiveOutput(Output):
    """Writes events, plans and errors to an ``ArchiveWriter`` (closed with the session).

    A write that fails (a full disk) does not stop the watcher. ``notify`` says so once,
    the records that follow are not archived, and every ``RESUME_EVERY_S`` a new file of
    the session is tried; once a record is archived in one, ``notify`` says where
    archiving goes on. Everything archived before the failure stays readable; events
    still in memory when it happened (``flush_interval_s``) are lost with it. A file
    whose summary cannot be written at the end is said too, and the session ends as usual.
    """

    RESUME_EVERY_S = 10.0

    def __init__(
        self,
        writer: Any,
        notify: Callable[[str], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.writer = writer
        self.notify = notify
        self._clock = clock
        self._next_try = 0.0
        self._said_failure = False

    def event(self, rec: EventRecord) -> None:
        self._archive(
            self.writer.write_event,
            path=str(rec.path),
            content_hash=rec.content_hash or None,
            size=rec.size if rec.content_hash else None,  # never read: no size either
            kind=rec.kind,
            dest_path=str(rec.dest_path) if rec.dest_path else None,
            name=rec.name,
            dest_name=rec.dest_name if rec.dest_path else None,
        )

    def plan(self, rec: PlanRecord) -> None:
        self._archive(
            self.writer.write_plan,
            rec.result,
            path=str(rec.path),
            name=rec.name,
            content_hash=rec.content_hash,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
            result_json=rec.result_json,
        )

    def error(self, rec: ErrorRecord) -> None:
        self._archive(
            self.writer.write_error,
            path=str(rec.path),
            stage=rec.stage,
            message=f"{rec.path}: {rec.message}",
            name=rec.name,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
        )

    def close(self) -> None:
        if self.writer.failure is not None and not self._said_failure:
            # found by the writer's flusher after the last record: nothing said it yet
            self._say(f"{self.writer.failure}; the session's last records are not archived")
        try:
            self.writer.close()
        except ArchiveError as exc:  # the summary did not fit: the records are all there
            self._say(f"{exc}; every plan and error is in it, but no summary (it is read "
                      "front to back)")

    def _archive(self, write: Callable[..., None], *args: Any, **kwargs: Any) -> None:
        resumed: Path | None = None
        if self.writer.failure is not None:  # found by this output or the writer's flusher
            self._failed()
            resumed = self._resume()
            if resumed is None:
                return
        try:
            write(*args, **kwargs)
        except ArchiveError:
            if self.writer.failure is None:
                raise  # not the disk but the record: a bug, to be seen
            self._failed()  # said once: a new file that fails at once is not said again
            return
        if resumed is not None:
            self._said_failure = False
            self._say(
                f"archiving again in {resumed}; what happened since the failure is not "
                "in the archive"
            )

    def _failed(self) -> None:
        """Say the failure, once, and wait before the first try of a new file."""
        if self._said_failure:
            return
        self._said_failure = True
        self._next_try = self._clock() + self.RESUME_EVERY_S
        self._say(
            f"{self.writer.failure}; the watcher goes on, and archives again when "
            "a new file can be written"
        )

    def _resume(self) -> Path | None:
        """The session's next file, if it is time to try one and it can be started."""
        if self._clock() < self._next_try:
            return None
        self._next_try = self._clock() + self.RESUME_EVERY_S
        try:
            path: Path = self.writer.resume()
        except ArchiveError:
            return None
        return path

    def _say(self, text: str) -> None:
        if self.notify is not None:
            self.notify(text)


class RerunOutput(Output):
    """Logs plans and errors to rerun through ``PlanLogger`` (one recording per session).

    A note the recording makes while it logs (the ``.rrd`` file's disk is full, a viewer
    stopped answering) goes to ``notify``, once; the session prints it on stderr.
    """

    def __init__(self, logger: Any, notify: Callable[[str], None] | None = None) -> None:
        self.logger = logger
        self.notify = notify
        self._told = len(logger.recording.notes)  # those at the start are printed then
        self._told_file_error = False

    def plan(self, rec: PlanRecord) -> None:
        self.logger.log_plan(
            rec.result,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
            mesh=rec.mesh,
            previous=rec.previous,
        )
        self._tell()

    def error(self, rec: ErrorRecord) -> None:
        self.logger.log_error(
            part_name=rec.name,
            path=str(rec.path),
            stage=rec.stage,
            message=rec.message,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
        )
        self._tell()

    def _tell(self) -> None:
        recording = self.logger.recording
        new, self._told = recording.notes[self._told :], len(recording.notes)
        if recording.file_error is not None and not self._told_file_error:
            self._told_file_error = True
            new.append(f"{recording.file_error}; the recording stops there, the archive goes on")
        if self.notify is not None:
            for text in new:
                self.notify(text)
