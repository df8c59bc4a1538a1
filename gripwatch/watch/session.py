"""One watcher session wired to its outputs: the MCAP archive, the rerun recording and
the terminal view. Used by ``gripwatch watch`` and ``gripwatch demo``."""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any, TextIO

from gripwatch.config import Config
from gripwatch.watch.live_view import LiveView
from gripwatch.watch.outputs import ArchiveOutput, RerunOutput
from gripwatch.watch.records import Output
from gripwatch.watch.service import WatchService
from gripwatch.watch.workers import PlanFn
from gripwatch.write_probe import make_folders

__all__ = ["Session", "StopSignals", "open_session", "stop_on_signals", "print_notes"]


@dataclass(slots=True)
class Session:
    """A service ready to run, and where its files go."""

    service: WatchService
    mcap_paths: list[Path]  # grows when the archive rotates
    rrd_path: Path | None
    notes: list[str] = field(default_factory=list)  # from the recording (viewer address...)
    recording: Any = None  # the gripwatch.sinks.Recording, for its file_error at the end

    def rrd_line(self) -> str:
        """Where the recording went, or why it stops short; "" without a file."""
        from gripwatch.sinks import rrd_hint

        if self.rrd_path is None:
            return ""
        error = None if self.recording is None else self.recording.file_error
        if error is not None:
            return f"recording: {self.rrd_path} stops short: {error.problem}"
        return f"recording: {self.rrd_path}; {rrd_hint(self.rrd_path)}"


def _make_folder(recordings: Path) -> None:
    """The recordings folder, made if missing; one line naming it when it cannot be."""
    from gripwatch.archive import ArchiveError

    if recordings.exists() and not recordings.is_dir():
        raise ArchiveError(recordings, "is a file, not a folder for recordings")
    try:
        make_folders(recordings)
    except OSError as exc:
        raise ArchiveError(recordings, f"cannot create folder: {exc.strerror}") from exc


def default_rrd(recordings: Path, started_at_ns: int) -> Path:
    """``gripwatch-<UTC stamp>-<pid>.rrd`` in ``recordings``, ``-2``, ``-3``... when taken:
    named as the session's archive files are, so two watchers started in the same second
    (a restart loop, a script starting several) never write one recording."""
    from gripwatch.archive.session_files import session_file_name

    first = (recordings / session_file_name(started_at_ns, os.getpid())).with_suffix(".rrd")
    candidate, n = first, 1
    while candidate.exists():
        n += 1
        candidate = first.with_name(f"{first.stem}-{n}.rrd")
    return candidate


@contextmanager
def open_session(
    folder: Path,
    config: Config,
    *,
    args: argparse.Namespace | None,
    recordings: Path,
    command: str,
    extra_outputs: Sequence[Output] = (),
    plan_fn: PlanFn | None = None,
    polling: bool | None = None,
    out: TextIO | None = None,
    live_tty: bool | None = None,
    live: bool = True,
    rrd_footer: bool = False,
    resumable: bool = True,
) -> Iterator[Session]:
    """Open the archive and the recording, build the service; close both at the end.

    ``args`` holds the rerun sink flags (``--rrd``, ``--spawn``, ``--serve``,
    ``--connect``); without ``--rrd`` the recording goes to :func:`default_rrd`.
    ``live_tty`` None: a redrawn table on a terminal, plain lines elsewhere; ``live``
    False: no terminal view at all.
    ``rrd_footer``: give the ``.rrd`` its chunk index, which rerun keeps in memory until
    the file is closed (some 0.18 MB per save); only for sessions known to be short.
    ``resumable`` False: the folder goes when the session ends, so a part left unplanned
    is not said to be planned at the next start.
    """
    from gripwatch.archive import ArchiveWriter
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording, SinkOptions

    _make_folder(recordings)
    started_at_ns = time.time_ns()
    options = SinkOptions.resolve(
        args,
        config.rerun,
        default_rrd=default_rrd(recordings, started_at_ns),
        source=config.source,
    )
    with ExitStack() as stack:
        writer = stack.enter_context(
            ArchiveWriter(
                recordings,
                session={
                    "config": config.to_json(),
                    "command": command,
                    "folder": str(Path(folder).resolve()),
                },
                rotate_mb=config.archive.rotate_mb,
                chunk_kb=config.archive.chunk_kb,
                compression=config.archive.compression,
                started_at_ns=started_at_ns,  # the stamp the recording's name has too
            )
        )
        recording = stack.enter_context(
            Recording(
                options,
                application_id="gripwatch",
                recording_name=f"gripwatch {command}",
                footer=rrd_footer,
            )
        )
        logger = PlanLogger(recording, top_n=config.rerun.top_n)
        # on stderr as the notes at the start: stdout carries one line per happening only
        rerun_output = RerunOutput(logger, notify=_print_note)
        outputs: list[Output] = [ArchiveOutput(writer, notify=_print_note), rerun_output]
        if live:
            outputs.append(LiveView(out, tty=live_tty))
        outputs.extend(extra_outputs)
        service = WatchService(
            folder,
            config,
            outputs=outputs,
            plan_fn=plan_fn,
            polling=polling,
            out=out,
            resumable=resumable,
        )
        yield Session(
            service,
            writer.paths,
            Path(options.rrd) if options.rrd else None,
            list(recording.notes),
            recording,
        )


