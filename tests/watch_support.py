"""Helpers for the watcher tests: a real small planner for GeoJSON parts, a service run
in a thread, and an output that keeps what it receives."""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from gripwatch.watch.records import ErrorRecord, EventRecord, NoteRecord, Output, PlanRecord


def plan_with_delay(path: Path, data: bytes, config: Any) -> Any:
    """The real pipeline, after sleeping ``properties.sleep_s`` seconds when a GeoJSON part
    asks for it (a stand-in for a pathological part that takes too long), or ending the
    process with ``properties.exit_code`` (a crash in native code)."""
    from gripwatch.pipeline import plan_bytes

    try:
        props = json.loads(data).get("properties") or {}
    except (ValueError, AttributeError):
        props = {}
    if "exit_code" in props:
        os._exit(int(props["exit_code"]))
    time.sleep(float(props.get("sleep_s", 0.0)))
    return plan_bytes(path, data, config)


def square(side: float, *, tag: str = "", sleep_s: float = 0.0,
           exit_code: int | None = None) -> bytes:
    """A GeoJSON square of the given side (area side**2)."""
    ring = [[0, 0], [side, 0], [side, side], [0, side], [0, 0]]
    props: dict[str, Any] = {"tag": tag}
    if sleep_s:
        props["sleep_s"] = sleep_s
    if exit_code is not None:
        props["exit_code"] = exit_code
    return json.dumps({"type": "Feature", "properties": props,
                       "geometry": {"type": "Polygon", "coordinates": [ring]}}).encode()


class Collect(Output):
    """Keeps every record (thread-safe enough for one writer and polling readers)."""

    def __init__(self) -> None:
        self.events: list[EventRecord] = []
        self.plans: list[PlanRecord] = []
        self.errors: list[ErrorRecord] = []
        self.notes: list[NoteRecord] = []
        self.order: list[Any] = []  # every record, as the outputs got them
        self.closed = False
        self._cv = threading.Condition()

    def _add(self, bucket: list[Any], rec: Any) -> None:
        with self._cv:
            bucket.append(rec)
            self.order.append(rec)
            self._cv.notify_all()

    def event(self, rec: EventRecord) -> None:
        self._add(self.events, rec)

    def plan(self, rec: PlanRecord) -> None:
        self._add(self.plans, rec)

    def error(self, rec: ErrorRecord) -> None:
        self._add(self.errors, rec)

    def note(self, rec: NoteRecord) -> None:
        self._add(self.notes, rec)

    def close(self) -> None:
        self.closed = True

    def wait_for(self, predicate: Callable[[Collect], bool], timeout_s: float = 30.0) -> None:
        end = time.monotonic() + timeout_s
        with self._cv:
            while not predicate(self):
                left = end - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"condition not met in {timeout_s} s: "
                                       f"{len(self.plans)} plans, {len(self.errors)} errors, "
                                       f"{len(self.events)} events")
                self._cv.wait(left)


@contextmanager
def running(service: Any) -> Iterator[Any]:
    """Run ``service`` in a thread until the block ends; re-raise its failure."""
    failure: list[BaseException] = []

    def target() -> None:
        try:
            service.run()
        except BaseException as exc:  # handed to the test thread below
            failure.append(exc)
            service.ready.set()

    thread = threading.Thread(target=target, name="watch-service", daemon=True)
    thread.start()
    if not service.ready.wait(60):
        raise TimeoutError("the service did not start")
    if failure:
        raise failure[0]
    try:
        yield service
    finally:
        service.request_stop()
        thread.join(60)
        if failure:
            raise failure[0]


def write_atomic(path: Path, data: bytes) -> None:
    """Save like many CAD tools: write a temporary file, then rename it into place."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
