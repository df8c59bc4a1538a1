"""ArchiveWriter: one session's messages into new MCAP files, crash-safe and size-rotated.

Crash semantics (see docs/archive.md): ``write_plan`` and ``write_error`` close the open
chunk, hand it to the operating system and ``fsync`` it before they return, so a process
killed with SIGKILL right after keeps them (a power cut too, as far as the disk honours
fsync). Events are batched into the open chunk and a background thread hands any unwritten
chunk to the operating system at most ``flush_interval_s`` after it was started, so an
event survives SIGKILL once that time has passed. A reader recovers every complete chunk
of a file whose writer died; only ``close`` writes the summary and index.
"""

from __future__ import annotations

import os
import threading
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType

from gripwatch.archive.errors import ArchiveError
from gripwatch.archive.messages import (
    encode,
    error_message,
    event_message,
    library_versions,
    plan_message,
    session_message,
)
from gripwatch.archive.scene import scene_update
from gripwatch.archive.schemas import (
    TOPIC_ERRORS,
    TOPIC_EVENTS,
    TOPIC_PLANS,
    TOPIC_SCENE,
    TOPIC_SESSION,
)
from gripwatch.archive.session_files import PROFILE, McapFile, SessionFiles, session_file_name

if TYPE_CHECKING:
    from gripwatch.config import Config

__all__ = ["ArchiveWriter", "COMPRESSIONS", "PROFILE", "session_file_name"]

COMPRESSIONS: dict[str, CompressionType] = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
_MB = 1_000_000


