"""A plan on several threads: the same plan, bit for bit, whatever the thread count; the
chunk layout by hand; an error in one chunk stops the chunks not yet started."""

from __future__ import annotations

import importlib
import json
import os
import threading
import time

import pytest
from shapely.geometry import Polygon
from test_planner_chunks import LAYOUT_CASES

import planner
from gripwatch.bench import shapes
from planner import chunks
from planner.chunks import chunk_bounds, map_chunks, resolve_threads, usable_cpus

plan_module = importlib.import_module("planner.plan")  # the module, not the function


@pytest.mark.parametrize("shape, mode", [*LAYOUT_CASES, (shapes.random_polygon(48), "squeeze")])
def test_any_thread_count_gives_the_same_plan(shape: Polygon, mode: str,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0, mode=mode)
    one = json.dumps(planner.plan(shape, params=params, threads=1).to_json())
    # small chunks, so that every thread gets several and they finish out of order
    monkeypatch.setattr(chunks, "MIN_ENTRIES_PER_THREAD", 5)
    monkeypatch.setattr(plan_module, "ENTRIES_PER_CHUNK", 23)
    for threads in (2, 3, 7):
        many = json.dumps(planner.plan(shape, params=params, threads=threads).to_json())
        assert many == one, f"{threads} threads"


def test_a_large_plan_is_cut_into_one_chunk_per_thread_and_stays_the_same() -> None:
    # gear(200): some 19,000 entries, above two threads' minimum, below a chunk's maximum
    shape = shapes.gear(200)
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0)
    one = planner.plan(shape, params=params, threads=1)
    n_entries = len(one.pairs)
    assert 2 * chunks.MIN_ENTRIES_PER_THREAD <= n_entries <= plan_module.ENTRIES_PER_CHUNK
    half = -(-n_entries // 2)
    assert chunk_bounds(n_entries, 2, plan_module.ENTRIES_PER_CHUNK) == [
        (0, half), (half, n_entries)]
    two = planner.plan(shape, params=params, threads=2)
    assert json.dumps(two.to_json()) == json.dumps(one.to_json())


def test_chunk_bounds_by_hand() -> None:
    assert chunk_bounds(0, 2, 50_000) == []
    # one thread: chunks of the maximum size, the last one shorter
    assert chunk_bounds(120_000, 1, 50_000) == [(0, 50_000), (50_000, 100_000),
                                                (100_000, 120_000)]
    assert chunk_bounds(30, 1, 7) == [(0, 7), (7, 14), (14, 21), (21, 28), (28, 30)]
    # too few entries for two threads' minimum: one chunk
    few = 2 * chunks.MIN_ENTRIES_PER_THREAD - 1
    assert chunk_bounds(few, 2, 50_000) == [(0, few)]
    assert chunk_bounds(few + 1, 2, 50_000) == [(0, few // 2 + 1), (few // 2 + 1, few + 1)]
    # one chunk per thread, or chunks of the maximum size where they are more
    assert chunk_bounds(100_000, 8, 50_000) == [(k * 12_500, (k + 1) * 12_500) for k in range(8)]
    assert chunk_bounds(1_000_000, 8, 50_000) == [(k * 50_000, (k + 1) * 50_000)
                                                  for k in range(20)]


def test_chunks_come_back_in_order_and_an_error_drops_the_chunks_not_started() -> None:
    bounds = [(i, i + 1) for i in range(200)]

    def slow(start: int, stop: int) -> tuple[int, int, int]:
        time.sleep(0.001)  # long enough that the pool starts a second thread
        return start, stop, threading.get_ident()

    done = map_chunks(slow, bounds, 3)
    assert [(s, e) for s, e, _ in done] == bounds
    assert len({t for *_, t in done}) > 1  # more than one thread did the work

    started: list[int] = []

    def solve(start: int, stop: int) -> int:
        started.append(start)
        if start == 0:
            raise ValueError("chunk 0")
        time.sleep(0.002)
        return start

    with pytest.raises(ValueError, match="chunk 0"):
        map_chunks(solve, bounds, 2)
    assert 0 in started and len(started) < 50


def test_thread_counts_are_checked() -> None:
    assert resolve_threads(None) == min(usable_cpus(), chunks.DEFAULT_MAX_THREADS)
    if hasattr(os, "sched_getaffinity"):
        assert usable_cpus() == len(os.sched_getaffinity(0))
    assert resolve_threads(3) == 3
    square = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)])
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(planner.InvalidParameterError, match="threads"):
            planner.plan(square, threads=bad)  # type: ignore[arg-type]
