"""Standard output that fails in one line: ``gripwatch plan x.stl --json > out.json`` on a
full disk.

A write to stdout that fails (not a reader gone away: that is ``BrokenPipeError``, handled
by the commands) is said at once in one line on stderr and kept as :class:`StdoutError`,
and stdout then points at the null device: the command goes on and still writes the
files it was asked for (as when the reader of a pipe goes away), the interpreter's last
flush prints no second error, and the CLI ends with status 2.
"""

from __future__ import annotations

import contextlib
import os
import sys
from typing import Any, TextIO

from gripwatch.errors import GripwatchError

__all__ = ["GuardedStdout", "StdoutError", "stdout_to_null"]


def stdout_to_null(stream: TextIO | None = None) -> None:
    """Point standard output's descriptor at the null device: what is written or still
    buffered goes nowhere, and the interpreter's last flush cannot fail."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, (stream if stream is not None else sys.stdout).fileno())
        os.close(null)


class StdoutError(GripwatchError):
    """Standard output could not be written (a full disk, a device error)."""

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(f"standard output: cannot be written: {problem}")


class GuardedStdout:
    """``sys.stdout`` while a command runs: where the stream's ``write`` or ``flush``
    raises OSError, the first error is kept in ``error`` and the output dropped;
    everything else is the stream's own."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.error: StdoutError | None = None

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            self._fail(exc)
            return len(text)

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        if self.error is None:
            self.error = StdoutError(exc.strerror or type(exc).__name__)
            # said at once: a watcher goes on for hours after its first line
            with contextlib.suppress(OSError, ValueError, AttributeError):
                print(f"gripwatch: {self.error}", file=sys.stderr, flush=True)
        stdout_to_null(self.stream)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)
