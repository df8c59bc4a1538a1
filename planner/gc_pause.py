"""Pausing Python's cyclic garbage collector while a plan builds many small objects.

A plan of a finely tessellated slice makes some 10^5 short-lived small objects, and its
JSON some 10^6 dicts and lists, none of them in reference cycles. The cyclic collector,
started after every few hundred new containers, walks the ever larger set of live ones
again and again: for a 600-vertex slice it took two thirds of the time of writing the
JSON. Reference counting frees everything as before during the pause; only reference
cycles (a plan makes none) would wait for the collector's next run after it.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["collector_paused"]


@contextmanager
def collector_paused() -> Iterator[None]:
    """Disable the cyclic collector for the block (or, as a decorator, the call) and
    enable it again after, unless it was disabled before (by the caller, or by another
    thread's pause, which then enables it when it ends)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
