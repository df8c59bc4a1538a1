"""Replay: archived items in archive order, each plan paired with its part's previous plan."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest
from archive_samples import (
    HASH_A,
    T0_NS,
    session,
    trapezoid_revisions,
    u_result,
    write_revisions,
)

from gripwatch.archive import ArchiveWriter, read_archive
from gripwatch.replay import ReplayError, ReplayPlan, iter_replay, part_name


def _ident(rev: dict[str, object]) -> dict[str, object]:
    return {k: rev[k] for k in ("path", "name", "revision", "saved_at_ns")}


def test_items_come_in_archive_order_across_files_given_in_any_order(tmp_path: Path) -> None:
    """Two sessions, the second's file named first; revision 2 was saved with an older
    mtime than revision 1 (a copy that kept it). Replay follows the archive, as the
    watcher did live: it used to sort by save time and compare 1 with 2."""
    r1, r2, r3, r4 = trapezoid_revisions()
    r2 = {**r2, "saved_at_ns": r1["saved_at_ns"] - 5_000_000_000}
    with ArchiveWriter(tmp_path / "b.mcap", session=session()) as a:
        a.write_plan(r1["result"], content_hash=r1["content_hash"], **_ident(r1))
        a.write_plan(r2["result"], content_hash=r2["content_hash"], **_ident(r2))
    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as b:
        b.write_error(**_ident(r3), **r3["error"])
        b.write_plan(r4["result"], content_hash=r4["content_hash"], **_ident(r4))
    items = list(iter_replay(read_archive([tmp_path / "a.mcap", tmp_path / "b.mcap"])))
    assert [(type(i).__name__, i.revision) for i in items] == [
        ("ReplayPlan", 1),
        ("ReplayPlan", 2),
        ("ReplayError", 3),
        ("ReplayPlan", 4),
    ]
    plans = [i for i in items if isinstance(i, ReplayPlan)]
    assert [p.result for p in plans] == [r1["result"], r2["result"], r4["result"]]
    assert [p.saved_at_ns for p in plans] == [r1["saved_at_ns"], r2["saved_at_ns"],
                                              r4["saved_at_ns"]]
    # the error at revision 3 does not reset the comparison: 4 is compared with 2
    assert [p.previous for p in plans] == [None, r1["result"], r2["result"]]
    assert [p.file.name for p in plans] == ["b.mcap", "b.mcap", "a.mcap"]


def test_error_without_save_time_is_placed_at_its_archive_time(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "e.mcap", session=session()) as w:
        w.write_plan(
            u_result(),
            path="/p/u.stl",
            name="u",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )  # saved long before it was archived
        w.write_error(path="/p/u.stl", stage="read", message="/p/u.stl: locked by CAD")
    archive = read_archive(w.paths)
    plan_item, error_item = iter_replay(archive)
    assert isinstance(plan_item, ReplayPlan) and isinstance(error_item, ReplayError)
    (archived_error,) = archive.errors
    assert error_item.saved_at_ns == archived_error.log_time_ns > T0_NS
    assert (error_item.name, error_item.revision) == ("u", None)  # name from the file stem


def test_part_filter_and_names(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "m.mcap", session=session()) as w:
        for k, name in enumerate(["u", "v", "u", "v"], start=1):
            w.write_plan(
                u_result(),
                path=f"/p/{name}.stl",
                name=name,
                content_hash=HASH_A,
                revision=k,
                saved_at_ns=T0_NS + k,
            )
    archive = read_archive(w.paths)
    only_v = list(iter_replay(archive, part="v"))
    assert [(i.name, i.revision) for i in only_v] == [("v", 2), ("v", 4)]
    assert isinstance(only_v[1], ReplayPlan) and only_v[1].previous == u_result()
    assert isinstance(only_v[0], ReplayPlan) and only_v[0].previous is None
    assert part_name(None, "/designs/export/Halter ü.step") == "Halter ü"
    assert part_name("bracket", "/designs/export/x.stl") == "bracket"


def test_replay_command_relogs_the_archive_into_an_rrd(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """End to end: archive -> ``gripwatch replay --rrd`` -> rerun's reader: the same grips,
    value for value, on the original revision and saved_at timelines."""
    from rerun.chunk import RrdReader

    from gripwatch import grip_table
    from gripwatch.commands import replay as replay_command

    revisions = trapezoid_revisions()
    for rev in revisions:  # the logger names a part from its result, as the pipeline does
        if "result" in rev:
            rev["result"]["part"] = {"name": "trap", "path": rev["path"]}
    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as w:
        write_revisions(w, revisions)
    parser = argparse.ArgumentParser()
    replay_command.add_arguments(parser)
    rrd = tmp_path / "replay.rrd"
    assert replay_command.run(parser.parse_args([str(w.paths[0]), "--rrd", str(rrd)])) == 0
    out, _err = capsys.readouterr()
    assert out == "replayed 3 plans and 1 error of 1 part from 1 file\n"

    grips: dict[int, dict[str, Any]] = {}
    saved_at: dict[int, int] = {}
    errors: dict[int, list[str]] = {}
    for chunk in RrdReader(str(rrd)).stream():
        if chunk.entity_path not in ("/trap/grips", "/trap/errors"):
            continue
        batch = chunk.to_record_batch()
        revs = batch.column("revision").to_pylist()
        saved = batch.column("saved_at").cast("int64").to_pylist()
        for i, rev in enumerate(revs):
            saved_at[rev] = saved[i]
            if chunk.entity_path == "/trap/errors":
                errors[rev] = batch.column("TextLog:text").to_pylist()[i]
            else:
                grips[rev] = {k: batch.column(k).to_pylist()[i] for k in grip_table.GRIP_COLUMNS}
    plans = {r["revision"]: r for r in revisions if "result" in r}
    assert sorted(grips) == sorted(plans) == [1, 2, 4]
    for rev, archived in plans.items():
        want = {k: [g.get(k) for g in archived["result"]["grips"]] for k in grip_table.GRIP_COLUMNS}
        assert grips[rev] == want
    assert saved_at == {r["revision"]: r["saved_at_ns"] for r in revisions}
    # the archived message names the file; the line named it twice
    assert revisions[2]["error"]["message"] == f"{revisions[2]['path']}: no triangles in the file"
    assert errors == {3: [f"revision 3: {revisions[2]['path']}: load: no triangles in the file"]}


def test_replay_without_any_sink_says_what_to_give(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from gripwatch.commands import replay as replay_command

    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as w:
        write_revisions(w, trapezoid_revisions()[:1])
    parser = argparse.ArgumentParser()
    replay_command.add_arguments(parser)
    assert replay_command.run(parser.parse_args([str(w.paths[0])])) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("gripwatch replay: nowhere to replay to: give --rrd")


def test_replay_whose_only_sink_is_skipped_says_so_and_fails(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--spawn`` on a machine without a display: the viewer is skipped, so nothing
    would receive the replay; saying "replayed 1 plan" with exit 0 would be a lie."""
    from gripwatch.commands import replay as replay_command

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as w:
        write_revisions(w, trapezoid_revisions()[:1])
    parser = argparse.ArgumentParser()
    replay_command.add_arguments(parser)
    assert replay_command.run(parser.parse_args([str(w.paths[0]), "--spawn"])) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "--spawn ignored" in err
    assert err.splitlines()[-1].startswith("gripwatch replay: nowhere to replay to")


def test_replay_counts_only_the_files_it_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A folder of 5 .mcap files, 2 of them not MCAP: replay said "from 5 files"."""
    from gripwatch.commands import replay as replay_command

    folder = tmp_path / "rec"
    folder.mkdir()
    r1, r2, _r3, r4 = trapezoid_revisions()
    for name, rev in (("a", r1), ("b", r2), ("c", r4)):
        with ArchiveWriter(folder / f"{name}.mcap", session=session()) as w:
            write_revisions(w, [rev])
    (folder / "d.mcap").write_bytes(b"")
    (folder / "e.mcap").write_text("not an archive\n")
    parser = argparse.ArgumentParser()
    replay_command.add_arguments(parser)
    args = parser.parse_args([str(folder), "--rrd", str(tmp_path / "r.rrd")])
    assert replay_command.run(args) == 0
    out, err = capsys.readouterr()
    assert out == (
        "replayed 3 plans and 0 errors of 1 part from 3 files (2 others not read, see the notes)\n"
    )
    assert len(err.splitlines()) == 2  # the two notes
