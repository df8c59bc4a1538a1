"""How a plan's (pair, mode) entries are cut into chunks, and the chunks solved on threads.

Every entry's answer depends on its own pair alone, so the chunks are independent and any
layout gives the same plan, bit for bit; the layout only trades memory against speed.
Threads pay because most of a large chunk's time is spent inside numpy's array loops,
which release the interpreter lock; the Python between them does not, which is why small
plans stay on one thread.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from planner.errors import InvalidParameterError

__all__ = ["chunk_bounds", "map_chunks", "resolve_threads", "usable_cpus"]

T = TypeVar("T")

# a chunk handed to a thread is at least this big: below it the Python between the array
# loops, which holds the interpreter lock, outweighs them (a 128-vertex star's 8,900
# entries took 20 % longer on two threads than on one; its 17,800 in both modes, 15 % less)
MIN_ENTRIES_PER_THREAD = 8_000
# the default thread count is one per core up to this many. Each thread has a working
# set of its own, set by the jaw test's cells per array operation rather than by its
# chunk's size: some 250-300 MB at 2048 to 4096 vertices. Two threads keep a 4096-vertex
# plan under 1 GB (peak 800 to 940 MB, against 600 to 680 on one thread); more were not
# measured (on two cores, one thread to two: 1.3 to 1.8 times as fast from 593 vertices)
DEFAULT_MAX_THREADS = 2


def usable_cpus() -> int:
    """The CPU cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def resolve_threads(threads: int | None) -> int:
    """``threads`` checked, or when None one per usable core, at most
    ``DEFAULT_MAX_THREADS``."""
    if threads is None:
        return min(usable_cpus(), DEFAULT_MAX_THREADS)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise InvalidParameterError("threads", threads, "must be a whole number >= 1")
    return threads


def chunk_bounds(n_entries: int, threads: int, max_entries: int) -> list[tuple[int, int]]:
    """``[start, stop)`` of each chunk, at most ``max_entries`` each: one chunk per thread
    while they are small, as many threads as get ``MIN_ENTRIES_PER_THREAD`` entries."""
    if n_entries <= 0:
        return []
    used = min(threads, max(1, n_entries // MIN_ENTRIES_PER_THREAD))
    size = min(max_entries, -(-n_entries // used))
    return [(s, min(n_entries, s + size)) for s in range(0, n_entries, size)]


def map_chunks(
    solve: Callable[[int, int], T], bounds: Sequence[tuple[int, int]], threads: int
) -> list[T]:
    """``solve(start, stop)`` of every chunk, in the order of ``bounds``."""
    if threads == 1 or len(bounds) < 2:
        return [solve(start, stop) for start, stop in bounds]
    pool = ThreadPoolExecutor(min(threads, len(bounds)), thread_name_prefix="planner")
    try:
        futures = [pool.submit(solve, start, stop) for start, stop in bounds]
        return [f.result() for f in futures]
    finally:
        # on an error or an interrupt, the chunks not yet started are dropped rather than
        # solved for nothing; the running ones finish (a thread cannot be stopped)
        pool.shutdown(wait=True, cancel_futures=True)
