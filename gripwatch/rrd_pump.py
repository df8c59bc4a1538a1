"""An ``.rrd`` file that gripwatch writes itself from rerun's stream, so that a failing
write is seen and never stalls the recording.

rerun's ``FileSink`` writes on a thread of its own. When one of its writes fails (a disk
that fills up), rerun logs an ``ERROR`` line, every later flush times out, and
disconnecting the recording, replacing its sinks, dropping it or the interpreter's own
exit then wait for ever (rerun-sdk 0.41). So rerun's file sink writes into a pipe, and a
thread of gripwatch drains the pipe into the file: rerun never sees a failing write, and
gripwatch sees the ``OSError``, names the file, and drops the rest of the stream.

The pipe is opened by rerun as ``/dev/fd/N`` (Linux and macOS). Where there is no
``/dev/fd``, or the target is not a regular file (``--rrd /dev/stdout`` into ``rerun -``),
rerun writes the path itself, as before.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
import stat
import struct
import termios
import threading
import time
from pathlib import Path

from gripwatch.errors import SinkError
from gripwatch.rerun_env import rr

__all__ = ["RrdPump", "pump_available"]

_SPLICE = getattr(os, "splice", None)  # Linux: pipe to file without a copy through Python
_PIPE_BYTES = 1 << 20  # Linux's default limit for an unprivileged pipe
_POLL_S = 0.0005  # s between looks at the pipe while a flush waits for it to empty


def pump_available(path: Path) -> bool:
    """Whether ``path`` can be written through a pump: ``/dev/fd`` exists and the path is
    a regular file or does not exist yet."""
    if not Path("/dev/fd").is_dir():
        return False
    try:
        return stat.S_ISREG(path.stat().st_mode)
    except FileNotFoundError:
        return True
    except OSError:
        return False


class RrdPump:
    """A pipe that rerun's file sink writes into, drained into ``path`` by a thread.

    Use: ``sink()`` for ``RecordingStream.set_sinks``, ``release()`` once rerun holds the
    pipe, ``drain()`` after each flush, ``close()`` after the recording is disconnected.
    ``error`` is the first failed write, as a :class:`SinkError` naming ``option`` and
    the path; the bytes after it are read and dropped, so rerun's side never blocks.
    """

    def __init__(self, path: Path, *, option: str) -> None:
        self.path = path
        self.option = option
        self.error: SinkError | None = None
        try:
            self._file = open(path, "wb", buffering=0)  # noqa: SIM115 - closed by the thread
        except OSError as exc:
            raise SinkError(option, str(path), f"cannot be written: {exc.strerror}") from exc
        self._read_fd, self._write_fd = os.pipe()
        set_size = getattr(fcntl, "F_SETPIPE_SZ", None)
        if set_size is not None:
            with contextlib.suppress(OSError):  # a lower system limit: the default size
                fcntl.fcntl(self._write_fd, set_size, _PIPE_BYTES)
        self._lock = threading.Lock()  # held while bytes read from the pipe are written
        self._done = False  # the thread has ended: file and pipe closed
        self._thread = threading.Thread(target=self._run, name="gripwatch-rrd", daemon=True)
        self._thread.start()

    def sink(self, *, footer: bool) -> rr.FileSink:
        """rerun's file sink on the pipe (rerun opens its own descriptor of it)."""
        return rr.FileSink(f"/dev/fd/{self._write_fd}", write_footer=footer)

    def release(self) -> None:
        """Close gripwatch's end for writing: the file ends when rerun closes its end."""
        if self._write_fd >= 0:
            os.close(self._write_fd)
            self._write_fd = -1

    def drain(self, timeout_s: float) -> None:
        """Wait until every byte rerun has written is in the file (or dropped after an
        error), at most ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while True:
            with self._lock:  # the pipe is empty and nothing read from it is unwritten
                if self._done or self._pending() == 0:
                    return
            if time.monotonic() > deadline:
                return
            time.sleep(_POLL_S)

    def close(self, timeout_s: float) -> None:
        """After rerun closed its end: wait up to ``timeout_s`` for the rest to be written.
        The thread closes the file and the pipe when rerun's end is closed, so nothing
        leaks even when that comes later."""
        self.release()
        self._thread.join(timeout_s)

    def _pending(self) -> int:
        raw = fcntl.ioctl(self._read_fd, termios.FIONREAD, b"\0\0\0\0")
        return int(struct.unpack("i", raw)[0])

    def _run(self) -> None:
        try:
            self._pump()
        except BaseException as exc:  # nobody reading the pipe would stall rerun for ever
            self._fail(f"cannot be written: {type(exc).__name__}: {exc}")
            self._discard()
        finally:
            with self._lock:
                self._done = True
                with contextlib.suppress(OSError):
                    self._file.close()
                with contextlib.suppress(OSError):
                    os.close(self._read_fd)

    def _pump(self) -> None:
        poller = select.poll()  # not select(): it refuses descriptors past 1023
        poller.register(self._read_fd, select.POLLIN)
        while True:
            poller.poll()
            with self._lock:
                pending = self._pending()
                if pending == 0:  # readable with nothing in it: rerun closed its end
                    return
                if self.error is not None:
                    os.read(self._read_fd, pending)  # dropped: rerun must never block
                    continue
                try:
                    self._move(pending)
                except OSError as exc:
                    self._fail(f"cannot be written: {exc.strerror}")

    def _fail(self, problem: str) -> None:
        if self.error is None:
            self.error = SinkError(self.option, str(self.path), problem)
        with contextlib.suppress(OSError):
            self._file.close()

    def _discard(self) -> None:
        """Read the rest of the stream and drop it, until rerun closes its end."""
        with contextlib.suppress(OSError):
            while os.read(self._read_fd, 1 << 16):
                pass

    def _move(self, count: int) -> None:
        """``count`` bytes from the pipe into the file; in the kernel where it can."""
        if _SPLICE is not None:
            while count > 0:
                count -= _SPLICE(self._read_fd, self._file.fileno(), count)
            return
        view = memoryview(os.read(self._read_fd, count))
        while view:
            view = view[self._file.write(view) :]
