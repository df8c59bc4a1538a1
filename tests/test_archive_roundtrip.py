"""Round trip: what ArchiveWriter writes, read_archive (and mcap's own reader) read back."""

from __future__ import annotations

import copy
import json
import math
import os
import re
from pathlib import Path

import pytest
from archive_samples import (
    HASH_A,
    T0_NS,
    session,
    trapezoid_result,
    trapezoid_revisions,
    u_result,
    write_revisions,
    write_u_plan,
)
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from gripwatch.archive import (
    TOPIC_ERRORS,
    TOPIC_EVENTS,
    TOPIC_PLANS,
    TOPIC_SCENE,
    TOPIC_SESSION,
    ArchiveError,
    ArchiveWriter,
    JsonDecoderFactory,
    read_archive,
)
from gripwatch.replay import ReplayError, ReplayPlan, iter_replay

EVENTS = [
    {
        "path": "/designs/export/trap.stl",
        "content_hash": HASH_A,
        "size": 684,
        "kind": "created",
        "time_ns": T0_NS - 5,
    },
    {
        "path": "/designs/export/trap.stl",
        "content_hash": HASH_A,
        "size": 684,
        "kind": "unchanged",
        "time_ns": T0_NS + 1,
    },
    {
        "path": "/designs/export/old.stl",
        "content_hash": None,
        "size": None,
        "kind": "deleted",
        "time_ns": T0_NS + 2,
    },
    {
        "path": "/designs/export/a.stl",
        "content_hash": HASH_A,
        "size": 3,
        "kind": "moved",
        "time_ns": T0_NS + 3,
        "dest_path": "/designs/export/b.stl",
    },
    {
        "path": "/designs/export/trap.stl",
        "content_hash": HASH_A,
        "size": 700,
        "kind": "modified",
        "time_ns": T0_NS + 4,
    },
]


def _write_everything(target: Path) -> ArchiveWriter:
    with ArchiveWriter(target, session={**session(), "user_note": "bench 3"}) as w:
        for e in EVENTS:
            w.write_event(**e)
        write_revisions(w, trapezoid_revisions())
        w.write_plan(
            u_result(),
            path="/designs/export/bracket_ü.stl",
            name="bracket_ü",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS + 30,
        )
    return w


def test_round_trip_value_for_value(tmp_path: Path) -> None:
    w = _write_everything(tmp_path)
    archive = read_archive(w.paths)
    assert archive.notes == []
    assert archive.files == w.paths

    (s,) = archive.sessions
    assert s.session_id == w.session_id
    assert s.file_index == 1
    assert s.command == "gripwatch watch parts/"
    assert s.config == session()["config"]
    assert s.data["user_note"] == "bench 3"
    assert s.data["pid"] == os.getpid()
    assert {
        "gripwatch",
        "python",
        "numpy",
        "shapely",
        "trimesh",
        "rerun-sdk",
        "mcap",
        "watchdog",
    } <= set(s.versions)
    assert all(isinstance(v, str) for v in s.versions.values())

    got_events = [
        {
            "path": e.path,
            "content_hash": e.content_hash,
            "size": e.size,
            "kind": e.kind,
            "time_ns": e.time_ns,
            **({"dest_path": e.dest_path} if e.dest_path else {}),
        }
        for e in archive.events
    ]
    assert got_events == EVENTS

    revisions = trapezoid_revisions()
    want_plans = [r for r in revisions if "result" in r] + [
        {
            "result": u_result(),
            "path": "/designs/export/bracket_ü.stl",
            "name": "bracket_ü",
            "content_hash": HASH_A,
            "revision": 1,
            "saved_at_ns": T0_NS + 30,
        }
    ]
    got_plans = [
        {
            "result": p.result,
            "path": p.path,
            "name": p.name,
            "content_hash": p.content_hash,
            "revision": p.revision,
            "saved_at_ns": p.saved_at_ns,
        }
        for p in archive.plans
    ]
    # == on dicts compares every float exactly: JSON keeps repr() precision
    assert got_plans == want_plans
    assert all(p.file == w.paths[0] for p in archive.plans)
    log_times = [p.log_time_ns for p in archive.plans]
    assert all(a < b for a, b in zip(log_times[:-1], log_times[1:], strict=True))

    (err,) = archive.errors
    assert (err.path, err.stage, err.message, err.name, err.revision, err.saved_at_ns) == (
        revisions[2]["path"],
        "load",
        revisions[2]["error"]["message"],
        "trap",
        3,
        revisions[2]["saved_at_ns"],
    )


