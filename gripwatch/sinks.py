"""Where a rerun recording goes: a file, a spawned viewer, a served web viewer, a running viewer.

One :class:`Recording` per ``plan`` call, per watcher session and per replay, with the
sinks its :class:`~gripwatch.sink_options.SinkOptions` name. A sink that cannot start (no
display for ``--spawn``, nobody listening at ``--connect``, a port in use for ``--serve``)
becomes a one-line note in ``Recording.notes`` and the others keep working; a value that
cannot mean anything (a port of ``99999``, an unwritable folder) is a :class:`SinkError`.
"""

from __future__ import annotations

import os
import shlex
import sys
import threading
import uuid
from pathlib import Path
from types import TracebackType
from urllib.parse import urlsplit

from gripwatch.blueprint import MAX_TABS, default_blueprint
from gripwatch.errors import GripwatchError, SinkError
from gripwatch.rerun_env import rr
from gripwatch.rrd_pump import RrdPump, pump_available
from gripwatch.rrd_target import check_rrd_target
from gripwatch.sink_options import SinkOptions, add_sink_arguments, connect_url, parse_serve
from gripwatch.webviewer import WebViewerServer, port_open, rerun_executable

# SinkOptions and its parsers are named from here too, beside the Recording that opens
# the sinks: the commands and docs/rerun.md import both from gripwatch.sinks
__all__ = [
    "SPAWN_PORT",
    "Recording",
    "RecordingClosedError",
    "SinkError",
    "SinkOptions",
    "add_sink_arguments",
    "connect_url",
    "display_available",
    "parse_serve",
    "rrd_hint",
]

SPAWN_PORT = 9876  # rerun's own default: a viewer already running there is reused
_FLUSH_TIMEOUT_S = 5.0  # s: a viewer that stopped answering must not stall the watcher
_PROBE_TIMEOUT_S = 0.5  # s: is anything listening at --connect?


def display_available() -> bool:
    """Whether a native viewer window can open: always on macOS/Windows, else $DISPLAY/Wayland."""
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rrd_hint(path: str | Path) -> str:
    """How to open a recording file: rerun's viewer needs a display, which this machine may
    lack (a recording written on a server is opened on a workstation)."""
    where = "" if display_available() else " (on a machine with a display)"
    return f"open it with: rerun {shlex.quote(str(path))}{where}"


class RecordingClosedError(GripwatchError):
    """Logging into a recording after ``close()``: the data would go nowhere."""

    def __init__(self, recording_id: str) -> None:
        self.recording_id = recording_id
        super().__init__(f"rerun recording {recording_id}: already closed, nothing was logged")


