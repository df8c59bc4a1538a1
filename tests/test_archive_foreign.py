"""Bad and foreign files: a clear one-line note each, and the other files still read."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from archive_samples import HASH_A, T0_NS, session, trapezoid_result, u_result, write_u_plan
from mcap.writer import Writer

from gripwatch.archive import ArchiveWriter, read_archive, schemas


def _plan(revision: int, *, version: str = "1", result_version: str = "1") -> dict[str, Any]:
    result = {**trapezoid_result(40.0, 20.0, 24.0), "schema_version": result_version}
    return {
        "schema_version": version,
        "name": "trap",
        "path": "/p/trap.stl",
        "content_hash": HASH_A,
        "revision": revision,
        "saved_at_ns": T0_NS + revision,
        "result": result,
    }


def _mcap(path: Path, messages: list[tuple[str, str, bytes]]) -> Path:
    """A finished MCAP file written with mcap's own writer: (topic, encoding, payload)."""
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="another tool")
        ids: dict[tuple[str, str], int] = {}
        for t, (topic, encoding, data) in enumerate(messages):
            if (topic, encoding) not in ids:
                sid = w.register_schema("x", "jsonschema", b"{}")
                ids[(topic, encoding)] = w.register_channel(topic, encoding, sid)
            w.add_message(ids[(topic, encoding)], t, data, t)
        w.finish()
    return path


def _js(msg: dict[str, Any]) -> bytes:
    return json.dumps(msg).encode()


def test_bad_files_give_notes_and_the_rest_is_read(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "good.mcap", session=session()) as w:
        write_u_plan(w)
    text = tmp_path / "text.mcap"
    text.write_text("these are not the bytes you are looking for\n")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    plans = schemas.TOPIC_PLANS
    future = _mcap(
        tmp_path / "future.mcap",
        [
            (plans, "json", _js(_plan(1))),
            (plans, "json", _js(_plan(2, version="9"))),
            (plans, "json", _js(_plan(3, version="7"))),
            (plans, "json", _js(_plan(4, result_version="2"))),
        ],
    )
    foreign = _mcap(
        tmp_path / "foreign.mcap",
        [
            ("/camera/image", "json", b'{"w": 640}'),
            (plans, "json", _js(_plan(5))),
            ("/camera/image", "json", b'{"w": 640}'),
            ("/tf", "cdr", b"\x00\x01"),
        ],
    )
    broken = _mcap(
        tmp_path / "broken.mcap",
        [
            (plans, "json", b"{not json"),
            (plans, "json", _js({k: v for k, v in _plan(6).items() if k != "revision"})),
            (plans, "json", _js({**_plan(7), "revision": "seven"})),
            (plans, "json", _js(_plan(8))),
            (schemas.TOPIC_EVENTS, "cbor", b"\xa0"),
        ],
    )
    missing = tmp_path / "gone.mcap"
    files = [text, empty, future, foreign, broken, missing, tmp_path / "good.mcap"]
    archive = read_archive(files)

    assert [(p.file.name, p.revision) for p in archive.plans] == [
        ("future.mcap", 1),
        ("foreign.mcap", 5),
        ("broken.mcap", 8),
        ("good.mcap", 1),
    ]
    assert archive.plans[-1].result == u_result()
    assert archive.notes == [
        f"{text}: not an MCAP file (no MCAP magic)",
        f"{empty}: not an MCAP file (empty)",
        f"{future}: /gripwatch/plans schema_version 9 is newer than this gripwatch reads "
        "(1); 2 messages skipped",
        f"{future}: plan result schema_version 2 is newer than this gripwatch reads (1); "
        "1 plan skipped",
        f"{foreign}: unknown channel /camera/image skipped (2 messages)",
        f"{foreign}: unknown channel /tf skipped (1 message)",
        f"{broken}: channel /gripwatch/events has message encoding 'cbor', not the "
        "archive's; its messages were skipped",
        f"{broken}: 1 message on /gripwatch/plans skipped: not valid JSON",
        f"{broken}: 1 message on /gripwatch/plans skipped: missing key 'revision'",
        f"{broken}: 1 message on /gripwatch/plans skipped: 'revision' has the wrong type (str)",
        f"{missing}: cannot read: No such file or directory",
    ]
    assert archive.unread == [text, empty, missing]


def test_a_folder_without_archives_says_so(tmp_path: Path) -> None:
    archive = read_archive([tmp_path])
    assert archive.notes == [f"{tmp_path}: no .mcap files in this folder"]
    assert archive.files == [] and archive.plans == []


def test_the_same_file_twice_is_read_once(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as w:
        write_u_plan(w)
    archive = read_archive([tmp_path / "a.mcap", tmp_path, tmp_path / "." / "a.mcap"])
    assert archive.files == [tmp_path / "a.mcap"]
    assert len(archive.plans) == 1
    bare = read_archive(str(tmp_path / "a.mcap"))  # one path, not a list of characters
    assert bare.files == [tmp_path / "a.mcap"] and len(bare.plans) == 1


def test_part_filter_keeps_that_parts_plans_errors_and_events(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path, session=session()) as w:
        w.write_event(path="/p/u.stl", content_hash=HASH_A, size=1, kind="created")
        w.write_event(path="/p/v.stl", content_hash=HASH_A, size=1, kind="created")
        w.write_plan(
            u_result(),
            path="/p/u.stl",
            name="u",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )
        w.write_plan(
            u_result(),
            path="/p/v.stl",
            name="v",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )
        w.write_error(path="/p/u.stl", stage="read", message="/p/u.stl: busy")  # no name
        w.write_error(path="/p/v.stl", stage="read", message="/p/v.stl: busy", name="v")
    archive = read_archive(w.paths, part="u")
    assert [p.name for p in archive.plans] == ["u"]
    assert [e.message for e in archive.errors] == ["/p/u.stl: busy"]
    assert [e.path for e in archive.events] == ["/p/u.stl"]
    assert len(archive.sessions) == 1


def test_a_corrupt_chunk_in_a_finished_file_is_reported_as_damage(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "ok.mcap", session=session(), compression="none") as w:
        for k in range(1, 4):
            write_u_plan(w, revision=k, saved_at_ns=T0_NS + k)
    data = bytearray(w.paths[0].read_bytes())
    # flip one byte inside the third plan's JSON (the text is stored as is, uncompressed)
    third = data.find(b'"revision":3')
    assert third > 0
    data[third + 1] ^= 0x20
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    archive = read_archive([bad, w.paths[0]])
    assert [(p.file.name, p.revision) for p in archive.plans] == [
        ("bad.mcap", 1),
        ("bad.mcap", 2),
        ("ok.mcap", 1),
        ("ok.mcap", 2),
        ("ok.mcap", 3),
    ]
    (note,) = archive.notes
    assert note.startswith(f"{bad}: damaged (crc validation failed in Chunk")
    assert note.endswith("; 5 complete messages before the damage recovered")
