"""``gripwatch plan`` writes the same plan to MCAP, SVG and rerun as it prints as JSON."""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from gripwatch.archive import read_archive
from gripwatch.cli import main

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "bracket.geojson"


def test_plan_outputs_agree(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mcap, svg, rrd = tmp_path / "p.mcap", tmp_path / "p.svg", tmp_path / "p.rrd"
    missing = tmp_path / "gone.stl"
    code = main(
        [
            "plan",
            str(EXAMPLE),
            str(missing),
            "--json",
            "--mcap",
            str(mcap),
            "--svg",
            str(svg),
            "--rrd",
            str(rrd),
        ]
    )
    assert code == 2  # one part failed; the other is still archived and drawn
    docs = json.loads(capsys.readouterr().out)
    result = docs[0]
    assert docs[1]["error"] == {"path": str(missing.resolve()), "stage": "read",
                                "message": "file not found"}  # absolute, as part.path is

    archive = read_archive([mcap])
    assert [p.result for p in archive.plans] == [result]
    assert archive.plans[0].revision == 1 and archive.plans[0].name == "bracket"
    assert [e.path for e in archive.errors] == [str(missing)]
    # it named no file, and was numbered and timed by nothing
    assert [(e.message, e.revision) for e in archive.errors] == [(f"{missing}: file not found", 1)]
    assert not archive.notes  # closed, complete file

    # two parts were given: the picture is named by its part, though the other failed
    assert not svg.exists()
    root = ET.parse(tmp_path / "p-bracket.svg").getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    shown = root.findall(".//s:g[@class='grip']", ns)
    assert 0 < len(shown) <= 5

    entities = {str(c.entity_path) for c in RrdReader(rrd).stream()}
    assert any(e.startswith("/bracket") for e in entities)
    assert "/gone/errors" in entities  # the archive had the failure, the recording did not


def _plan_json_lines(tty: bool) -> list[str]:
    """The lines ``gripwatch plan EXAMPLE --json`` prints, to a terminal or to a pipe."""
    import os
    import pty
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "gripwatch", "plan", str(EXAMPLE), "--json"]
    if not tty:
        done = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=120)
        return done.stdout.splitlines()
    leader, follower = pty.openpty()
    proc = subprocess.Popen(cmd, stdout=follower, stderr=subprocess.DEVNULL)
    os.close(follower)
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 1 << 16)
        except OSError:  # the terminal closes when the command ends
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(leader)
    assert proc.wait(timeout=120) == 0
    return b"".join(chunks).decode().splitlines()


def test_plan_json_is_indented_on_a_terminal_and_one_line_in_a_pipe() -> None:
    piped, shown = _plan_json_lines(tty=False), _plan_json_lines(tty=True)
    assert len(piped) == 1
    assert len(shown) > 100
    assert json.loads(piped[0]) == json.loads("\n".join(shown))


@pytest.mark.parametrize("as_json", [False, True])
def test_a_reader_that_goes_away_loses_no_output_file(tmp_path: Path, as_json: bool) -> None:
    """``gripwatch plan A B --svg F | head -1``: the pipe closes before the command has
    printed, and the drawings and the archive are still written."""
    import subprocess
    import sys

    second = tmp_path / "bracket2.geojson"
    second.write_bytes(EXAMPLE.read_bytes())
    svg, mcap = tmp_path / "h.svg", tmp_path / "h.mcap"
    cmd = [sys.executable, "-m", "gripwatch", "plan", str(EXAMPLE), str(second),
           "--svg", str(svg), "--mcap", str(mcap), *(["--json"] if as_json else [])]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # before the first line: every print meets a closed pipe
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err
    drawn = sorted(p.name for p in tmp_path.glob("h-*.svg"))
    assert drawn == ["h-bracket.svg", "h-bracket2.svg"], err
    assert sorted(p.name for p in read_archive([mcap]).plans) == ["bracket", "bracket2"]


