"""An ``.rrd`` file whose disk fills up while it is written: one line naming it, and
nothing stalls.

rerun's own file sink, after a failed write, waits for ever when the recording is
disconnected (rerun-sdk 0.41); gripwatch writes the file itself from a pipe. A file size
limit (``RLIMIT_FSIZE``, with SIGXFSZ ignored so that a write past it fails with EFBIG)
stands in for a full disk in a real subprocess: the probe byte before planning passes,
a later write does not.
"""

from __future__ import annotations

import resource
import signal
import subprocess
import sys
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import pytest
from test_watch_process import Watcher
from watch_support import write_atomic

from gripwatch.archive import read_archive

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "bracket.geojson"
TOO_LARGE = "cannot be written: File too large"


def file_size_limit(limit_bytes: int) -> Callable[[], None]:
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return limit


def run_gripwatch(
    *argv: str, cwd: Path, preexec: Callable[[], None] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gripwatch", *argv], preexec_fn=preexec, capture_output=True,
        text=True, timeout=120, cwd=cwd,
    )


def demo_part(name: str) -> bytes:
    return resources.files("gripwatch").joinpath("demo_parts", name).read_bytes()


@pytest.mark.parametrize("where", ["start", "middle", "end"])
def test_plan_whose_rrd_fills_the_disk_ends_with_one_line_and_status_2(
    tmp_path: Path, where: str
) -> None:
    """Cut at the first writes, halfway, and in the last kB (the end of the stream, written
    as the recording closes; a run's size varies by some 100 bytes): before, the first
    two waited for ever and the last ended with status 0 and rerun's own ERROR line."""
    out = tmp_path / "out.rrd"
    parts = [str(EXAMPLE), str(REPO / "examples" / "bowtie.geojson")]  # a plan, an error
    whole = run_gripwatch("plan", *parts, "--rrd", str(out), cwd=tmp_path)
    assert whole.returncode == 2, whole.stderr  # the bowtie is not a valid polygon
    size = out.stat().st_size
    limit = {"start": 64, "middle": size // 2, "end": size - 1000}[where]
    out.unlink()  # else the probe's byte, appended to the whole file, is already refused
    cut = run_gripwatch(
        "plan", *parts, "--rrd", str(out), cwd=tmp_path,
        preexec=file_size_limit(limit),
    )
    assert cut.returncode == 2
    # the bowtie's line, then the file's; not rerun's own ERROR line
    assert cut.stderr.splitlines() == [
        *whole.stderr.splitlines()[:-1], f"gripwatch: --rrd '{out}': {TOO_LARGE}"
    ]
    assert whole.stderr.splitlines()[-1].startswith(f"wrote {out}")
    assert cut.stdout == whole.stdout  # the results stand: only the file is cut short
    assert out.stat().st_size == limit


def test_a_watcher_whose_rrd_fills_the_disk_keeps_planning_and_archiving(
    tmp_path: Path,
) -> None:
    folder, rec = tmp_path / "export", tmp_path / "rec"
    folder.mkdir()
    # the two plans' archive stays under the limit, the recording of the first does not
    w = Watcher(folder, rec, preexec=file_size_limit(50_000))
    w.wait_line("watching ")
    write_atomic(folder / "bracket.stl", demo_part("bracket_r1.stl"))
    w.wait_line("bracket r1:")
    write_atomic(folder / "bracket.stl", demo_part("bracket_r2.stl"))
    w.wait_line("bracket r2:")
    status, err = w.finish(signal.SIGTERM)
    assert status == 0, err
    (rrd,) = rec.glob("*.rrd")
    # the default file is named as such: the user gave no --rrd
    assert err == (
        f"gripwatch: recording '{rrd}': {TOO_LARGE}; the recording stops there, "
        "the archive goes on\n"
    )
    assert w.lines[-1] == f"recording: {rrd} stops short: {TOO_LARGE}"
    archive = read_archive(sorted(rec.glob("*.mcap")))
    assert archive.notes == []
    assert [(p.name, p.revision) for p in archive.plans] == [("bracket", 1), ("bracket", 2)]

    # replay of that archive into a file on the same full disk: one line, status 2
    replayed = tmp_path / "replay.rrd"
    cut = run_gripwatch(
        "replay", str(rec), "--rrd", str(replayed), cwd=tmp_path,
        preexec=file_size_limit(20_000),
    )
    assert cut.returncode == 2
    assert cut.stderr.splitlines()[-1] == f"gripwatch: --rrd '{replayed}': {TOO_LARGE}"


_MANY_FDS = r"""
import json, os, resource, sys
from pathlib import Path
sys.path.insert(0, sys.argv[2])
from rrd_readback import load_result
from gripwatch.rerun_log import PlanLogger
from gripwatch.sinks import Recording, SinkOptions

soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 4096), hard))
held = [os.open(os.devnull, os.O_RDONLY) for _ in range(1100)]
out = Path(sys.argv[1])
with Recording(SinkOptions(rrd=str(out))) as recording:
    PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=1)
print(json.dumps({"size": out.stat().st_size, "error": str(recording.file_error),
                  "max_fd": max(held)}))
"""


def test_the_pump_works_with_descriptors_past_1023(tmp_path: Path) -> None:
    """select() refuses a descriptor past 1023: the pump's thread died, and every flush
    waited its 5 s, the file stayed empty and closing the recording waited for ever."""
    import json

    out = tmp_path / "many.rrd"
    proc = subprocess.run(
        [sys.executable, "-c", _MANY_FDS, str(out), str(REPO / "tests")],
        capture_output=True, text=True, timeout=60, cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    assert got["max_fd"] > 1024
    assert got["error"] == "None" and got["size"] == out.stat().st_size > 1000
    assert proc.stderr == ""
