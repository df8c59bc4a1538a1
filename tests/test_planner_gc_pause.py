"""The cyclic collector is paused during a plan and its JSON, and left as it was found."""

from __future__ import annotations

import gc

import pytest
from shapely.geometry import Point, box

import planner
from planner.gc_pause import collector_paused


def test_a_plan_pauses_the_collector_and_enables_it_again() -> None:
    seen: list[bool] = []

    @collector_paused()
    def inside() -> None:
        seen.append(gc.isenabled())

    assert gc.isenabled()
    inside()
    res = planner.plan(box(0, 0, 40, 20))
    assert res.to_json()["counts"]["grips"] >= 1
    assert seen == [False]
    assert gc.isenabled()


def test_a_collector_the_caller_disabled_stays_disabled() -> None:
    gc.disable()
    try:
        planner.plan(box(0, 0, 40, 20)).to_json()
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_the_collector_is_enabled_again_after_an_error() -> None:
    with pytest.raises(planner.InvalidGeometryError):
        planner.plan(box(0, 0, 0, 20))
    assert gc.isenabled()


def test_no_collection_runs_while_a_plan_builds_its_objects() -> None:
    """A tube's plan and its JSON make many times more containers than the collector's
    threshold; paused, it runs once at the end of each (the count it kept meanwhile)."""
    tube = Point(0, 0).buffer(20.0, quad_segs=16).difference(Point(0, 0).buffer(12.0))
    starts: list[int] = []

    def count(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            starts.append(info["generation"])

    gc.collect()
    gc.callbacks.append(count)
    try:
        planner.plan(tube, params=planner.PlanParams(mode="both")).to_json()
        during = len(starts)
        [[i] for i in range(100_000)]  # the same work outside a plan does start it
        after = len(starts) - during
    finally:
        gc.callbacks.remove(count)
    assert during <= 2
    assert after > 2
