"""gripwatch history: one row per revision with what changed, checked against hand values."""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import re
from pathlib import Path

import pytest
from archive_samples import (
    HASH_A,
    HASH_B,
    T0_NS,
    session,
    trapezoid_revisions,
    u_result,
    write_revisions,
)

from gripwatch.archive import ArchiveWriter, read_archive
from gripwatch.commands import history as history_command
from gripwatch.history import format_time_utc, part_histories
from gripwatch.replay import iter_replay

# bottom/top pair of the 160-wide trapezoid: the axis tilts by half of atan(4 / 160)
MU_160 = math.tan(math.atan2(4.0, 160.0) / 2)


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser()
    history_command.add_arguments(parser)
    code = history_command.run(parser.parse_args(args))
    out, err = capsys.readouterr()
    return code, out, err


def _write(tmp_path: Path) -> Path:
    with ArchiveWriter(tmp_path / "h.mcap", session=session()) as w:
        write_revisions(w, trapezoid_revisions())
        w.write_plan(
            u_result(),
            path="/p/bracket.stl",
            name="bracket",
            content_hash=HASH_B,
            revision=1,
            saved_at_ns=T0_NS,
        )
    return w.paths[0]


def test_rows_and_changes_by_hand(tmp_path: Path) -> None:
    (bracket, trap) = part_histories(iter_replay(read_archive([_write(tmp_path)])))
    assert (bracket.name, trap.name) == ("bracket", "trap")
    assert [r.revision for r in trap.rows] == [1, 2, 3, 4]
    assert [r.grips for r in trap.rows] == [2, 1, None, 2]
    assert [r.grippable for r in trap.rows] == [True, True, None, True]
    assert [r.content_hash for r in trap.rows] == [HASH_A, HASH_B, None, HASH_A]
    mus = [r.best_mu_required for r in trap.rows]
    assert mus[0] == 0.0 and mus[2] is None and mus[3] == 0.0
    assert mus[1] == pytest.approx(MU_160, rel=1e-12)
    assert [r.best_delta for r in trap.rows] == [0.0, 0.0, None, 0.0]
    changes = [r.change for r in trap.rows]
    assert changes[0] is not None and changes[0].first
    assert changes[2] is None and trap.rows[2].error == (
        "load",
        "/designs/export/trap.stl: no triangles in the file",
    )
    # 160 wide: right/left is past the 150 stroke (lost), bottom/top moved 60 mm (lost and
    # gained); revision 4 is compared with revision 2, the last one that planned
    assert [(c.gained, c.lost) for c in (changes[1], changes[3]) if c is not None] == [
        (1, 2),
        (2, 1),
    ]


def test_text_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run([str(_write(tmp_path)), "--part", "trap"], capsys)
    assert (code, err) == (0, "")
    mu = f"{MU_160:.3g}"
    assert mu == "0.0125"
    assert out == (
        "trap  (/designs/export/trap.stl, lengths in mm)\n"
        "  rev  saved (UTC)           hash          grippable  grips  best mu_req  best delta"
        "  change\n"
        "    1  2026-05-03 03:09:37Z  3f2a9c1d0e4b  yes            2            0           0"
        "  first revision\n"
        "    2  2026-05-03 03:10:37Z  9a8b7c6d5e4f  yes            1       0.0125           0"
        "  gained 1 grip; lost 2 grips; best mu_required 0 → 0.0125 (worse)\n"
        "    3  2026-05-03 03:11:37Z                                                          "
        " error at load: /designs/export/trap.stl: no triangles in the file\n"
        "    4  2026-05-03 03:12:37Z  3f2a9c1d0e4b  yes            2            0           0"
        "  gained 2 grips; lost 1 grip; best mu_required 0.0125 → 0 (better)\n"
    )


