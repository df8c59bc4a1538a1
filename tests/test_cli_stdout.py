"""Standard output that cannot take the output: a full disk, a reader gone, no stdout.

Each case runs the real command in a subprocess without ``PYTHONUNBUFFERED``, so that
what a command leaves in the buffer is written only when it ends, as on a user's shell.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "bracket.geojson"


def _env() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("PYTHONUNBUFFERED", None)
    return env


@pytest.fixture(scope="module")
def archive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("stdout") / "a.mcap"
    subprocess.run(
        [sys.executable, "-m", "gripwatch", "plan", str(EXAMPLE), "--mcap", str(path)],
        check=True, capture_output=True, env=_env(), timeout=120,
    )
    return path


@pytest.mark.parametrize("as_json", [False, True])
def test_history_into_a_full_disk_is_one_line_and_status_2(archive: Path, as_json: bool) -> None:
    """history prints without flushing: the write failed only at the interpreter's exit,
    as 'Exception ignored ... OSError' with status 120."""
    full = Path("/dev/full")
    if not full.exists():
        pytest.fail("this test needs /dev/full (Linux)")
    cmd = [sys.executable, "-m", "gripwatch", "history", str(archive), *(["--json"] * as_json)]
    with full.open("w") as out:
        proc = subprocess.run(cmd, stdout=out, stderr=subprocess.PIPE, text=True,
                              env=_env(), timeout=120)
    assert (proc.returncode, proc.stderr) == (
        2, "gripwatch: standard output: cannot be written: No space left on device\n"
    )


def test_history_into_a_pipe_whose_reader_is_gone_is_status_0(archive: Path) -> None:
    """`gripwatch history a.mcap | true`: status 120 and a BrokenPipeError line before."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "gripwatch", "history", str(archive)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env(),
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert (proc.wait(timeout=120), err) == (0, "")


def test_a_closed_stdout_is_no_error(tmp_path: Path) -> None:
    """`gripwatch plan x >&-`: Python's stdout is None; print() writes nowhere."""
    proc = subprocess.run(
        [sys.executable, "-m", "gripwatch", "plan", str(EXAMPLE), "--svg", str(tmp_path / "x.svg")],
        preexec_fn=lambda: os.close(1), stderr=subprocess.PIPE, text=True, env=_env(),
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "x.svg").exists()
