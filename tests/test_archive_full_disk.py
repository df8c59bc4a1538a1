"""An archive whose disk fills up under a watcher: said once, the watcher goes on, and
archiving resumes in a new file of the session once one can be written.

A file size limit (``RLIMIT_FSIZE``, SIGXFSZ ignored so that a write past it fails with
EFBIG) stands in for a full disk, in a real subprocess with the real ``ArchiveWriter``
and the watcher's ``ArchiveOutput``: the first file fills up; a new file starts from
nothing, so it can be written, as a disk that has space again. The files are read back
with the mcap library's readers.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader

from gripwatch.archive import read_archive

REPO = Path(__file__).resolve().parents[1]


def run_child(script: str, *argv: str) -> subprocess.CompletedProcess[str]:
    """``script`` in a new interpreter (a file size limit must not touch the tests')."""
    return subprocess.run(
        [sys.executable, "-c", script, *argv],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )

_CHILD = r"""
import json, os, resource, signal, sys
from pathlib import Path
from gripwatch.archive import ArchiveWriter
from gripwatch.watch.outputs import ArchiveOutput
from gripwatch.watch.records import ErrorRecord

folder, limit = Path(sys.argv[1]), int(sys.argv[2])
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
notes, now = [], [0.0]
writer = ArchiveWriter(folder, session={"command": "test", "config": {}}, compression="none")
output = ArchiveOutput(writer, notify=notes.append, clock=lambda: now[0])
notes_after = []
for i in range(23):
    if i == 20:
        now[0] = ArchiveOutput.RESUME_EVERY_S  # the wait before a new file is tried
    output.error(ErrorRecord(
        key=f"p{i}", name=f"p{i}", path=Path(f"p{i}.stl"), revision=1, saved_at_ns=i,
        stage="load", message=os.urandom(1500).hex(),  # 3 kB that do not compress
    ))
    notes_after.append(len(notes))
output.close()
print(json.dumps({"notes": notes, "notes_after": notes_after,
                  "paths": [str(p) for p in writer.paths]}))
"""


def test_a_full_archive_disk_is_said_once_and_archiving_resumes_in_a_new_file(
    tmp_path: Path,
) -> None:
    proc = run_child(_CHILD, str(tmp_path), "60000")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    first, second = (Path(p) for p in out["paths"])
    assert second.name == first.stem + "-2.mcap"  # named as a rotation of the session

    # the first file: a prefix of the records, every complete chunk readable
    names_1 = [e.name for e in read_archive([first]).errors]
    kept = len(names_1)
    assert 5 < kept < 20 and names_1 == [f"p{i}" for i in range(kept)]
    # the second: the records from the resume on, closed with its summary
    names_2 = [e.name for e in read_archive([second]).errors]
    assert names_2 == ["p20", "p21", "p22"]
    with open(second, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == 1 + 3  # its session message, 3 errors

    # said once when it failed (not again for each record lost), once when it resumed
    assert out["notes"] == [
        f"{first}: cannot write: File too large; the watcher goes on, and archives again "
        "when a new file can be written",
        f"archiving again in {second}; what happened since the failure is not in the "
        "archive",
    ]
    assert out["notes_after"] == [0] * kept + [1] * (20 - kept) + [2, 2, 2]
    # both files of the session are read together, with a note on the one cut short
    archive = read_archive([first, second])
    assert [e.name for e in archive.errors] == names_1 + names_2
    assert len({s.session_id for s in archive.sessions}) == 1


def test_an_archive_that_cannot_be_started_is_one_line_and_leaves_no_file(
    tmp_path: Path,
) -> None:
    """The session message and schemas (some 15 kB) do not fit: before, a traceback
    with status 1 and an empty file that the next try with the same name refused."""
    target = tmp_path / "out.mcap"
    proc = run_child(_LIMITED_PLAN, str(target))
    assert proc.returncode == 2
    assert proc.stderr == f"gripwatch: {target}: cannot write: File too large\n"
    assert proc.stdout == ""  # refused before any planning
    assert not target.exists()


_LIMITED_PLAN = r"""
import resource, signal, sys
from gripwatch.cli import main
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))
sys.exit(main(["plan", "examples/bracket.geojson", "--mcap", sys.argv[1]]))
"""


_FLUSHER_CHILD = r"""
import json, os, resource, signal, sys, time
from pathlib import Path
from gripwatch.archive import ArchiveWriter
from gripwatch.watch.outputs import ArchiveOutput
from gripwatch.watch.records import ErrorRecord, EventRecord

folder = Path(sys.argv[1])
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (40_000, 40_000))
notes, now = [], [0.0]
writer = ArchiveWriter(folder, session={"command": "test", "config": {}}, compression="none")
output = ArchiveOutput(writer, notify=notes.append, clock=lambda: now[0])
for i in range(9):  # 27 kB of events wait in the open chunk: each write returns
    output.event(EventRecord(key=f"e{i}", name=f"e{i}", path=Path(os.urandom(1500).hex()),
                             kind="modified", content_hash="0" * 64, size=1))
calls = len(notes)
time.sleep(1.0)  # the writer's flusher hands the chunk over, and that write fails
failed_in_background = writer.failure is not None
def error(i):
    output.error(ErrorRecord(key=f"p{i}", name=f"p{i}", path=Path(f"p{i}.stl"), revision=1,
                             saved_at_ns=i, stage="load", message="m"))
error(0)
now[0] = ArchiveOutput.RESUME_EVERY_S
error(1)
output.close()
print(json.dumps({"notes": notes, "calls": calls, "background": failed_in_background,
                  "paths": [str(p) for p in writer.paths]}))
"""


def test_a_failure_the_flusher_found_is_said_before_archiving_resumes(tmp_path: Path) -> None:
    """Events wait in memory; the background flush that fails raises in no call. The
    next record must say the failure, not resume as if nothing had been lost."""
    proc = run_child(_FLUSHER_CHILD, str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["background"] and out["calls"] == 0
    first, second = out["paths"]
    assert out["notes"] == [
        f"{first}: cannot write: File too large; the watcher goes on, and archives again "
        "when a new file can be written",
        f"archiving again in {second}; what happened since the failure is not in the "
        "archive",
    ]
    assert [e.name for e in read_archive([Path(second)]).errors] == ["p1"]
    assert read_archive([Path(first)]).events == []  # they were in the chunk that failed


_CLOSE_CHILD = _FLUSHER_CHILD.split("def error(i):")[0] + r"""
output.close()
print(json.dumps({"notes": notes, "background": failed_in_background,
                  "paths": [str(p) for p in writer.paths]}))
"""


def test_a_failure_the_flusher_found_after_the_last_record_is_said_at_the_end(
    tmp_path: Path,
) -> None:
    """No record came after the failed flush: the session ended without a word of it."""
    proc = run_child(_CLOSE_CHILD, str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    (first,) = out["paths"]
    assert out["background"]
    assert out["notes"] == [
        f"{first}: cannot write: File too large; the session's last records are not archived"
    ]


_NO_ROOM_CHILD = _CHILD.replace("range(23)", "range(3)").replace(
    "    if i == 20:\n        now[0] = ArchiveOutput.RESUME_EVERY_S",
    "    now[0] = i * ArchiveOutput.RESUME_EVERY_S  # a new file is tried for each record",
)


def test_new_files_with_no_room_for_a_record_are_not_said_each_time(tmp_path: Path) -> None:
    """Room for a new file's session message, none for a record: the failure is said
    once, not 'archiving again' and the failure anew every 10 s; and each new file tried,
    holding only its session message, is removed again, so a disk that stays full is not
    left a file per try."""
    proc = run_child(_NO_ROOM_CHILD, str(tmp_path), "17000")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    (first,) = out["paths"]  # a new file was tried for each later record, and removed
    assert sorted(tmp_path.iterdir()) == [Path(first)]
    # the first file keeps its session message: the session is still in the history
    sessions = read_archive([Path(first)]).sessions
    assert len(sessions) == 1
    assert out["notes"] == [
        f"{out['paths'][0]}: cannot write: File too large; the watcher goes on, and "
        "archives again when a new file can be written"
    ]


_FINISH_CHILD = r"""
import json, os, resource, signal, sys
from pathlib import Path
from gripwatch.archive import ArchiveWriter
from gripwatch.watch.outputs import ArchiveOutput
from gripwatch.watch.records import ErrorRecord

folder = Path(sys.argv[1])
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
notes = []
writer = ArchiveWriter(folder, session={"command": "test", "config": {}}, compression="none")
output = ArchiveOutput(writer, notify=notes.append)
for i in range(3):
    output.error(ErrorRecord(
        key=f"p{i}", name=f"p{i}", path=Path(f"p{i}.stl"), revision=1, saved_at_ns=i,
        stage="load", message="x" * 100,
    ))
# every record is on disk (errors are written durably); the disk is full from here on
(path,) = writer.paths
size = path.stat().st_size
resource.setrlimit(resource.RLIMIT_FSIZE, (size, resource.RLIM_INFINITY))
output.close()
writer.close()  # as the session's own exit does: said once, not raised
print(json.dumps({"notes": notes, "path": str(path), "size": size}))
"""


def test_an_archive_whose_summary_does_not_fit_is_said_and_the_session_ends_as_usual(
    tmp_path: Path,
) -> None:
    """The disk fills up as the session ends: the file cannot be finished. That is said on
    stderr, not raised (it ended the watcher with status 2 and hid its last lines), and
    every record stays readable front to back."""
    proc = run_child(_FINISH_CHILD, str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    path = Path(out["path"])
    assert out["notes"] == [
        f"{path}: cannot finish: File too large; every plan and error is in it, but no "
        "summary (it is read front to back)"
    ]
    assert path.stat().st_size == out["size"]  # nothing of the summary got in
    archive = read_archive([path])
    assert [e.name for e in archive.errors] == ["p0", "p1", "p2"]
    assert any("not closed" in n for n in archive.notes)


_SHRINKING_CHILD = r"""
import json, os, resource, signal, sys
from pathlib import Path
from gripwatch.archive import ArchiveWriter
from gripwatch.watch.outputs import ArchiveOutput
from gripwatch.watch.records import ErrorRecord

folder = Path(sys.argv[1])
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
def room(limit):
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))
notes, now = [], [0.0]
room(17000)  # a session message fits, a record does not
writer = ArchiveWriter(folder, session={"command": "test", "config": {}}, compression="none")
output = ArchiveOutput(writer, notify=notes.append, clock=lambda: now[0])
for i in range(6):
    if i == 3:
        room(1000)  # not even a session message: the next file cannot be started
    if i == 5:
        room(resource.RLIM_INFINITY)  # space again
    now[0] = i * ArchiveOutput.RESUME_EVERY_S  # a new file is tried for each record
    output.error(ErrorRecord(
        key=f"p{i}", name=f"p{i}", path=Path(f"p{i}.stl"), revision=1, saved_at_ns=i,
        stage="load", message=os.urandom(1500).hex(),
    ))
output.close()
print(json.dumps({"notes": notes, "paths": [str(p) for p in writer.paths]}))
"""


def test_a_disk_that_fills_further_between_tries_does_not_stop_the_watcher(
    tmp_path: Path,
) -> None:
    """A new file held only its session message and was removed; then no new file could
    be started at all, which left the removed file the current one, and the next try
    removed it again: ValueError out of the watcher's loop."""
    proc = run_child(_SHRINKING_CHILD, str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    first, second = (Path(p) for p in out["paths"])
    assert set(tmp_path.iterdir()) == {first, second}
    assert second.name == first.stem + "-2.mcap"
    assert [e.name for e in read_archive([second]).errors] == ["p5"]
    assert out["notes"][-1] == (
        f"archiving again in {second}; what happened since the failure is not in the archive")
