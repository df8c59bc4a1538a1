"""Ctrl-C while a command loads: kept until it has loaded, then an interrupt as usual.

Loading a command takes a second or two (numpy, shapely, the planner, rerun). A Ctrl-C
in that time printed a traceback of whichever import it interrupted; inside a compiled
module's import, numpy even prints the interrupt itself and the import fails as an
``ImportError`` that no ``except KeyboardInterrupt`` sees. So the entry point defers
SIGINT while it loads (:func:`defer`), and the command line raises it once the command's
modules are in (:func:`resume`): the command then ends with status 130, as on a Ctrl-C
during it. A second Ctrl-C while loading interrupts at once, so a load that hangs can
still be stopped.
"""

from __future__ import annotations

import signal
from types import FrameType

__all__ = ["defer", "resume"]

_pending: list[int] = []
_deferring: list[bool] = []


def _note(signum: int, frame: FrameType | None) -> None:
    if _pending:  # pressed again: a load that hangs must still be stoppable
        signal.signal(signal.SIGINT, signal.default_int_handler)
        _deferring.clear()
        raise KeyboardInterrupt
    _pending.append(signum)


def defer() -> None:
    """Keep SIGINT from here on, unless someone else already handles it."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _note)
        _deferring.append(True)


def resume() -> None:
    """Handle SIGINT as Python does again; raise the Ctrl-C that came while deferred.

    Raises
    ------
    KeyboardInterrupt
        when one came.
    """
    if not _deferring:
        return
    _deferring.clear()
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if _pending:
        _pending.clear()
        raise KeyboardInterrupt
