"""``python -m gripwatch watch`` as a real process: the ready line, signals, the files
it leaves. The MCAP files are read back with the mcap library's own readers."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import pytest
from mcap.reader import make_reader
from watch_support import square, write_atomic

from gripwatch.archive import read_archive

REPO = Path(__file__).resolve().parents[1]


class Watcher:
    """A watcher subprocess whose stdout lines are collected by a thread."""

    def __init__(
        self, folder: Path, recordings: Path, *extra: str, group: bool = False,
        unset: tuple[str, ...] = (), preexec: Callable[[], None] | None = None,
        prefix: tuple[str, ...] = (),
    ) -> None:
        env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONUNBUFFERED": "1"}
        for name in unset:
            env.pop(name, None)
        self.proc = subprocess.Popen(
            [*prefix, sys.executable, "-m", "gripwatch", "watch", str(folder), "--recordings",
             str(recordings), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO,
            start_new_session=group,  # its own process group, as under a service manager
            preexec_fn=preexec,
        )
        self.lines: list[str] = []
        self._cv = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        stdout = self.proc.stdout
        if stdout is None:
            return
        for line in stdout:
            with self._cv:
                self.lines.append(line.rstrip("\n"))
                self._cv.notify_all()

    def wait_line(self, start: str, count: int = 1, timeout_s: float = 60.0) -> None:
        end = time.monotonic() + timeout_s
        with self._cv:
            while sum(1 for s in self.lines if s.startswith(start)) < count:
                left = end - time.monotonic()
                if left <= 0 or self.proc.poll() is not None:
                    raise TimeoutError(f"no {count} lines {start!r}: {self.lines}")
                self._cv.wait(min(left, 0.2))

    def finish(self, sig: int, *, group: bool = False) -> tuple[int, str]:
        if group:
            os.killpg(self.proc.pid, sig)  # the watcher and its workers alike
        else:
            self.proc.send_signal(sig)
        status = self.proc.wait(60)
        self._reader.join(10)
        err = ""
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                if stream is self.proc.stderr:
                    err = stream.read()
                stream.close()
        return status, err


def bracket_bytes() -> bytes:
    return resources.files("gripwatch").joinpath("demo_parts", "bracket_r2.stl").read_bytes()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_leaves_a_closed_complete_archive_and_status_0(
    tmp_path: Path, sig: int
) -> None:
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    (folder / "early.geojson").write_bytes(square(2))  # planned by the scan at start
    w = Watcher(folder, rec)
    w.wait_line("watching ")
    write_atomic(folder / "bracket.stl", bracket_bytes())
    w.wait_line("bracket r1:")
    w.wait_line("early r1:")
    status, err = w.finish(sig)
    assert status == 0, err
    assert [s for s in w.lines if s.startswith("watching")] == [f"watching {folder}"]
    (mcap_file,) = sorted(rec.glob("*.mcap"))
    with open(mcap_file, "rb") as f:  # the seeking reader needs the summary and index
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count >= 5  # session, 2 events, 2 plans (+ scenes)
    archive = read_archive([mcap_file])
    assert archive.notes == []
    plans = {p.name: p for p in archive.plans}
    assert set(plans) == {"bracket", "early"}
    assert plans["bracket"].content_hash == hashlib.sha256(bracket_bytes()).hexdigest()
    assert plans["bracket"].revision == 1
    assert archive.sessions[0].command == "watch"
    assert archive.sessions[0].data["folder"] == str(folder)  # the folder watched, absolute
    (rrd,) = rec.glob("*.rrd")
    assert err == ""  # not even rerun's warning about the file's missing footer
    # No footer: rerun keeps a footer's chunk index in memory until the file is closed,
    # which grew a long-running watcher by 0.18 MB per save. rerun still reads it all.
    from rerun.chunk import RrdReader
    from rerun.error_utils import RerunWarning

    with pytest.warns(RerunWarning, match="no footer"):
        reader = RrdReader(rrd)
    logged = {str(c.entity_path) for c in reader.stream()}
    assert {"/bracket/grips", "/early/grips"} <= logged, sorted(logged)[:20]


def test_a_sink_that_was_skipped_is_said_on_stderr_not_among_the_happenings(
    tmp_path: Path,
) -> None:
    # stdout is one line per happening, for scripts; the note came there without a prefix
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    w = Watcher(folder, rec, "--spawn", unset=("DISPLAY", "WAYLAND_DISPLAY"))
    w.wait_line("watching ")
    status, err = w.finish(signal.SIGTERM)
    assert status == 0
    assert [line for line in w.lines if "no display" in line] == []
    (note,) = [line for line in err.splitlines() if "no display" in line]
    assert note.startswith("gripwatch: no display")


def test_sigterm_to_the_process_group_finishes_the_plan_in_flight(tmp_path: Path) -> None:
    # ``systemctl stop`` and a terminal's Ctrl-C signal the whole group. The workers used to
    # die of SIGTERM: the plan in flight was archived as "the planning process died (exit
    # code -15)", and a job then sent to a dead worker ended the watcher without a word.
    from shapely.geometry import mapping

    from gripwatch.bench.shapes import star

    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    settings = tmp_path / "gripwatch.toml"
    settings.write_text("[watch]\nworkers = 1\nshutdown_grace_s = 120.0\n")
    w = Watcher(folder, rec, "--config", str(settings), group=True)
    w.wait_line("watching ")
    write_atomic(folder / "first.geojson", square(2))
    w.wait_line("first r1:")  # the worker is up
    big = {"type": "Feature", "properties": {}, "geometry": mapping(star(1024))}
    write_atomic(folder / "big.geojson", json.dumps(big).encode())
    write_atomic(folder / "small.geojson", square(2))  # waits for the one worker
    time.sleep(1.5)  # the big part is in flight (0.5 s to settle, then seconds of planning)
    status, err = w.finish(signal.SIGTERM, group=True)
    assert status == 0, err
    said = {s.split(":")[0].split(" ")[0]: s for s in w.lines}
    assert "grips" in said["big"] and "error" not in said["big"], w.lines
    assert said["small"] == "small: not planned, the watcher stopped first; it is planned at " \
        "the next start", w.lines
    (mcap_file,) = sorted(rec.glob("*.mcap"))
    assert said["archive"] == f"archive: {mcap_file}"
    archive = read_archive([mcap_file])
    assert "big" in [p.name for p in archive.plans] and archive.errors == []


def test_sigkill_leaves_a_readable_archive_with_every_finished_plan(tmp_path: Path) -> None:
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    w = Watcher(folder, rec)
    w.wait_line("watching ")
    sides = [3, 4, 5]
    for i, side in enumerate(sides):
        write_atomic(folder / "p.geojson", square(side))
        w.wait_line("p r", count=i + 1)
    time.sleep(1.0)  # the promise: plans finished over a second before the kill
    status, _ = w.finish(signal.SIGKILL)
    assert status == -signal.SIGKILL
    (mcap_file,) = sorted(rec.glob("*.mcap"))
    archive = read_archive([mcap_file])
    assert any("not closed" in n for n in archive.notes)
    assert [p.revision for p in archive.plans] == [1, 2, 3]
    assert [p.content_hash for p in archive.plans] == [
        hashlib.sha256(square(s)).hexdigest() for s in sides]
    assert [p.result["slice"]["area"] for p in archive.plans] == [9.0, 16.0, 25.0]


def test_a_folder_that_does_not_exist_is_a_one_line_error(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-m", "gripwatch", "watch", str(tmp_path / "nope"), "--recordings",
         str(tmp_path / "rec")], capture_output=True, text=True, env=env, cwd=REPO, timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == f"gripwatch: {tmp_path / 'nope'}: no such folder"
    assert not (tmp_path / "rec").exists()


@pytest.mark.parametrize("recordings", ["a-file", "a-file/sub"])
def test_recordings_that_cannot_be_a_folder_are_a_one_line_error(
    tmp_path: Path, recordings: str
) -> None:
    (tmp_path / "a-file").write_text("not a folder")
    (tmp_path / "parts").mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-m", "gripwatch", "watch", str(tmp_path / "parts"), "--recordings",
         str(tmp_path / recordings)], capture_output=True, text=True, env=env, cwd=REPO,
        timeout=60,
    )
    assert done.returncode == 2
    problem = ("is a file, not a folder for recordings" if recordings == "a-file"
               else f"cannot create folder: {tmp_path / 'a-file'} is a file, not a folder")
    assert done.stderr.strip() == f"gripwatch: {tmp_path / recordings}: {problem}"
    assert (tmp_path / "a-file").read_text() == "not a folder"


def without_permission_override() -> tuple[str, ...]:
    """A command prefix under which file permissions hold: root reads any folder unless
    it drops its override capabilities (setpriv, util-linux); others need nothing."""
    if os.geteuid() != 0:
        return ()
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.fail("as root this test needs setpriv (util-linux) to make a folder unreadable")
    return (setpriv, "--bounding-set=-dac_override,-dac_read_search", "--inh-caps=-all")


def test_a_subfolder_that_cannot_be_listed_is_said_once_and_the_rest_is_watched(
    tmp_path: Path,
) -> None:
    """os.walk skips a folder it cannot list without a word: its parts were silently not
    watched."""
    folder, rec = tmp_path / "export", tmp_path / "rec"
    secret = folder / "secret"
    secret.mkdir(parents=True)
    (secret / "hidden.geojson").write_bytes(square(2))
    (folder / "open.geojson").write_bytes(square(3))
    secret.chmod(0)
    try:
        w = Watcher(folder, rec, prefix=without_permission_override())
        w.wait_line("open r1:")
        write_atomic(folder / "later.geojson", square(4))  # and the watcher goes on
        w.wait_line("later r1:")
        status, err = w.finish(signal.SIGTERM)
    finally:
        secret.chmod(0o755)
    assert status == 0, err
    assert [line for line in w.lines if "secret" in line or "hidden" in line] == [
        "cannot look into secret/: Permission denied; its parts are not watched"
    ]


def test_a_folder_gone_before_it_is_scanned_is_not_said_unreadable(tmp_path: Path) -> None:
    """An exporter's scratch folder, made and removed at once: the scan of a new folder
    that is already gone is no folder the watcher cannot look into."""
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    w = Watcher(folder, rec)
    w.wait_line("watching ")
    for i in range(30):
        scratch = folder / f"tmp{i}"
        scratch.mkdir()
        (scratch / "x.geojson").write_bytes(square(1))
        shutil.rmtree(scratch)
    write_atomic(folder / "after.geojson", square(2))
    w.wait_line("after r1:")
    status, err = w.finish(signal.SIGTERM)
    assert status == 0, err
    assert [line for line in w.lines if "cannot look" in line] == []


def test_two_watchers_started_together_keep_their_own_recordings(tmp_path: Path) -> None:
    # started in the same second, they used to write one .rrd: one recording was lost
    rec = tmp_path / "rec"
    watchers = []
    for name in ("a", "b"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / f"{name}.geojson").write_bytes(square(2))
        watchers.append(Watcher(folder, rec))
    for w, name in zip(watchers, ("a", "b"), strict=True):
        w.wait_line(f"{name} r1:")
    for w in watchers:
        status, err = w.finish(signal.SIGTERM)
        assert status == 0, err
    rrds = sorted(rec.glob("*.rrd"))
    assert len(rrds) == 2 and len(sorted(rec.glob("*.mcap"))) == 2
    from rerun.chunk import RrdReader

    logged = []
    for rrd in rrds:
        with pytest.warns(Warning, match="no footer"):
            reader = RrdReader(rrd)
        logged.append({str(c.entity_path).split("/")[1] for c in reader.stream()} & {"a", "b"})
    assert sorted(logged, key=sorted) == [{"a"}, {"b"}]
    # each recording is named like its session's archive
    assert {r.stem for r in rrds} == {m.stem for m in rec.glob("*.mcap")}


def test_a_default_recording_name_already_taken_is_never_reused(tmp_path: Path) -> None:
    from gripwatch.watch.session import default_rrd

    now = time.time_ns()
    first = default_rrd(tmp_path, now)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(now // 10**9))
    assert first.name == f"gripwatch-{stamp}-{os.getpid()}.rrd" and not first.exists()
    first.touch()
    assert default_rrd(tmp_path, now).name == f"gripwatch-{stamp}-{os.getpid()}-2.rrd"


@pytest.mark.parametrize("after_s", [0.2, 0.4, 0.6, 0.9, 1.3])
def test_ctrl_c_while_it_starts_is_quiet(tmp_path: Path, after_s: float) -> None:
    # a Ctrl-C while Python loads gripwatch printed a traceback of the import it hit
    folder = tmp_path / "export"
    folder.mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gripwatch", "watch", str(folder), "--recordings",
         str(tmp_path / "rec")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, cwd=REPO)
    time.sleep(after_s)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err
    # before Python's own handler is in place SIGINT kills (-2); while loading, 130;
    # once the watcher runs, a clean stop (0)
    assert proc.returncode in (0, 130, -signal.SIGINT), (proc.returncode, err)


def test_saves_right_after_the_ready_line_are_each_planned(tmp_path: Path) -> None:
    # "watching" came before the planning processes had loaded (some 3 s): the first
    # save waited in the queue, and the next save of the part superseded it
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    w = Watcher(folder, rec)
    w.wait_line("watching ")
    demo = resources.files("gripwatch").joinpath("demo_parts")
    contents = [demo.joinpath(f"bracket_r{k}.stl").read_bytes() for k in (1, 2, 3)]
    for data in contents:
        write_atomic(folder / "x.stl", data)
        time.sleep(0.9)  # past the stability wait, well before a process loads
    w.wait_line("x r3:")
    status, err = w.finish(signal.SIGTERM)
    assert status == 0, err
    plans = read_archive(sorted(rec.glob("*.mcap"))).plans
    assert [(p.revision, p.content_hash) for p in plans] == [
        (k + 1, hashlib.sha256(data).hexdigest()) for k, data in enumerate(contents)]