class StopSignals:
    """SIGINT and SIGTERM as stop requests for a service, attached now or later.

    A signal that arrives before the service exists (while the archive and the
    recording are being opened) is kept and handed to it when it is attached, so a
    watcher stopped right after its start still ends cleanly, with status 0.
    """

    def __init__(self, on_signal: Callable[[], None] | None = None) -> None:
        self._service: WatchService | None = None
        self._pending = 0
        self._on_signal = on_signal

    def attach(self, service: WatchService) -> None:
        self._service = service
        for _ in range(self._pending):
            service.request_stop()
        self._pending = 0

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self._service is None:
            self._pending += 1
        else:
            self._service.request_stop()
        if self._on_signal is not None:
            self._on_signal()


@contextmanager
def stop_on_signals(
    service: WatchService | None = None, on_signal: Callable[[], None] | None = None
) -> Iterator[StopSignals]:
    """SIGINT and SIGTERM ask the service to stop (a second one cancels work in flight)
    and call ``on_signal``; without ``service``, attach one to what this yields.

    Only the main thread can install handlers; elsewhere this installs none.
    """
    stops = StopSignals(on_signal)
    if service is not None:
        stops.attach(service)
    if threading.current_thread() is not threading.main_thread():
        yield stops
        return
    previous: dict[signal.Signals, Any] = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, stops)
    try:
        yield stops
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def archive_files(paths: Sequence[Path]) -> tuple[str, str]:
    """The session's MCAP files for a person, and as one argument for ``gripwatch history``.

    A session whose archive rotated is ``x.mcap``, ``x-2.mcap``, ...: it is shown as its
    first and last file, and passed as ``x.mcap x-*.mcap``, so the suggested command reads
    the whole session rather than its last file (``x*.mcap`` would also take in the
    session of a longer pid started in the same second). Quoted for the shell.
    """
    if len(paths) == 1:
        return str(paths[0]), shlex.quote(str(paths[0]))
    first = paths[0]
    shown = f"{first} ... {paths[-1].name} ({len(paths)} files, one session)"
    stem = shlex.quote(str(first.with_suffix("")))
    return shown, f"{shlex.quote(str(first))} {stem}-*.mcap"


def _print_note(text: str) -> None:
    print_notes([text])


def print_notes(notes: Sequence[str], out: TextIO | None = None) -> None:
    """The recording's one-line notes (where the viewer is, a sink that was skipped), on
    stderr as ``plan`` prints them: stdout carries one line per happening only."""
    for note in notes:
        print(f"gripwatch: {note}", file=out if out is not None else sys.stderr, flush=True)