class ArchiveWriter:
    """Write one session's archive; a context manager. Safe to call from several threads.

    Parameters
    ----------
    target : a folder (created if missing), where a new file per session is named
        ``gripwatch-<UTC yyyymmddTHHMMSSZ>-<pid>[-<n>].mcap``; or a path ending ``.mcap``,
        written exactly (an existing file is never overwritten). Rotated files add
        ``-2``, ``-3``, ... to the first file's stem.
    session : the session record; must hold ``command`` (str) and ``config`` (dict,
        ``Config.to_json()``); more keys are kept. The writer adds ``session_id``,
        ``file_index``, ``started_at_ns``, ``pid`` and library ``versions``.
    rotate_mb : a file that has grown past this many MB (10^6 bytes) is finished and the
        session goes on in a new one, which starts with the session message again.
    started_at_ns : when the session started (default: now); it names the first file
    chunk_kb : KiB: the open chunk is written once it passes this size.
    compression : ``"zstd"``, ``"lz4"`` or ``"none"``.
    flush_interval_s : s: the longest a written event waits in memory.

    Raises
    ------
    ArchiveError
        for a bad option, an existing ``.mcap`` target, a target that is a file but no
        ``.mcap``, or a file that cannot be created.
    """

    def __init__(
        self,
        target: str | Path,
        *,
        session: dict[str, Any],
        rotate_mb: float = 256.0,
        chunk_kb: int = 64,
        compression: str = "zstd",
        flush_interval_s: float = 0.25,
        started_at_ns: int | None = None,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ArchiveError(
                target, f"compression must be one of {sorted(COMPRESSIONS)}, got {compression!r}"
            )
        if not (isinstance(rotate_mb, int | float) and rotate_mb > 0):
            raise ArchiveError(target, f"rotate_mb must be > 0, got {rotate_mb!r}")
        if isinstance(chunk_kb, bool) or not isinstance(chunk_kb, int) or chunk_kb < 1:
            raise ArchiveError(target, f"chunk_kb must be a whole number >= 1, got {chunk_kb!r}")
        if not (isinstance(flush_interval_s, int | float) and flush_interval_s > 0):
            raise ArchiveError(target, f"flush_interval_s must be > 0, got {flush_interval_s!r}")
        self._rotate_bytes = int(rotate_mb * _MB)
        self._chunk_bytes = chunk_kb * 1024
        self._compression = COMPRESSIONS[compression]
        self._started_at_ns = time.time_ns() if started_at_ns is None else started_at_ns
        self._pid = os.getpid()
        self._session_id = uuid.uuid4().hex
        # checked and encoded now, so a bad session fails here and not at a rotation
        self._session = session_message(
            session,
            session_id=self._session_id,
            file_index=1,
            started_at_ns=self._started_at_ns,
            pid=self._pid,
            versions=library_versions(),
        )
        encode("ArchiveWriter(session=...)", self._session)
        self._files = SessionFiles(
            Path(target), started_at_ns=self._started_at_ns, pid=self._pid
        )
        self.paths: list[Path] = []
        self._lock = threading.RLock()
        self._last_log_ns = 0
        self._dirty = False
        self._closed = False
        self._failure: ArchiveError | None = None  # a failed write stops the file
        self._file = self._open(1)
        self._stop = threading.Event()
        self._flusher = threading.Thread(
            target=self._flush_loop,
            args=(float(flush_interval_s),),
            name=f"gripwatch-archive-flush-{self._files.first.name}",
            daemon=True,
        )
        self._flusher.start()

    @classmethod
    def from_config(
        cls, target: str | Path, config: Config, *, command: str, **session: Any
    ) -> ArchiveWriter:
        """A writer with the ``[archive]`` settings of ``config`` and its session record.

        ``session`` keys are added to the session message (``command`` and the whole
        ``config`` are always there).
        """
        a = config.archive
        return cls(
            target,
            session={**session, "command": command, "config": config.to_json()},
            rotate_mb=a.rotate_mb,
            chunk_kb=a.chunk_kb,
            compression=a.compression,
        )

    # ------------------------------------------------------------------ files

    def _open(self, file_index: int) -> McapFile:
        path, stream = self._files.create()
        library = f"gripwatch {self._session['versions']['gripwatch']} / {LIBRARY_IDENTIFIER}"
        try:
            opened = McapFile.start(
                path, stream, chunk_bytes=self._chunk_bytes, compression=self._compression,
                library=library,
            )
            session = {**self._session, "file_index": file_index}
            self._add(opened, TOPIC_SESSION, encode("session", session))
            self._sync(opened, fsync=True)
        except OSError as exc:  # a full disk: nothing is left of the new file
            self._files.give_back(path, stream)
            raise ArchiveError(path, f"cannot write: {exc.strerror}") from exc
        self.paths.append(path)
        return opened

    def _rotate(self) -> None:
        self._file.finish()
        self._file = self._open(len(self.paths) + 1)

    @property
    def failure(self) -> ArchiveError | None:
        """The failed write (a full disk) that stopped the current file, if any: every
        later write raises until :meth:`resume` succeeds."""
        return self._failure

    def resume(self) -> Path:
        """After a failed write, go on in the session's next file (``<stem>-<n>.mcap``,
        starting with the session message, as after a rotation); return its path.

        Raises
        ------
        ArchiveError
            when the new file cannot be written either; nothing is left of it, and the
            writer stays failed.
        """
        with self._lock:
            if self._closed:
                raise ArchiveError(self._file.path, "the archive writer is closed")
            if self._failure is None:
                return self._file.path
            self._abandon()
            self._file = self._open(len(self.paths) + 1)
            self._failure = None
            return self._file.path

    def _abandon(self) -> None:
        """Close the failed file as it is; one that holds nothing but its session message
        and is not the session's first is removed, and its name is the next one again: a
        disk that stays full would otherwise be left one such file per try. Safe to call
        again on a file already removed (a next file that could not be started leaves it
        the current one)."""
        failed = self._file
        failed.abandon()
        if failed.path not in self.paths or failed.path == self.paths[0]:
            return
        # what reached the disk past the last sync is what the failure lost (a torn
        # chunk), as the failure's note says: nothing after the session message is kept
        if failed.synced <= 1:
            self._files.give_back(failed.path, failed.stream)
            self.paths.remove(failed.path)

    # ------------------------------------------------------------------ writing

    def _add(self, opened: McapFile, topic: str, data: bytes) -> None:
        # log times increase within a session, even if the wall clock steps back: they
        # order a session's plans as they were made (gripwatch.replay)
        now = max(time.time_ns(), self._last_log_ns + 1)
        self._last_log_ns = now
        opened.add(topic, data, now)
        self._dirty = True

    def _sync(self, opened: McapFile, *, fsync: bool) -> None:
        opened.sync(fsync=fsync)
        self._dirty = False

    def _write(self, items: list[tuple[str, bytes]], *, durable: bool) -> None:
        with self._lock:
            if self._closed:
                raise ArchiveError(self._file.path, "the archive writer is closed")
            if self._failure is not None:
                raise ArchiveError(
                    self._file.path, f"writing failed earlier: {self._failure.problem}"
                )
            try:
                # rotate before writing, and only a file holding more than its session
                # message, so no file is left without data
                full = self._file.stream.tell() >= self._rotate_bytes
                if full and self._file.sequence > 1:
                    self._rotate()
                for topic, data in items:
                    self._add(self._file, topic, data)
                if durable:
                    self._sync(self._file, fsync=True)
            except OSError as exc:
                self._failure = ArchiveError(self._file.path, f"cannot write: {exc.strerror}")
                raise self._failure from exc
            except ArchiveError as exc:  # the next rotated file could not be created
                self._failure = exc
                raise

    def write_event(
        self,
        *,
        path: str,
        content_hash: str | None,
        size: int | None,
        kind: str,
        time_ns: int | None = None,
        dest_path: str | None = None,
        name: str | None = None,
        dest_name: str | None = None,
    ) -> None:
        """Archive one file event (kind: created, modified, unchanged, deleted, moved).

        ``time_ns`` defaults to now; ``dest_path`` is required for ``moved`` only;
        ``name`` and ``dest_name`` are the parts of ``path`` and ``dest_path``. The
        event reaches the file within ``flush_interval_s``, or with the next plan.
        """
        msg = event_message(
            path=path,
            content_hash=content_hash,
            size=size,
            kind=kind,
            time_ns=time.time_ns() if time_ns is None else time_ns,
            dest_path=dest_path,
            name=name,
            dest_name=dest_name,
        )
        self._write([(TOPIC_EVENTS, encode(f"write_event({path!r})", msg))], durable=False)

    def write_plan(
        self,
        result: Mapping[str, Any],
        *,
        path: str,
        name: str,
        content_hash: str,
        revision: int,
        saved_at_ns: int,
        result_json: bytes | None = None,
    ) -> None:
        """Archive one plan result on /gripwatch/plans and its drawing on /gripwatch/scene.

        Durable on return: both messages are in a closed chunk, written and fsync'ed.
        ``result_json``: the whole result as ``encode`` writes it, made elsewhere (a
        planning process); it is archived as given, and ``result`` (then perhaps a light
        copy, ``gripwatch.watch.payload``) only draws the scene.

        Raises
        ------
        ArchiveError
            for a bad argument, a result holding NaN or not in the result format, or a
            failed write.
        """
        msg = plan_message(
            result,
            path=path,
            name=name,
            content_hash=content_hash,
            revision=revision,
            saved_at_ns=saved_at_ns,
        )
        where = f"write_plan({path!r})"
        if result_json is None:
            data = encode(where, msg)
        else:  # "result" is the message's last key: the same bytes as encode(msg) gives
            head = encode(where, {k: v for k, v in msg.items() if k != "result"})
            data = b"".join((head[:-1], b',"result":', result_json, b"}"))
        try:
            scene = scene_update(
                msg["result"],
                name=name,
                revision=revision,
                saved_at_ns=saved_at_ns,
                content_hash=content_hash,
            ).SerializeToString()
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            raise ArchiveError(
                where,
                f"the result does not follow docs/result-format.md "
                f"(cannot draw it: {type(exc).__name__} {exc})",
            ) from exc
        self._write([(TOPIC_PLANS, data), (TOPIC_SCENE, scene)], durable=True)

    def write_error(
        self,
        *,
        path: str,
        stage: str,
        message: str,
        name: str | None = None,
        revision: int | None = None,
        saved_at_ns: int | None = None,
    ) -> None:
        """Archive a part that could not be planned; durable on return like a plan."""
        msg = error_message(
            path=path,
            stage=stage,
            message=message,
            name=name,
            revision=revision,
            saved_at_ns=saved_at_ns,
        )
        self._write([(TOPIC_ERRORS, encode(f"write_error({path!r})", msg))], durable=True)

    def _flush_loop(self, interval_s: float) -> None:
        while not self._stop.wait(interval_s):
            with self._lock:
                if self._closed or not self._dirty or self._failure is not None:
                    continue
                try:
                    self._sync(self._file, fsync=False)
                except OSError as exc:  # reported by the next write call
                    self._failure = ArchiveError(
                        self._file.path, f"cannot write: {exc.strerror}"
                    )

    # ------------------------------------------------------------------ closing

    def close(self) -> None:
        """Finish the current file (summary, index, footer) and stop; safe to call twice.

        Raises
        ------
        ArchiveError
            when the summary cannot be written (a full disk); the file is then left as a
            killed writer leaves it, every complete chunk readable front to back.
        """
        unfinished: ArchiveError | None = None
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._stop.set()
            if self._failure is not None:  # said when it happened; finishing would fail too
                self._abandon()
            else:
                unfinished = self._finish_last()
        self._flusher.join()
        if unfinished is not None:
            raise unfinished

    def _finish_last(self) -> ArchiveError | None:
        try:
            self._file.finish()
        except OSError as exc:
            self._file.abandon()
            self._failure = ArchiveError(self._file.path, f"cannot finish: {exc.strerror}")
            return self._failure
        return None

    def __enter__(self) -> ArchiveWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def session_id(self) -> str:
        """The random id shared by every file of this session."""
        return self._session_id
