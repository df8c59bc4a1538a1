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
    out, err = capsys.readouterr()
    assert out == "replayed 3 plans and 1 error of 1 part from 1 file\n"
    assert err.startswith(f"wrote {rrd}; open it with: rerun {rrd}")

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
    assert len(err.splitlines()) == 3  # the two notes, and where the recording went


def test_revision_timeline_puts_each_session_after_the_last_by_hand() -> None:
    from gripwatch.replay import RevisionTimeline, Session

    a, b = Session("a" * 32, T0_NS), Session("b" * 32, T0_NS + 10**12)
    t = RevisionTimeline()
    # one session: as archived, gaps and all; an item without a revision at the latest
    assert [t.place("x", a, r) for r in (1, 2, 4)] == [1, 2, 4]
    assert t.place("x", a, None) == 4
    # the next session counts from 1 again: it goes on after 4, its gap kept
    assert [t.place("x", b, r) for r in (1, 3)] == [5, 7]
    # another part has its own timeline
    assert t.place("y", b, 1) == 1
    # sessions numbered on already (revisions 3, 4 after 1, 2) stay as archived
    t = RevisionTimeline()
    assert [t.place("x", a, 1), t.place("x", a, 2), t.place("x", b, 3)] == [1, 2, 3]
    # two sessions interleaved in archive order still never share a number
    t = RevisionTimeline()
    placed = [t.place("x", s, r) for s, r in ((a, 1), (b, 1), (a, 2), (b, 2))]
    assert placed == [1, 2, 3, 4]
    # a file without a session record is a session of its own
    assert t.place("x", None, 1) == 5
    t = RevisionTimeline()
    one, two = Path("one.mcap"), Path("two.mcap")
    assert [t.place("z", None, r, f) for r, f in ((1, one), (2, one), (1, two))] == [1, 2, 3]


def test_replaying_two_watcher_sessions_shows_every_revision(tmp_path: Path) -> None:
    """Each session counts from 1: replayed as archived, the second session's plans hid
    the first's at the same numbers. Now they follow on, read back from a real .rrd,
    and the summary says the number each had in its session."""
    from rrd_readback import read_recording

    from gripwatch.replay import log_replay
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording, SinkOptions
    from gripwatch.summary import saved_at_text

    r1, r2, _r3, r4 = trapezoid_revisions()
    first, second = tmp_path / "first.mcap", tmp_path / "second.mcap"
    with ArchiveWriter(first, session=session()) as w:
        write_revisions(w, [r1, r2])
    with ArchiveWriter(second, session=session()) as w:  # a restart: 1 and 2 again
        write_revisions(w, [{**r4, "revision": 1}, {**r1, "revision": 2}])
    archive = read_archive([first, second])
    rrd = tmp_path / "replay.rrd"
    with Recording(SinkOptions(rrd=str(rrd))) as recording:
        counts = log_replay(iter_replay(archive), PlanLogger(recording))
    assert (counts.plans, counts.errors, counts.parts) == (4, 0, 1)
    recorded = read_recording(rrd)  # the sample results carry no part name: "part"
    rows = recorded["/part/summary"]
    text = {r["revision"]: r["TextDocument:text"][0] for r in rows}
    assert sorted(text) == [1, 2, 3, 4]
    started = saved_at_text(archive.sessions[1].started_at_ns)
    for placed, in_session in ((3, 1), (4, 2)):
        assert text[placed].startswith(
            f"# part · revision {placed}\n\n"
            f"Revision {in_session} of the watcher session started {started}.\n"
        ), text[placed]
    assert "Revision" not in text[1].split("\n")[2] and "Revision" not in text[2]
    # each place holds its own plan, compared with the one before it across the restart
    since = {i: next(line for line in t.splitlines() if line.startswith("**Since"))
             for i, t in text.items()}
    assert since == {
        1: "**Since the previous revision**: first revision",
        2: "**Since the previous revision**: gained 1 grip; lost 2 grips; "
           "best mu_required 0 → 0.0125 (worse)",
        3: "**Since the previous revision**: gained 2 grips; lost 1 grip; "
           "best mu_required 0.0125 → 0 (better)",
        4: "**Since the previous revision**: gained 2 grips; lost 2 grips",
    }
    plans = {r["revision"]: r for r in recorded["/part/plan"]}
    assert sorted(plans) == [1, 2, 3, 4]
