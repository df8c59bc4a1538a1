"""A plan result as the watcher receives it from a planning process: the archive's bytes
of the whole result and a light copy for the views, which must show exactly what the
whole result shows."""

from __future__ import annotations

import dataclasses
import io
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from archive_samples import HASH_A, T0_NS, session
from mcap.reader import make_reader
from shapely.geometry import box, mapping
from watch_support import Collect, plan_with_delay, running

from gripwatch.archive import ArchiveWriter, read_archive
from gripwatch.archive.messages import encode
from gripwatch.bench.shapes import random_polygon
from gripwatch.changes import compare
from gripwatch.config import load_config
from gripwatch.drawing import plan_drawing
from gripwatch.report import pair_reasons, why_no_grip
from gripwatch.summary import summary_markdown
from gripwatch.watch.outputs import ArchiveOutput
from gripwatch.watch.payload import LEFT_OUT, split_result
from gripwatch.watch.service import WatchService
from planner import PlanParams, plan

BOTH = PlanParams(mu=0.5, epsilon=0.5, mode="both")


def _equal(a: Any, b: Any) -> bool:
    """Deep equality of drawings: dataclasses, tuples and numpy arrays."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            _equal(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _cases() -> list[tuple[str, dict[str, Any]]]:
    return [
        # 1618 pair entries, 476 with grips, 11 with cones
        ("random", plan(random_polygon(48, seed=3), params=BOTH).to_json()),
        # no grip at all: every pair ruled out by epsilon
        ("tiny", plan(box(0, 0, 1, 1), params=PlanParams(mu=0.5, epsilon=0.6)).to_json()),
    ]


@pytest.mark.parametrize(("name", "result"), _cases())
def test_the_light_copy_shows_what_the_whole_result_shows(name: str, result: dict[str, Any]
                                                          ) -> None:
    whole_json = json.dumps(result)
    light, archived = split_result(result)
    assert json.dumps(result) == whole_json  # the result itself is untouched
    assert archived == encode("x", result) and json.loads(archived) == result
    assert len(light["pairs"]) < len(result["pairs"])
    assert light[LEFT_OUT]["count"] == len(result["pairs"]) - len(light["pairs"])
    assert pair_reasons(light) == pair_reasons(result)
    assert sum(pair_reasons(result).values()) == sum(1 for p in result["pairs"] if p["reason"])
    assert why_no_grip(light) == why_no_grip(result)
    previous = plan(box(0, 0, 40, 20), params=BOTH).to_json()
    for prev in (None, previous):
        assert summary_markdown(light, revision=2, saved_at_ns=T0_NS, previous=prev) == \
            summary_markdown(result, revision=2, saved_at_ns=T0_NS, previous=prev)
        assert compare(prev, light) == compare(prev, result)
    assert _equal(plan_drawing(light, top_n=10**6), plan_drawing(result, top_n=10**6))
    if name == "tiny":
        assert why_no_grip(light) == "pairs ruled out 2 by epsilon"


def _plan_message_bytes(path: Path) -> bytes:
    with open(path, "rb") as f:
        (data,) = [m.data for _s, c, m in make_reader(f).iter_messages()
                   if c.topic == "/gripwatch/plans"]
    return data


def test_archiving_the_workers_bytes_writes_the_same_message_as_the_whole_result(
    tmp_path: Path,
) -> None:
    (_name, result), _ = _cases()
    light, archived = split_result(result)
    ident = {"path": "/p/r.geojson", "name": "r", "content_hash": HASH_A, "revision": 1,
             "saved_at_ns": T0_NS}
    with ArchiveWriter(tmp_path / "whole.mcap", session=session()) as w:
        w.write_plan(result, **ident)
    with ArchiveWriter(tmp_path / "split.mcap", session=session()) as s:
        s.write_plan(light, result_json=archived, **ident)
    assert _plan_message_bytes(s.paths[0]) == _plan_message_bytes(w.paths[0])
    (plan_back,) = read_archive(s.paths).plans
    assert plan_back.result == result


def test_the_watcher_archives_every_pair_and_its_views_get_the_light_copy(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "export"
    folder.mkdir()
    config = load_config()
    poly = random_polygon(48, seed=3)
    data = json.dumps({"type": "Feature", "properties": {}, "geometry": mapping(poly)}).encode()
    out = Collect()
    with ArchiveWriter(tmp_path / "w.mcap", session=session()) as writer:
        svc = WatchService(folder, config, outputs=[ArchiveOutput(writer), out],
                           plan_fn=plan_with_delay, out=io.StringIO())
        with running(svc):
            time.sleep(0.2)
            (folder / "rp.geojson").write_bytes(data)
            out.wait_for(lambda o: len(o.plans) >= 1)
    (seen,) = out.plans
    (archived,) = read_archive(writer.paths).plans
    # the independent truth: the same bytes planned here, in this process
    want = plan_with_delay(folder / "rp.geojson", data, config).result
    want["part"]["name"] = "rp"
    assert archived.result == want
    assert len(seen.result["pairs"]) < len(want["pairs"])
    assert seen.result["grips"] == want["grips"]
    assert why_no_grip(seen.result) == why_no_grip(want)


def test_a_deleted_event_carries_the_last_content_and_one_never_read_carries_none(
    tmp_path: Path,
) -> None:
    # A file deleted before it was ever read was archived with size 0 and no hash.
    from gripwatch.watch.outputs import ArchiveOutput
    from gripwatch.watch.records import EventRecord

    mcap = tmp_path / "a.mcap"
    with ArchiveWriter(mcap, session=session()) as writer:
        out = ArchiveOutput(writer)
        out.event(EventRecord("a.stl", "a", Path("/w/a.stl"), "deleted", HASH_A, 120))
        out.event(EventRecord("b.stl", "b", Path("/w/b.stl"), "deleted", "", 0))
    events = read_archive([mcap]).events
    assert [(e.path, e.content_hash, e.size) for e in events] == [
        ("/w/a.stl", HASH_A, 120),
        ("/w/b.stl", None, None),
    ]