def test_an_archive_folder_names_the_file_it_got(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "archives"
    folder.mkdir()
    assert main(["plan", str(EXAMPLE), "--mcap", str(folder)]) == 0
    (written,) = folder.iterdir()
    assert written.suffix == ".mcap"
    assert capsys.readouterr().err == f"wrote {written}\n"
    assert [p.name for p in read_archive([written]).plans] == ["bracket"]


@pytest.mark.parametrize(
    ("flags", "problem"),
    [
        (["--mcap", "{tmp}/old.mcap"],
         "{tmp}/old.mcap: already exists; an archive is never overwritten "
         "(choose a new file name or a folder)"),
        (["--svg", "{tmp}"], "{tmp}: cannot write the picture: is a folder; give a file name "
         "for the picture"),
        # found only after the plan, once the table was printed
        (["--svg", "/proc/nope/x.svg"], "/proc/nope/x.svg: cannot write the picture: No such "
         "file or directory"),
        (["--svg", "/dev/full"], "/dev/full: cannot write the picture: No space left on device"),
        # the slash was dropped, and a file named like the folder was written
        (["--svg", "{tmp}/pictures/"], "{tmp}/pictures/: cannot write the picture: names a "
         "folder; give a file name for the picture"),
        (["--serve", "99999"], "--serve '99999': expected [HOST:]PORT with a port in 1..65535"),
        # rerun itself refused this one, with a traceback, after the part was planned
        (["--rrd", "/proc/x.rrd"], "--rrd '/proc/x.rrd': cannot be written: No such file or "
         "directory"),
        # the slash was dropped, and the recording was written to a file "recs"
        (["--rrd", "{tmp}/recs/"], "--rrd '{tmp}/recs/': names a folder, expected a file name"),
        # a full disk opens fine; rerun's first write raised after the plan
        (["--rrd", "/dev/full"], "--rrd '/dev/full': cannot be written: No space left on device"),
        # a file where a folder must be: the system's words were "File exists"
        (["--svg", "{tmp}/old.mcap/x.svg"], "{tmp}/old.mcap/x.svg: cannot write the picture: "
         "{tmp}/old.mcap is a file, not a folder"),
        (["--rrd", "{tmp}/old.mcap/x.rrd"], "--rrd '{tmp}/old.mcap/x.rrd': cannot create its "
         "folder: {tmp}/old.mcap is a file, not a folder"),
        (["--mcap", "{tmp}/old.mcap/x.mcap"], "{tmp}/old.mcap: cannot create folder: "
         "{tmp}/old.mcap is a file, not a folder"),
    ],
)
def test_an_output_that_cannot_work_fails_before_any_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], problem: str
) -> None:
    (tmp_path / "old.mcap").write_bytes(b"an archive of yesterday")
    given = [f.format(tmp=tmp_path) for f in flags]
    assert main(["plan", str(EXAMPLE), *given]) == 2
    out, err = capsys.readouterr()
    assert out == ""  # no table: the part was not planned
    assert err == f"gripwatch: {problem.format(tmp=tmp_path)}\n"
    assert (tmp_path / "old.mcap").read_bytes() == b"an archive of yesterday"
    assert os.listdir(tmp_path) == ["old.mcap"]  # no file, nor folder, was left


