"""A web viewer bound to one interface: rerun's own CLI in ``--serve-web`` mode, as a child.

The SDK's in-process web server listens on every interface and has no bind option, so
``--serve`` runs the bundled ``rerun`` executable with ``--bind HOST`` instead: it hosts the
web viewer on ``HOST:PORT`` and a gRPC proxy on a free port of the same host, and the
recording streams to that proxy. The child lives exactly as long as its :class:`Recording`.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from pathlib import Path
from types import FrameType
from typing import IO, Any
from urllib.parse import quote

__all__ = ["WebViewerServer", "free_port", "port_open", "rerun_executable", "wait_until_stopped"]

_START_TIMEOUT_S = 15.0  # s: the CLI is up in well under a second; a slow disk may take longer
_STOP_TIMEOUT_S = 5.0  # s: after this the child is killed
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
# The child ignores Ctrl-C (the terminal sends it to the whole process group): gripwatch
# disconnects the recording first and then stops the child; a child killed by the same
# Ctrl-C would leave the SDK logging transport errors. An ignored signal stays ignored
# across exec, and rerun keeps it so; the child still ends with the terminal (SIGHUP).
_IGNORING_CTRL_C = ["/bin/sh", "-c", 'trap "" INT; exec "$@"', "sh"] if os.name == "posix" else []


def rerun_executable() -> Path:
    """The ``rerun`` binary shipped with rerun-sdk (``$RERUN_CLI_PATH`` overrides it)."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return Path(override)
    import rerun_cli  # type: ignore[import-untyped]

    base = Path(rerun_cli.__file__).parent
    if sys.platform == "darwin":
        bundled = base / "Rerun.app" / "Contents" / "MacOS" / "Rerun"
        if bundled.exists():
            return bundled
    return base / ("rerun.exe" if sys.platform.startswith("win") else "rerun")


def port_open(host: str, port: int, timeout_s: float) -> bool:
    """Whether something accepts TCP connections at ``host:port``."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


def free_port(host: str) -> int:
    """A port the OS reports free on ``host`` (another process could still take it first)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _url_host(host: str) -> str:
    if host in ("0.0.0.0", "::"):
        return "localhost"  # listening everywhere; this machine reaches it as localhost
    return f"[{host}]" if ":" in host else host


def _terminate(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()


def wait_until_stopped(announcement: str) -> None:
    """Print ``announcement`` to stderr, then block until Ctrl-C or SIGTERM.

    Returning normally lets the caller disconnect the recording and then stop the served
    viewer, which ignores Ctrl-C; dying on SIGTERM would leave the viewer running. The
    handlers are in place before the announcement, so a signal sent on reading it is seen.
    """
    stop = threading.Event()

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous: dict[signal.Signals, Any] = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, handler)
        print(announcement, file=sys.stderr, flush=True)
        while not stop.wait(1.0):
            pass
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


class WebViewerServer:
    """The ``rerun --serve-web`` child: web viewer on ``host:web_port``, gRPC proxy beside it."""

    def __init__(self, *, host: str, web_port: int) -> None:
        self.host = host
        self.web_port = web_port
        self.grpc_port = 0
        self._proc: subprocess.Popen[bytes] | None = None
        self._stderr: IO[bytes] | None = None
        self._finalizer: weakref.finalize[[subprocess.Popen[bytes]], WebViewerServer] | None = None

    @property
    def pid(self) -> int | None:
        """The child's process id while it runs."""
        return self._proc.pid if self._proc is not None else None

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{_url_host(self.host)}:{self.grpc_port}/proxy"

    @property
    def viewer_url(self) -> str:
        return f"http://{_url_host(self.host)}:{self.web_port}/?url={quote(self.grpc_url, safe='')}"

    def start(self) -> str:
        """Start the child and wait until both ports listen; returns "" or the problem."""
        if port_open(self.host, self.web_port, 0.2):
            return f"port {self.web_port} on {self.host} is already in use"
        exe = rerun_executable()
        if not exe.exists():
            return f"the rerun executable is missing at {exe}"
        try:
            self.grpc_port = free_port(self.host)
        except OSError as exc:
            return f"cannot bind {self.host}: {exc.strerror}"
        # Kept open for the child's lifetime (closed in stop()), so no `with` here.
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115
        cmd = [
            *_IGNORING_CTRL_C,
            str(exe),
            "--serve-web",
            "--bind",
            self.host,
            "--port",
            str(self.grpc_port),
            "--web-viewer-port",
            str(self.web_port),
        ]
        env = {**os.environ, "RERUN_APP_ONLY": "true"}
        try:
            self._proc = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=self._stderr,
                env=env,
            )
        except OSError as exc:
            return f"cannot run {exe}: {exc.strerror}"
        # Should the owner never call stop(), the child still ends with this process.
        self._finalizer = weakref.finalize(self, _terminate, self._proc)
        deadline = time.monotonic() + _START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                problem = f"rerun exited with status {self._proc.returncode}: {self._last_error()}"
                self.stop()
                return problem
            if port_open(self.host, self.grpc_port, 0.2) and port_open(
                self.host, self.web_port, 0.2
            ):
                return ""
            time.sleep(0.05)
        self.stop()
        return f"rerun did not listen within {_START_TIMEOUT_S:.0f} s"

    def _last_error(self) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        text = _ANSI.sub("", self._stderr.read().decode("utf-8", "replace"))
        lines = [ln for ln in text.splitlines() if ln.strip()]
        return lines[-1].strip() if lines else "no message"

    def stop(self) -> None:
        """Terminate the child (kill it if it does not exit within a few seconds)."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        self._proc = None
        if self._finalizer is not None:
            self._finalizer.detach()
            self._finalizer = None
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