def test_replayed_items_equal_the_originals(tmp_path: Path) -> None:
    w = _write_everything(tmp_path)
    items = list(iter_replay(read_archive(w.paths)))
    # in archive order: bracket was written last, though saved 30 ns after trap r1
    assert [(i.name, i.revision) for i in items] == [
        ("trap", 1),
        ("trap", 2),
        ("trap", 3),
        ("trap", 4),
        ("bracket_ü", 1),
    ]
    revisions = trapezoid_revisions()
    plans = [i for i in items if isinstance(i, ReplayPlan) and i.name == "trap"]
    assert [p.result for p in plans] == [revisions[k]["result"] for k in (0, 1, 3)]
    assert [p.previous for p in plans] == [None, revisions[0]["result"], revisions[1]["result"]]
    assert [p.saved_at_ns for p in plans] == [revisions[k]["saved_at_ns"] for k in (0, 1, 3)]
    (error,) = [i for i in items if isinstance(i, ReplayError)]
    assert (error.stage, error.saved_at_ns) == ("load", revisions[2]["saved_at_ns"])


def test_mcap_seeking_reader_reads_the_finished_file(tmp_path: Path) -> None:
    """A closed file has its summary: mcap's seeking reader and statistics agree."""
    w = _write_everything(tmp_path)
    with w.paths[0].open("rb") as f:
        reader = make_reader(f, decoder_factories=[JsonDecoderFactory(), ProtobufDecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.id: c.topic for c in summary.channels.values()}
        counts = {topics[cid]: n for cid, n in summary.statistics.channel_message_counts.items()}
        assert counts == {
            TOPIC_SESSION: 1,
            TOPIC_EVENTS: 5,
            TOPIC_PLANS: 4,
            TOPIC_ERRORS: 1,
            TOPIC_SCENE: 4,
        }
        plans = [m for _s, c, _m, m in reader.iter_decoded_messages(topics=[TOPIC_PLANS])]
        scenes = [m for _s, _c, _m, m in reader.iter_decoded_messages(topics=[TOPIC_SCENE])]
    assert [p["result"] for p in plans] == [p.result for p in read_archive(w.paths).plans]
    # the Foxglove drawing of the U bracket: its ring, grips and com, in the plane frame
    scene = scenes[-1]
    (entity,) = scene.entities
    u = u_result()
    assert entity.id == "bracket_ü" and entity.frame_id == "plane"
    assert entity.timestamp.ToNanoseconds() == T0_NS + 30
    assert {kv.key: kv.value for kv in entity.metadata} == {
        "revision": "1",
        "content_hash": HASH_A,
        "grips": "2",
        "grippable": "true",
    }
    outline, others, best = entity.lines
    assert [[p.x, p.y] for p in outline.points] == u["slice"]["rings"][0]["points"]
    assert [[p.x, p.y] for p in best.points] == [u["grips"][0]["p"], u["grips"][0]["q"]]
    assert [[p.x, p.y] for p in others.points] == [u["grips"][1]["p"], u["grips"][1]["q"]]
    assert all(p.z == 0.0 for line in entity.lines for p in line.points)
    (com,) = entity.spheres
    assert [com.pose.position.x, com.pose.position.y] == u["slice"]["com"]
    assert entity.texts[0].text == "bracket_ü r1: 2 grips"


def test_folder_target_names_a_new_file_per_session(tmp_path: Path) -> None:
    with (
        ArchiveWriter(tmp_path, session=session()) as a,
        ArchiveWriter(tmp_path, session=session()) as b,
    ):
        a.write_plan(
            trapezoid_result(40.0, 20.0, 24.0),
            path="/p/a.stl",
            name="a",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )
        b.write_plan(
            trapezoid_result(50.0, 20.0, 24.0),
            path="/p/b.stl",
            name="b",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )
    (pa,), (pb,) = a.paths, b.paths
    pattern = rf"gripwatch-\d{{8}}T\d{{6}}Z-{os.getpid()}(-\d+)?\.mcap"
    assert re.fullmatch(pattern, pa.name) and re.fullmatch(pattern, pb.name)
    assert pa != pb
    assert [p.name for p in read_archive([pa]).plans] == ["a"]
    assert [p.name for p in read_archive([pb]).plans] == ["b"]
    # a folder reads as all its files
    assert sorted(p.name for p in read_archive([tmp_path]).plans) == ["a", "b"]
    # a later session leaves both files alone
    before = {p: p.read_bytes() for p in (pa, pb)}
    with ArchiveWriter(tmp_path, session=session()) as c:
        pass
    assert c.paths[0] not in (pa, pb)
    assert {p: p.read_bytes() for p in (pa, pb)} == before


def test_explicit_path_is_written_exactly_and_never_overwritten(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "run.mcap"
    with ArchiveWriter(target, session=session("gripwatch plan a.stl --mcap run.mcap")) as w:
        write_u_plan(w)
    assert w.paths == [target]
    before = target.read_bytes()
    with pytest.raises(ArchiveError, match=r"run\.mcap: already exists"):
        ArchiveWriter(target, session=session())
    assert target.read_bytes() == before
    not_mcap = tmp_path / "notes.txt"
    not_mcap.write_text("x")
    with pytest.raises(ArchiveError, match=r"notes\.txt: is a file but not \.mcap"):
        ArchiveWriter(not_mcap, session=session())


def test_bad_calls_raise_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ArchiveError, match="'command' must be a string"):
        ArchiveWriter(tmp_path, session={"config": {}})
    with pytest.raises(ArchiveError, match="compression must be one of"):
        ArchiveWriter(tmp_path, session=session(), compression="gzip")
    assert list(tmp_path.iterdir()) == []  # nothing created by a refused writer
    w = ArchiveWriter(tmp_path / "x.mcap", session=session())
    with pytest.raises(ArchiveError, match="kind must be one of .* got 'renamed'"):
        w.write_event(path="/p/a.stl", content_hash=None, size=None, kind="renamed")
    with pytest.raises(ArchiveError, match="kind 'moved' needs dest_path"):
        w.write_event(path="/p/a.stl", content_hash=None, size=None, kind="moved")
    bad = copy.deepcopy(u_result())
    bad["grips"][0]["delta"] = math.nan
    with pytest.raises(
        ArchiveError,
        match=r"write_plan\('/p/u.stl'\): cannot archive NaN "
        r"\(at /result/pairs/0/grips/0/delta\)",
    ):
        w.write_plan(
            bad, path="/p/u.stl", name="u", content_hash=HASH_A, revision=1, saved_at_ns=T0_NS
        )
    with pytest.raises(ArchiveError, match="revision must be a whole number >= 0, got -1"):
        w.write_plan(
            u_result(),
            path="/p/u.stl",
            name="u",
            content_hash=HASH_A,
            revision=-1,
            saved_at_ns=T0_NS,
        )
    no_p = json.loads(json.dumps(u_result()))
    del no_p["grips"][0]["p"]
    with pytest.raises(
        ArchiveError,
        match=r"does not follow docs/result-format.md \(cannot "
        r"draw it: KeyError 'p'\)",
    ):
        w.write_plan(
            no_p, path="/p/u.stl", name="u", content_hash=HASH_A, revision=1, saved_at_ns=T0_NS
        )
    w.close()
    w.close()  # twice is fine
    with pytest.raises(ArchiveError, match="the archive writer is closed"):
        w.write_error(path="/p/u.stl", stage="load", message="x")
    # the refused plans left nothing behind; the file is complete and readable
    archive = read_archive(w.paths)
    assert archive.notes == [] and archive.plans == [] and len(archive.sessions) == 1


def test_numpy_values_are_archived_as_plain_json(tmp_path: Path) -> None:
    import numpy as np

    result = trapezoid_result(40.0, 20.0, 24.0)
    result["slice"]["com"] = np.array(result["slice"]["com"])
    result["counts"]["grips"] = np.int64(result["counts"]["grips"])
    with ArchiveWriter(tmp_path / "np.mcap", session=session()) as w:
        w.write_plan(
            result, path="/p/t.stl", name="t", content_hash=HASH_A, revision=1, saved_at_ns=T0_NS
        )
    (plan,) = read_archive(w.paths).plans
    assert plan.result == json.loads(json.dumps(trapezoid_result(40.0, 20.0, 24.0)))


def test_concurrent_writers_threads_lose_nothing(tmp_path: Path) -> None:
    """Four threads share one writer (the watcher's workers do): every message arrives."""
    from concurrent.futures import ThreadPoolExecutor

    def work(worker: int) -> None:
        for k in range(25):
            w.write_event(path=f"/p/w{worker}.stl", content_hash=HASH_A, size=k, kind="modified")
            w.write_plan(
                trapezoid_result(40.0 + k, 20.0, 24.0),
                path=f"/p/w{worker}.stl",
                name=f"w{worker}",
                content_hash=HASH_A,
                revision=k + 1,
                saved_at_ns=T0_NS + k,
            )

    with (
        ArchiveWriter(
            tmp_path / "threads.mcap", session=session(), chunk_kb=1, rotate_mb=0.05
        ) as w,
        ThreadPoolExecutor(4) as pool,
    ):
        list(pool.map(work, range(4)))
    archive = read_archive(w.paths)
    assert archive.notes == []
    for worker in range(4):
        mine = [p for p in archive.plans if p.name == f"w{worker}"]
        assert [p.revision for p in mine] == list(range(1, 26))  # each thread's own order
        assert [p.result for p in mine] == [
            trapezoid_result(40.0 + k, 20.0, 24.0) for k in range(25)
        ]
        assert [e.size for e in archive.events if e.path == f"/p/w{worker}.stl"] == list(range(25))
    assert len(w.paths) > 1  # rotation happened while the threads were writing


def test_from_config_uses_the_archive_settings(tmp_path: Path) -> None:
    from gripwatch.config import load_config

    toml = tmp_path / "g.toml"
    toml.write_text('[archive]\nrotate_mb = 0.001\ncompression = "lz4"\n', encoding="utf-8")
    config = load_config(toml)
    with ArchiveWriter.from_config(
        tmp_path / "c.mcap", config, command="gripwatch plan x", watched="/designs"
    ) as w:
        for k in (1, 2):
            write_u_plan(w, revision=k)
    assert len(w.paths) == 2  # rotated at 1 kB
    with w.paths[0].open("rb") as f:
        chunks = [c for c in make_reader(f).get_summary().chunk_indexes]
    assert {c.compression for c in chunks} == {"lz4"}
    (s, _s2) = read_archive(w.paths).sessions
    assert s.command == "gripwatch plan x" and s.data["watched"] == "/designs"
    assert s.config == config.to_json() and s.config["archive"]["compression"] == "lz4"


def test_scene_of_a_plan_without_grips_has_the_outline_only() -> None:
    from gripwatch.archive.scene import scene_update

    result = trapezoid_result(40.0, 20.0, 24.0, max_opening=10.0)  # both past the stroke
    assert result["grips"] == []
    (entity,) = scene_update(
        result, name="wide", revision=3, saved_at_ns=T0_NS, content_hash=HASH_A
    ).entities
    assert len(entity.lines) == 1 and entity.lines[0].type == entity.lines[0].LINE_LOOP
    assert {kv.key: kv.value for kv in entity.metadata}["grippable"] == "false"
    assert entity.texts[0].text == "wide r3: 0 grips"