def test_every_picture_of_several_parts_is_checked_before_any_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    second = tmp_path / "bracket2.geojson"
    second.write_bytes(EXAMPLE.read_bytes())
    (tmp_path / "p-bracket2.svg").mkdir()
    assert main(["plan", str(EXAMPLE), str(second), "--svg", str(tmp_path / "p.svg")]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == (f"gripwatch: {tmp_path}/p-bracket2.svg: cannot write the picture: is a "
                   "folder; give a file name for the picture\n")
    assert sorted(os.listdir(tmp_path)) == ["bracket2.geojson", "p-bracket2.svg"]


def test_pictures_of_several_parts_are_named_by_the_parts_given_not_by_those_that_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # "p.svg" is a folder: with two parts it is not written, so it is no problem
    (tmp_path / "p.svg").mkdir()
    gone = tmp_path / "gone.geojson"
    assert main(["plan", str(EXAMPLE), str(gone), "--svg", str(tmp_path / "p.svg")]) == 2
    err = capsys.readouterr().err
    assert err == (f"gripwatch: {gone}: file not found\n"
                   f"wrote {tmp_path}/p-bracket.svg\n")
    assert sorted(os.listdir(tmp_path)) == ["p-bracket.svg", "p.svg"]


def test_a_picture_not_drawn_leaves_no_file_or_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    picture = tmp_path / "new" / "deeper" / "p.svg"
    assert main(["plan", str(tmp_path / "gone.geojson"), "--svg", str(picture)]) == 2
    assert capsys.readouterr().err == f"gripwatch: {tmp_path}/gone.geojson: file not found\n"
    assert os.listdir(tmp_path) == []  # the probe's file and folders are gone again
    assert main(["plan", str(EXAMPLE), "--svg", str(picture)]) == 0
    assert capsys.readouterr().err == f"wrote {picture}\n"
    assert os.listdir(picture.parent) == ["p.svg"]


def test_parts_of_one_stem_from_two_folders_stay_two_parts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # They were one part "x": the second picture overwrote the first, and the archive and
    # the recording held two revision 1s of it.
    for folder, side in (("left", 10), ("right", 20)):
        (tmp_path / folder).mkdir()
        square = [[0, 0], [side, 0], [side, side], [0, side], [0, 0]]
        doc = {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon",
                                                                 "coordinates": [square]}}
        (tmp_path / folder / "x.geojson").write_text(json.dumps(doc))
        (tmp_path / folder / "x.geojson").touch()
    left, right = tmp_path / "left" / "x.geojson", tmp_path / "right" / "x.geojson"
    os.utime(left, ns=(1_000_000_000_000_000_000, 1_000_000_000_000_000_000))
    mcap, svg, rrd = tmp_path / "p.mcap", tmp_path / "p.svg", tmp_path / "p.rrd"
    given = [str(left), str(right), str(tmp_path / "left" / ".." / "left" / "x.geojson")]
    assert main(["plan", *given, "--json", "--mcap", str(mcap), "--svg", str(svg),
                 "--rrd", str(rrd)]) == 0
    docs = json.loads(capsys.readouterr().out)  # the file given twice is planned once
    assert [(d["part"]["name"], d["slice"]["area"]) for d in docs] == [
        ("left/x", 100.0), ("right/x", 400.0)
    ]
    archive = read_archive([mcap])
    assert [(p.name, p.revision) for p in archive.plans] == [("left/x", 1), ("right/x", 1)]
    assert archive.plans[0].saved_at_ns == 1_000_000_000_000_000_000  # the file's mtime
    assert sorted(p.name for p in tmp_path.glob("p-*.svg")) == ["p-left-x.svg", "p-right-x.svg"]
    entities = {str(c.entity_path).split("/")[1] for c in RrdReader(rrd).stream()}
    assert {"left_x", "right_x"} <= entities


def test_part_names_tell_every_file_apart_and_keep_a_links_own_name(tmp_path: Path) -> None:
    from gripwatch.commands.plan import part_names

    os.symlink("/elsewhere/target.stl", tmp_path / "bracket.stl")
    names = part_names([
        Path("/p/x.stl"), Path("/p/x.step"),  # one folder, one stem: naming never ended
        Path("/a/y.stl"), Path("/b/a/y.stl"),  # one path ends the other
        tmp_path / "bracket.stl",  # named after its target's file, unlike the watcher
    ])
    assert list(names.values()) == ["x.stl", "x.step", "/a/y", "b/a/y", "bracket"]
    # the stem of x.step.stl is the name of x.step: they were both "x.step"
    mixed = part_names([Path("/m/x.stl"), Path("/m/x.step"), Path("/m/x.step.stl")])
    assert len(set(mixed.values())) == 3
    # ".." after a folder link: two files of one text were both named "None"
    (tmp_path / "a").mkdir()
    (tmp_path / "other" / "deep").mkdir(parents=True)
    os.symlink("../other/deep", tmp_path / "a" / "lnk")
    through = part_names([tmp_path / "a" / "lnk" / ".." / "x.stl", tmp_path / "a" / "x.stl"])
    assert sorted(through.values()) == sorted(
        [str((tmp_path / "other" / "x.stl").resolve()), str((tmp_path / "a" / "x.stl").resolve())]
    )


