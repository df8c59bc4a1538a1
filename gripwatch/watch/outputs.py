"""The watcher's outputs to the MCAP archive and to the rerun recording."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gripwatch.watch.records import ErrorRecord, EventRecord, Output, PlanRecord

__all__ = ["ArchiveOutput", "RerunOutput"]


class ArchiveOutput(Output):
    """Writes events, plans and errors to an ``ArchiveWriter`` (closed with the session)."""

    def __init__(self, writer: Any) -> None:
        self.writer = writer

    def event(self, rec: EventRecord) -> None:
        self.writer.write_event(
            path=str(rec.path),
            content_hash=rec.content_hash or None,
            size=rec.size if rec.content_hash else None,  # never read: no size either
            kind=rec.kind,
            dest_path=str(rec.dest_path) if rec.dest_path else None,
        )

    def plan(self, rec: PlanRecord) -> None:
        self.writer.write_plan(
            rec.result,
            path=str(rec.path),
            name=rec.name,
            content_hash=rec.content_hash,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
            result_json=rec.result_json,
        )

    def error(self, rec: ErrorRecord) -> None:
        self.writer.write_error(
            path=str(rec.path),
            stage=rec.stage,
            message=f"{rec.path}: {rec.message}",
            name=rec.name,
            revision=rec.revision,
            saved_at_ns=rec.saved_at_ns,
        )

    def close(self) -> None:
        self.writer.close()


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
