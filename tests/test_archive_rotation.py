"""Rotation by size: several finished files, each self-describing, nothing lost or doubled."""

from __future__ import annotations

import json
from pathlib import Path

from archive_samples import HASH_A, T0_NS, session, u_result, write_u_plan
from mcap.reader import make_reader

from gripwatch.archive import TOPIC_PLANS, TOPIC_SESSION, ArchiveWriter, read_archive

ROTATE_MB = 0.02


def test_rotation_makes_several_valid_files(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "run.mcap", session=session(), rotate_mb=ROTATE_MB) as w:
        for k in range(1, 41):
            w.write_event(path="/p/u.stl", content_hash=HASH_A, size=k, kind="modified")
            write_u_plan(w, revision=k, saved_at_ns=T0_NS + k)
    assert len(w.paths) >= 3
    assert [p.name for p in w.paths] == ["run.mcap"] + [
        f"run-{n}.mcap" for n in range(2, len(w.paths) + 1)
    ]

    per_file: list[list[int]] = []
    for index, path in enumerate(w.paths, start=1):
        with path.open("rb") as f:  # finished: the seeking reader finds summary and index
            reader = make_reader(f)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None
            first = next(reader.iter_messages(log_time_order=False))
            assert first[1].topic == TOPIC_SESSION  # every file starts with the session
            first_msg = json.loads(first[2].data)
            assert first_msg["file_index"] == index
            assert first_msg["session_id"] == w.session_id
            revisions = [
                json.loads(m.data)["revision"]
                for _s, _c, m in reader.iter_messages(topics=[TOPIC_PLANS])
            ]
            per_file.append(revisions)
        archive = read_archive([path])
        assert archive.notes == []
        assert len(archive.sessions) == 1
        if index < len(w.paths):
            # a file rolls over at the first write that takes it past the limit, so only
            # the summary written at close comes on top of one write past the limit
            assert path.stat().st_size > ROTATE_MB * 1e6
    assert all(per_file)
    assert [r for revs in per_file for r in revs] == list(range(1, 41))

    archive = read_archive(w.paths)
    assert [p.revision for p in archive.plans] == list(range(1, 41))
    assert [e.size for e in archive.events] == list(range(1, 41))
    assert all(p.result == u_result() for p in archive.plans)
    assert {s.session_id for s in archive.sessions} == {w.session_id}
    assert [s.file_index for s in archive.sessions] == list(range(1, len(w.paths) + 1))


def test_folder_sessions_rotate_under_their_own_name(tmp_path: Path) -> None:
    """A limit below one plan: every write after the first opens a new file (12 files)."""
    with ArchiveWriter(tmp_path, session=session(), rotate_mb=0.001) as w:
        for k in range(1, 13):
            write_u_plan(w, revision=k, saved_at_ns=T0_NS + k)
    stem = w.paths[0].stem
    assert [p.name for p in w.paths[1:]] == [f"{stem}-{n}.mcap" for n in range(2, 13)]
    assert sorted(tmp_path.iterdir()) == sorted(w.paths)  # no file without a plan
    # a folder reads in rotation order (run, run-2, ..., run-10, run-11, run-12)
    archive = read_archive([tmp_path])
    assert archive.files == w.paths
    assert [p.revision for p in archive.plans] == list(range(1, 13))
    assert [p.file for p in archive.plans] == w.paths