def test_json_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path)
    code, out, _err = _run([str(path), "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["files"] == [str(path)] and data["notes"] == []
    assert [p["name"] for p in data["parts"]] == ["bracket", "trap"]
    trap = data["parts"][1]
    assert trap["paths"] == ["/designs/export/trap.stl"] and trap["units"] == "mm"
    rows = trap["rows"]
    assert [r["content_hash"] for r in rows] == [HASH_A, HASH_B, None, HASH_A]  # full hashes
    assert rows[1]["best_mu_required"] == pytest.approx(MU_160, rel=1e-12)
    assert rows[1]["change"]["gained"] == 1 and rows[1]["change"]["lost"] == 2
    assert rows[1]["saved_at_ns"] == T0_NS + 60_000_000_000
    assert rows[1]["saved_at"] == "2026-05-03T03:10:37.000000000Z"
    assert rows[2]["error"] == {
        "stage": "load",
        "message": "/designs/export/trap.stl: no triangles in the file",
    }
    assert rows[2]["change"] is None and rows[2]["grips"] is None


def test_unknown_part_and_notes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path)
    junk = tmp_path / "junk.mcap"
    junk.write_text("this is not an archive\n")
    code, out, err = _run([str(path), str(junk), "--part", "gear"], capsys)
    assert code == 1 and out == ""
    assert err.splitlines() == [
        f"note: {junk}: not an MCAP file (no MCAP magic)",
        f"gripwatch history: no archived revision of part 'gear' in {path}, {junk}",
    ]


def test_default_files_come_from_the_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    recordings = tmp_path / "rec"
    _write(recordings)
    config = tmp_path / "gripwatch.toml"
    config.write_text(f'[archive]\nrecordings = "{recordings.as_posix()}"\n', encoding="utf-8")
    code, out, _err = _run(["--config", str(config), "--part", "bracket"], capsys)
    assert code == 0
    assert out.splitlines()[0] == "bracket  (/p/bracket.stl, lengths in mm)"
    assert len(out.splitlines()) == 3


def test_inputs_none_of_which_can_be_read_are_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from gripwatch.cli import main

    junk, missing, empty = tmp_path / "junk.mcap", tmp_path / "nope.mcap", tmp_path / "empty"
    junk.write_text("this is not an archive\n")
    empty.mkdir()
    good = _write(tmp_path)
    for command in (["history"], ["replay", "--rrd", str(tmp_path / "r.rrd")]):
        assert main([*command, str(missing)]) == 2
        out, err = capsys.readouterr()
        assert (out, err) == ("", f"gripwatch: {missing}: cannot read: No such file or directory\n")
        assert main([*command, str(junk), str(missing)]) == 2
        assert capsys.readouterr().err.splitlines() == [
            f"gripwatch: {junk}: not an MCAP file (no MCAP magic)",
            f"gripwatch: {missing}: cannot read: No such file or directory",
        ]
        # a good archive among them is read; a folder with no archive yet only says so
        assert main([*command, str(good), str(junk)]) == 0
        assert f"note: {junk}: not an MCAP file" in capsys.readouterr().err
        assert main([*command, str(empty)]) == 1
        assert capsys.readouterr().err.startswith(f"note: {empty}: no .mcap files in this folder")


def test_a_name_with_a_newline_or_an_escape_stays_on_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # history printed names raw: "a\nb" took two lines, "\x1b[31m" recoloured the terminal
    with ArchiveWriter(tmp_path / "n.mcap", session=session()) as w:
        w.write_plan(u_result(), path="/p/a\nb \x1b[31m.stl", name="a\nb \x1b[31m",
                     content_hash=HASH_A, revision=1, saved_at_ns=T0_NS)
        w.write_error(path="/p/a\nb \x1b[31m.stl", stage="load", message="bad\nheader",
                      name="a\nb \x1b[31m", revision=2, saved_at_ns=T0_NS + 1)
    status, out, _err = _run([str(w.paths[0])], capsys)
    assert status == 0
    lines = out.splitlines()
    assert lines[0] == "a\\nb \\x1b[31m  (/p/a\\nb \\x1b[31m.stl, lengths in mm)"
    assert "\x1b" not in out and len(lines) == 4  # the header, the column names, 2 rows
    assert lines[3].endswith("bad\\nheader")


def test_json_keeps_a_noise_delta_exactly_and_the_table_reads_it_as_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # --json said best_delta 0.0 where `check --json` and `plan --json` say 3.48e-15: the
    # rounding noise the text tidies to 0 was tidied in the JSON too
    noise_mm = 3.4844460193893546e-15  # pyramids.3mf's best delta, as `plan --json` has it
    first, second = trapezoid_revisions()[0], trapezoid_revisions()[1]
    for rev in (first, second):
        for grip in rev["result"]["grips"]:
            grip["delta"] = noise_mm
    with ArchiveWriter(tmp_path / "n.mcap", session=session()) as w:
        write_revisions(w, [first, second])
    path = w.paths[0]
    _code, out, _err = _run([str(path), "--json"], capsys)
    rows = json.loads(out)["parts"][0]["rows"]
    assert [r["best_delta"] for r in rows] == [noise_mm, noise_mm]
    assert rows[1]["change"]["before"]["delta"] == noise_mm
    assert rows[1]["change"]["after"]["delta"] == noise_mm
    _code, out, _err = _run([str(path)], capsys)
    assert [line.split()[7] for line in out.splitlines()[2:]] == ["0", "0"]  # best delta


def test_notes_name_each_file_by_the_path_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # two folders' empty.mcap both read "empty.mcap: not an MCAP file (empty)"
    from gripwatch.cli import main

    monkeypatch.chdir(tmp_path)
    for folder in ("mon", "tue"):
        Path(folder).mkdir()
        Path(folder, "empty.mcap").write_bytes(b"")
    _write(tmp_path / "mon")
    for command in (["history"], ["replay", "--rrd", "r.rrd"]):
        assert main([*command, "mon", "tue"]) == 0
        notes = [line for line in capsys.readouterr().err.splitlines() if "empty" in line]
        assert notes == [
            "note: mon/empty.mcap: not an MCAP file (empty)",
            "note: tue/empty.mcap: not an MCAP file (empty)",
        ]
    assert main(["history", "tue/empty.mcap"]) == 2
    assert capsys.readouterr().err == "gripwatch: tue/empty.mcap: not an MCAP file (empty)\n"


def test_rows_of_each_session_begin_with_a_line_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a watcher restarted on the same folder counts revisions from 1 again: the table
    # says where each session's rows begin, and --json names each row's session
    first, second = session("gripwatch watch parts/"), session("gripwatch watch parts/")
    paths = []
    for i, record in enumerate((first, second)):
        with ArchiveWriter(tmp_path / f"s{i}.mcap", session=record) as w:
            write_revisions(w, trapezoid_revisions()[:2])
        paths.append(w.paths[0])
    archive = read_archive(paths)
    assert len({s.session_id for s in archive.sessions}) == 2
    started = {s.file: s.started_at_ns for s in archive.sessions}
    code, out, err = _run([str(p) for p in paths], capsys)
    assert (code, err) == (0, "")
    lines = out.splitlines()
    marks = [i for i, line in enumerate(lines) if line.startswith("  session started ")]
    assert marks == [2, 5]
    for i, path in zip(marks, paths, strict=True):
        assert lines[i] == "  session started " + format_time_utc(started[path])
    revisions = [line.split()[0] for k, line in enumerate(lines[2:], 2) if k not in marks]
    assert revisions == ["1", "2", "1", "2"]
    # the second session's revision 1 is compared with the first session's last plan
    assert lines[6].endswith("  gained 2 grips; lost 1 grip; best mu_required 0.0125 → 0 (better)")
    code, out, _ = _run([*map(str, paths), "--json"], capsys)
    ids = [r["session_id"] for r in json.loads(out)["parts"][0]["rows"]]
    by_file = {s.file: s.session_id for s in archive.sessions}
    assert ids == [by_file[paths[0]]] * 2 + [by_file[paths[1]]] * 2


def test_rows_of_one_session_have_no_session_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = _run([str(_write(tmp_path))], capsys)
    assert code == 0 and "session" not in out


def test_rows_from_a_file_without_a_session_message_say_their_session_is_unknown(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mcap.writer import Writer

    with ArchiveWriter(tmp_path / "s.mcap", session=session()) as w:
        write_revisions(w, trapezoid_revisions()[:1])
    plan = {**trapezoid_revisions()[1], "schema_version": "1"}
    foreign = tmp_path / "foreign.mcap"
    with foreign.open("wb") as f:  # another tool's file: a plan, and no session message
        mw = Writer(f)
        mw.start(profile="", library="another tool")
        channel = mw.register_channel(
            "/gripwatch/plans", "json", mw.register_schema("x", "jsonschema", b"{}")
        )
        mw.add_message(channel, 1, json.dumps(plan).encode(), 1)  # log time 1 ns: first
        mw.finish()
    code, out, _ = _run([str(foreign), str(w.paths[0])], capsys)
    assert code == 0
    lines = out.splitlines()
    started = read_archive([w.paths[0]]).sessions[0].started_at_ns
    assert lines[2] == "  session: unknown (a file without a session message)"
    assert lines[3].split()[0] == "2"  # the foreign file's plan is revision 2
    assert lines[4] == "  session started " + format_time_utc(started)
    assert lines[5].split()[0] == "1"


def test_the_files_of_one_rotated_session_are_one_session(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # each rotated file starts with its own session message; they share the session's id
    # and start, so a history over all of them has no session lines
    with ArchiveWriter(tmp_path, session=session(), rotate_mb=0.001) as w:
        write_revisions(w, trapezoid_revisions())
    assert len(w.paths) > 1
    code, out, _ = _run([str(p) for p in w.paths], capsys)
    assert code == 0 and "session" not in out
    assert [line.split()[0] for line in out.splitlines()[2:]] == ["1", "2", "3", "4"]


def _change_cell(line: str) -> str:
    return re.split(r"\s{2,}", line.strip())[-1]


def _trap_plan(w: ArchiveWriter, path: str, name: str, revision: int, at_ns: int) -> None:
    (first, *_rest) = trapezoid_revisions()
    w.write_plan(first["result"], path=path, name=name, content_hash=HASH_A,
                 revision=revision, saved_at_ns=at_ns)


def test_deletes_and_moves_are_rows_of_the_parts_they_concern(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # an archive of the old shape (events without part names) takes the names of the
    # plans of their paths, and a folder's part keeps its folder in its name
    with ArchiveWriter(tmp_path / "m.mcap", session=session()) as w:
        _trap_plan(w, "/x/left/trap.stl", "left/trap", 1, T0_NS)
        w.write_event(path="/x/left/trap.stl", content_hash=HASH_A, size=9, kind="moved",
                      dest_path="/x/left/trap2.stl", time_ns=T0_NS + 10**9)
        _trap_plan(w, "/x/left/trap2.stl", "left/trap2", 1, T0_NS + 2 * 10**9)
        w.write_event(path="/x/left/trap2.stl", content_hash=HASH_A, size=9, kind="deleted",
                      name="left/trap2", time_ns=T0_NS + 3 * 10**9)
        # a file never planned, deleted: no part to put it on
        w.write_event(path="/x/junk.stl", content_hash=None, size=None, kind="deleted",
                      name="junk", time_ns=T0_NS + 4 * 10**9)
    code, out, err = _run([str(w.paths[0])], capsys)
    assert (code, err) == (0, "")
    blocks = out.split("\n\n")
    assert [b.splitlines()[0].split("  ")[0] for b in blocks] == ["left/trap", "left/trap2"]
    changes = [[_change_cell(line) for line in b.splitlines()[2:]] for b in blocks]
    assert changes == [
        ["first revision", "moved: renamed to left/trap2 (trap2.stl)"],
        ["moved here: renamed from left/trap (trap.stl)", "first revision",
         "deleted (trap2.stl)"],
    ]
    # a file change is no revision: no number, the time it was seen, the last content's hash
    moved_row = blocks[0].splitlines()[3]
    assert moved_row.startswith("    -  2026-05-03 03:09:38Z  3f2a9c1d0e4b  ")

    code, out, _err = _run([str(w.paths[0]), "--json", "--part", "left/trap2"], capsys)
    (part,) = json.loads(out)["parts"]
    assert [r["file_change"] for r in part["rows"]] == [
        {"kind": "moved_here", "other": "left/trap", "other_path": "/x/left/trap.stl"},
        None,
        {"kind": "deleted", "other": None, "other_path": None},
    ]
    assert [r["revision"] for r in part["rows"]] == [None, 1, None]


def test_the_watcher_archives_moves_and_deletes_that_history_shows(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import io

    from watch_support import Collect, plan_with_delay, running, square, write_atomic

    from gripwatch.config import load_config
    from gripwatch.watch.outputs import ArchiveOutput
    from gripwatch.watch.service import WatchService

    folder = tmp_path / "export"
    (folder / "sub").mkdir(parents=True)
    out = Collect()
    with ArchiveWriter(tmp_path / "w.mcap", session=session()) as writer:
        svc = WatchService(folder, load_config(), outputs=[ArchiveOutput(writer), out],
                           plan_fn=plan_with_delay, out=io.StringIO())
        with running(svc):
            write_atomic(folder / "sub" / "a.geojson", square(3))
            out.wait_for(lambda o: len(o.plans) >= 1)
            (folder / "sub" / "a.geojson").rename(folder / "b.geojson")
            out.wait_for(lambda o: len(o.plans) >= 2)
            write_atomic(folder / "b.geojson", square(4))
            out.wait_for(lambda o: len(o.plans) >= 3)
            (folder / "b.geojson").unlink()
            out.wait_for(lambda o: any(e.kind == "deleted" for e in o.events))
    events = read_archive(writer.paths).events
    assert [(e.kind, e.name, e.dest_name) for e in events] == [
        ("created", "sub/a", None), ("moved", "sub/a", "b"), ("created", "b", None),
        ("modified", "b", None), ("deleted", "b", None)]
    code, text, err = _run([str(p) for p in writer.paths], capsys)
    assert (code, err) == (0, "")
    b_block, a_block = text.split("\n\n")  # parts sorted by name
    assert [_change_cell(line) for line in a_block.splitlines()[2:]] == [
        "first revision", "moved: renamed to b (b.geojson)"]
    b_rows = b_block.splitlines()[2:]
    assert [_change_cell(line) for line in b_rows] == [
        "moved here: renamed from sub/a (a.geojson)", "first revision",
        "gained 2 grips; lost 2 grips", "deleted (b.geojson)"]  # a square's both grips moved
    # the delete names the last content read, the 4 mm square's
    assert b_rows[3].split()[3] == hashlib.sha256(square(4)).hexdigest()[:12]
