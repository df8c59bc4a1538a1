"""Crash safety: a writer killed with SIGKILL keeps what it had handed over, readably."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

import pytest
from archive_samples import HASH_A, T0_NS, session, trapezoid_result, u_result, write_u_plan

from gripwatch.archive import ArchiveWriter, read_archive
from gripwatch.commands import history as history_command
from gripwatch.history import part_histories
from gripwatch.replay import ReplayPlan, iter_replay

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent

# The child writes plans as fast as it can (an event before each, batched in the open
# chunk), printing the revision after each write_plan returns; it never closes the file.
PLAN_LOOP = """
import sys
from archive_samples import HASH_A, T0_NS, session, trapezoid_result
from gripwatch.archive import ArchiveWriter
w = ArchiveWriter(sys.argv[1], session=session("crash test"), chunk_kb=64)
print(w.paths[0], flush=True)
k = 0
while True:
    k += 1
    w.write_event(path="/p/trap.stl", content_hash=HASH_A, size=k, kind="modified",
                  time_ns=T0_NS + k)
    w.write_plan(trapezoid_result(40.0 + k / 64, 20.0, 24.0), path="/p/trap.stl",
                 name="trap", content_hash=HASH_A, revision=k, saved_at_ns=T0_NS + k)
    print(k, flush=True)
"""

# The child writes one event (no plan follows), reports, and waits to be killed.
ONE_EVENT = """
import sys, time
from archive_samples import HASH_A, session
from gripwatch.archive import ArchiveWriter
w = ArchiveWriter(sys.argv[1], session=session("crash test"))
w.write_event(path="/p/trap.stl", content_hash=HASH_A, size=7, kind="created", time_ns=7)
print(w.paths[0], flush=True)
time.sleep(120)
"""


def _child(script: str, folder: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)])}
    return subprocess.Popen(
        [sys.executable, "-c", script, str(folder)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _line(stream: IO[str] | None) -> str:
    if stream is None:
        raise RuntimeError("child has no stdout")
    line = stream.readline()
    if not line:
        raise RuntimeError("child exited early")
    return line.strip()


def _kill(child: subprocess.Popen[str]) -> None:
    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=30)  # reaps the child and closes its pipes
    assert child.returncode == -signal.SIGKILL


def test_sigkill_mid_stream_keeps_every_plan_returned_a_second_before(tmp_path: Path) -> None:
    child = _child(PLAN_LOOP, tmp_path)
    try:
        path = Path(_line(child.stdout))
        returned = 0
        while returned < 25:
            returned = int(_line(child.stdout))
        # the child keeps writing; after this second everything up to `returned` must stay
        time.sleep(1.05)
    finally:
        _kill(child)
    archive = read_archive([path])
    revisions = [p.revision for p in archive.plans]
    assert revisions[:returned] == list(range(1, returned + 1))
    assert revisions == list(range(1, len(revisions) + 1))  # a prefix: nothing torn or skipped
    assert len(revisions) > returned  # the kill did come mid-stream
    for p in archive.plans:
        assert p.result == trapezoid_result(40.0 + p.revision / 64, 20.0, 24.0)
    assert [e.size for e in archive.events][:returned] == list(range(1, returned + 1))
    (note,) = archive.notes
    complete = 1 + 3 * len(revisions) + (len(archive.events) - len(revisions))
    assert (
        note == f"{path}: not closed (writer killed or disk full?), "
        f"{complete} complete messages recovered"
    )

    # replay and history work on the unfinished file
    items = list(iter_replay(archive))
    assert [i.revision for i in items] == revisions
    assert all(isinstance(i, ReplayPlan) for i in items)
    assert items[1].previous == items[0].result
    (hist,) = part_histories(items)
    assert [r.revision for r in hist.rows] == revisions
    assert hist.rows[0].change is not None and hist.rows[0].change.first


def test_history_command_says_the_file_was_not_closed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    child = _child(PLAN_LOOP, tmp_path)
    try:
        path = Path(_line(child.stdout))
        while int(_line(child.stdout)) < 3:
            pass
    finally:
        _kill(child)
    parser = argparse.ArgumentParser()
    history_command.add_arguments(parser)
    assert history_command.run(parser.parse_args([str(path)])) == 0
    out, err = capsys.readouterr()
    assert f"note: {path}: not closed (writer killed or disk full?)" in err
    assert out.splitlines()[0] == "trap  (/p/trap.stl, lengths in mm)"
    assert out.splitlines()[2].split()[:3] == [
        "1",
        time.strftime("%Y-%m-%d", time.gmtime(T0_NS // 10**9)),
        time.strftime("%H:%M:%SZ", time.gmtime(T0_NS // 10**9)),
    ]


def test_an_event_survives_sigkill_once_the_flush_interval_passed(tmp_path: Path) -> None:
    child = _child(ONE_EVENT, tmp_path)
    try:
        path = Path(_line(child.stdout))
        time.sleep(1.05)
    finally:
        _kill(child)
    archive = read_archive([path])
    assert [(e.kind, e.size, e.time_ns) for e in archive.events] == [("created", 7, 7)]
    assert len(archive.sessions) == 1
    assert archive.notes == [
        f"{path}: not closed (writer killed or disk full?), 2 complete messages recovered"
    ]


def test_every_truncation_reads_as_a_prefix(tmp_path: Path) -> None:
    """Cut a finished file at many lengths: never an exception, always a prefix of plans."""
    with ArchiveWriter(tmp_path / "full.mcap", session=session(), chunk_kb=1) as w:
        for k in range(1, 9):
            w.write_event(path="/p/u.stl", content_hash=HASH_A, size=k, kind="modified")
            write_u_plan(w, revision=k, saved_at_ns=T0_NS + k)
    data = w.paths[0].read_bytes()
    cut = tmp_path / "cut.mcap"
    seen_counts: set[int] = set()
    for length in [*range(0, 64), *range(64, len(data), 97), len(data) - 1]:
        cut.write_bytes(data[:length])
        archive = read_archive([cut])
        revisions = [p.revision for p in archive.plans]
        assert revisions == list(range(1, len(revisions) + 1))
        assert all(p.result == u_result() for p in archive.plans)
        assert len(archive.notes) == 1
        if length < 8:  # not even the magic: nothing says this was ever an archive
            assert archive.notes[0].startswith(f"{cut}: not an MCAP file")
        else:
            assert archive.notes[0].startswith(f"{cut}: not closed (writer killed or disk full?)")
        seen_counts.add(len(revisions))
    assert seen_counts == set(range(0, 9))  # every prefix length was met
