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
# entries being solved at once, over all threads: bounds a plan's working memory however
# many threads it has (two threads at 50,000 entries each: 770 MB at 4096 vertices)
ENTRIES_IN_FLIGHT = 100_000


def usable_cpus() -> int:
    """The CPU cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def resolve_threads(threads: int | None) -> int:
    """``threads`` checked, or one per usable core when None."""
    if threads is None:
        return usable_cpus()
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise InvalidParameterError("threads", threads, "must be a whole number >= 1")
    return threads


def chunk_bounds(n_entries: int, threads: int, max_entries: int) -> list[tuple[int, int]]:
    """``[start, stop)`` of each chunk, at most ``max_entries`` each: one chunk per thread
    while they are small, as many threads as get ``MIN_ENTRIES_PER_THREAD`` entries."""
    if n_entries <= 0:
        return []
    used = min(threads, max(1, n_entries // MIN_ENTRIES_PER_THREAD))
    size = min(max_entries, -(-n_entries // used), max(1, ENTRIES_IN_FLIGHT // used))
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