class Recording:
    """One rerun recording and its sinks; a context manager (``close`` on exit).

    Attributes
    ----------
    rec : rr.RecordingStream
        a non-global stream: log with ``recording.rec.log(...)``.
    notes : list[str]
        one-line messages for the user (where the viewer is, which sink was skipped).
    viewer_url : str
        the web viewer's address with ``--serve`` ("" otherwise).
    live : bool
        whether any sink listens (False when the only ones asked for were skipped).

    ``footer`` False: the ``.rrd`` file gets no footer (the chunk index rerun keeps in
    memory until the file is closed), for sessions that log without end; the file is a
    valid recording all the same, and ``rerun rrd optimize`` adds an index.

    Raises
    ------
    SinkError
        when the ``--rrd`` folder cannot be created or written, or ``serve``/``connect``
        cannot be parsed.
    """

    def __init__(
        self,
        options: SinkOptions,
        *,
        application_id: str = "gripwatch",
        recording_name: str | None = None,
        footer: bool = True,
    ) -> None:
        self.options = options
        self.notes: list[str] = []
        self.viewer_url = ""
        self._lock = threading.RLock()
        self._closed = False
        self._parts: list[str] = []
        self._server: WebViewerServer | None = None
        self._noted: set[str] = set()
        self.rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
        if recording_name:
            self.rec.send_recording_name(recording_name)
        # Every value is checked before a process is started or a file is opened.
        connect = connect_url(options.connect) if options.connect else ""
        serve = parse_serve(options.serve) if options.serve else None
        self._pump: RrdPump | None = None
        file_sink = self._file_sink(Path(options.rrd), footer) if options.rrd else None
        try:
            sinks = self._open_sinks(file_sink, connect, serve)
            self.live = bool(sinks)
            if sinks:
                try:
                    self.rec.set_sinks(*sinks, default_blueprint=default_blueprint(()))
                except RuntimeError as exc:  # without a pump, a full disk shows only here
                    if file_sink is None:
                        raise
                    raise SinkError(
                        options.rrd_named, options.rrd, f"cannot be written: {exc}"
                    ) from exc
            else:
                # Nothing listens: drop data rather than buffer a whole session in memory.
                self.rec.set_sinks()
        except BaseException:
            self._stop_server()
            if self._pump is not None:
                self._pump.close(timeout_s=0.0)
            raise
        if self._pump is not None:
            self._pump.release()

    def _file_sink(self, path: Path, footer: bool) -> rr.FileSink:
        option = self.options.rrd_named
        check_rrd_target(path, option=option)
        if pump_available(path):
            self._pump = RrdPump(path, option=option)
            return self._pump.sink(footer=footer)
        # The footer (an index of every chunk, for random access) is kept in memory until
        # the file is closed, some 6 kB per chunk: a watcher logging ~27 chunks per plan
        # grew by 0.18 MB per save with it.
        try:
            return rr.FileSink(path, write_footer=footer)
        except RuntimeError as exc:  # what rerun raises when it cannot create the file
            raise SinkError(option, str(path), f"cannot be written: {exc}") from exc

    def _open_sinks(
        self, file_sink: rr.FileSink | None, connect: str, serve: tuple[str, int] | None
    ) -> list[rr.FileSink | rr.GrpcSink]:
        sinks: list[rr.FileSink | rr.GrpcSink] = [file_sink] if file_sink is not None else []
        if connect:
            url = connect
            parts = urlsplit(url)
            default_port = 80 if parts.scheme == "rerun+http" else 443
            if port_open(parts.hostname or "", parts.port or default_port, _PROBE_TIMEOUT_S):
                sinks.append(rr.GrpcSink(url))
            else:
                self.notes.append(f"--connect {url}: no viewer is listening there; not connected")
        if self.options.spawn:
            sink = self._spawn()
            if sink is not None:
                sinks.append(sink)
        if serve is not None:
            host, port = serve
            self._server = WebViewerServer(host=host, web_port=port)
            problem = self._server.start()
            if problem:
                self.notes.append(f"--serve {self.options.serve}: {problem}; not serving")
                self._server = None
            else:
                self.viewer_url = self._server.viewer_url
                sinks.append(rr.GrpcSink(self._server.grpc_url))
                self.notes.append(f"web viewer at {self.viewer_url}")
        return sinks

    def _spawn(self) -> rr.GrpcSink | None:
        if not display_available():
            self.notes.append(
                "no display ($DISPLAY and $WAYLAND_DISPLAY unset): --spawn ignored; "
                "use --serve PORT or --rrd FILE"
            )
            return None
        try:
            # The bundled executable: `rerun` need not be on PATH when the venv is not active.
            rr.spawn(
                port=SPAWN_PORT,
                connect=False,
                recording=self.rec,
                executable_path=str(rerun_executable()),
            )
        except (RuntimeError, OSError) as exc:
            text = str(exc).strip()
            first_line = text.splitlines()[0] if text else type(exc).__name__
            self.notes.append(f"--spawn: the viewer did not start ({first_line}); --spawn ignored")
            return None
        return rr.GrpcSink(f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy")

    def show_part(self, part: str) -> None:
        """Make sure the viewer layout has a tab for ``part`` (a sanitized entity name)."""
        with self._lock:
            if part in self._parts or self._closed:
                return
            self._parts.append(part)
            # A tab per part up to MAX_TABS; past that one screen over the whole tree, sent
            # once: re-sending a layout that grows with every part costs time and memory
            # quadratic in the number of parts of a long watcher session.
            if len(self._parts) > MAX_TABS + 1:
                return
            layout = default_blueprint(() if len(self._parts) > MAX_TABS else tuple(self._parts))
            self.rec.send_blueprint(layout, make_active=True, make_default=True)

    @property
    def parts(self) -> tuple[str, ...]:
        """The parts (sanitized names) logged so far, in order of first appearance."""
        return tuple(self._parts)

    @property
    def closed(self) -> bool:
        return self._closed

    def check_open(self) -> None:
        """Raise :class:`RecordingClosedError` after :meth:`close`."""
        if self._closed:
            raise RecordingClosedError(self.rec.get_recording_id())

    @property
    def web_viewer(self) -> WebViewerServer | None:
        """The ``--serve`` web viewer while it runs (None without one or after close)."""
        return self._server

    def flush(self) -> None:
        """Push everything logged so far to every sink (files: to the OS).

        A viewer that stopped answering becomes one note (once per problem), not an error.
        """
        with self._lock:
            if self._closed:
                return
            try:
                self.rec.flush(timeout_sec=_FLUSH_TIMEOUT_S)
            except RuntimeError as exc:
                self._note_once(f"rerun: {exc}")
            if self._pump is not None:
                self._pump.drain(_FLUSH_TIMEOUT_S)

    @property
    def file_error(self) -> SinkError | None:
        """The ``.rrd`` file's failed write (a full disk), if any; nothing after it was
        written, and the recording goes on without the file. Known after each flush and
        after close; not one of ``notes``, the command decides what it means."""
        return self._pump.error if self._pump is not None else None

    def _note_once(self, text: str) -> None:
        if text not in self._noted:
            self._noted.add(text)
            self.notes.append(text)

    def close(self) -> None:
        """Flush, disconnect every sink (a file gets its footer) and stop a served viewer."""
        with self._lock:
            if self._closed:
                return
            self.flush()
            self._closed = True
            self.rec.disconnect()  # a file gets its footer, into the pump's pipe
            if self._pump is not None:
                self._pump.close(timeout_s=_FLUSH_TIMEOUT_S)
            self._stop_server()

    def _stop_server(self) -> None:
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> Recording:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