def test_pictures_of_parts_whose_names_read_alike_are_two_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for folder in ("left", "right"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "x.geojson").write_bytes(EXAMPLE.read_bytes())
    (tmp_path / "left-x.geojson").write_bytes(EXAMPLE.read_bytes())
    given = [str(tmp_path / f) for f in ("left/x.geojson", "right/x.geojson", "left-x.geojson")]
    assert main(["plan", *given, "--svg", str(tmp_path / "p.svg")]) == 0  # "left/x", "left-x"
    pictures = sorted(p.name for p in tmp_path.glob("p-*.svg"))
    assert pictures == ["p-left-x-2.svg", "p-left-x.svg", "p-right-x.svg"]


def test_a_part_deleted_while_the_next_is_planned_is_still_recorded_at_its_mtime(
    tmp_path: Path,
) -> None:
    """The recording is written after every part is planned. It used to take each part's
    time from its file then, so a file deleted meanwhile ended the command in a
    traceback (and one saved again got the new version's time)."""
    import subprocess
    import sys

    import trimesh

    first = tmp_path / "first.geojson"
    square = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]
    first.write_text(json.dumps({"type": "Feature", "properties": {},
                                 "geometry": {"type": "Polygon", "coordinates": [square]}}))
    mtime_ns = 1_000_000_000_000_000_000
    os.utime(first, ns=(mtime_ns, mtime_ns))
    # a part that takes a while to load and slice, planned second
    big = tmp_path / "big.stl"
    big.write_bytes(trimesh.creation.icosphere(subdivisions=7, radius=20.0).export(
        file_type="stl"))
    mcap, rrd = tmp_path / "p.mcap", tmp_path / "p.rrd"
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "gripwatch", "plan", str(first), str(big),
         "--mcap", str(mcap), "--rrd", str(rrd)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )
    assert proc.stdout is not None
    seen = []
    for line in proc.stdout:  # the first part's table comes as soon as it is planned
        seen.append(line)
        if "first" in line:
            first.unlink()
            break
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, "".join(seen) + out + err
    assert "Traceback" not in err
    assert not first.exists()
    archive = read_archive([mcap])
    assert [(p.name, p.saved_at_ns) for p in archive.plans][0] == ("first", mtime_ns)
    entities = {str(c.entity_path).split("/")[1] for c in RrdReader(rrd).stream()}
    assert {"first", "big"} <= entities


def test_a_file_saved_at_the_epoch_keeps_that_time(tmp_path: Path) -> None:
    """An mtime of 0 (as some archives and build tools leave) is a time, not a missing
    one: it was replaced by the time of planning."""
    part = tmp_path / "epoch.geojson"
    square = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]
    part.write_text(json.dumps({"type": "Feature", "properties": {},
                                "geometry": {"type": "Polygon", "coordinates": [square]}}))
    os.utime(part, ns=(0, 0))
    mcap = tmp_path / "p.mcap"
    assert main(["plan", str(part), "--json", "--mcap", str(mcap)]) == 0
    assert [p.saved_at_ns for p in read_archive([mcap]).plans] == [0]


@pytest.mark.parametrize("as_json", [False, True])
def test_stdout_on_a_full_disk_is_one_line_and_the_files_are_still_written(
    tmp_path: Path, as_json: bool
) -> None:
    """``gripwatch plan ... > out.json`` on a full disk (/dev/full): before, a traceback
    from print with status 1, and the parts after the first were never planned."""
    import subprocess
    import sys

    full = Path("/dev/full")
    if not full.exists():
        pytest.fail("this test needs /dev/full (Linux)")
    second = tmp_path / "bracket2.geojson"
    second.write_bytes(EXAMPLE.read_bytes())
    mcap = tmp_path / "f.mcap"
    cmd = [sys.executable, "-m", "gripwatch", "plan", str(EXAMPLE), str(second),
           "--mcap", str(mcap), *(["--json"] if as_json else [])]
    with full.open("w") as out:
        proc = subprocess.run(cmd, stdout=out, stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 2
    # said when it happened: at the first part's table, or at the JSON printed at the end
    said = "gripwatch: standard output: cannot be written: No space left on device"
    wrote = f"wrote {mcap}"
    assert proc.stderr.splitlines() == ([wrote, said] if as_json else [said, wrote])
    assert sorted(p.name for p in read_archive([mcap]).plans) == ["bracket", "bracket2"]
