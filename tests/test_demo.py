"""``gripwatch demo``: it runs, and its archive holds exactly the scripted revisions."""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

import pytest
import shapely
import trimesh
from make_demo_parts import THICKNESS_MM, outlines

from gripwatch.archive import read_archive
from gripwatch.cli import main
from gripwatch.commands.demo import CORRUPT, STEPS, demo_part_bytes


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@pytest.mark.parametrize("name", sorted(outlines()))
def test_bundled_parts_are_their_outlines_extruded(name: str) -> None:
    """Each shipped STL is a closed solid whose mid-height section is its outline
    (to float32 precision: STL stores single-precision coordinates)."""
    data = resources.files("gripwatch").joinpath("demo_parts", name).read_bytes()
    mesh = trimesh.load(trimesh.util.wrap_as_stream(data), file_type="stl")
    outline = outlines()[name]
    assert mesh.is_volume
    assert mesh.volume == pytest.approx(outline.area * THICKNESS_MM, rel=1e-6)
    section = mesh.section(plane_normal=[0, 0, 1], plane_origin=[0, 0, THICKNESS_MM / 2])
    planar, _ = section.to_2D(to_2D=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -5], [0, 0, 0, 1]])
    polys = shapely.union_all(list(planar.polygons_full))
    assert polys.symmetric_difference(outline).area < 1e-6 * outline.area


def test_the_demo_runs_and_archives_the_scripted_revisions(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rec = tmp_path / "rec"
    assert main(["demo", "--recordings", str(rec)]) == 0
    out = capsys.readouterr().out
    (mcap_file,) = rec.glob("*.mcap")
    (rrd_file,) = rec.glob("*.rrd")
    assert f"open it with: rerun {rrd_file}" in out
    assert f"archive:   {mcap_file}" in out and "Foxglove" in out
    assert sum(1 for line in out.splitlines() if line.startswith("watching ")) == 1
    assert "stopped after" not in out

    archive = read_archive([mcap_file])
    assert archive.notes == []  # closed properly
    # the expected record of each step, from the script itself
    expected_plans: dict[str, list[tuple[int, str]]] = {}
    expected_errors: list[tuple[str, int]] = []
    revision: dict[str, int] = {}
    unchanged = 0
    for step in STEPS:
        name = Path(step.target).stem
        if step.expect == "unchanged":
            unchanged += 1
            continue
        revision[name] = revision.get(name, 0) + 1
        if step.expect == "error":
            expected_errors.append((name, revision[name]))
        else:
            expected_plans.setdefault(name, []).append(
                (revision[name], sha(demo_part_bytes(step.source))))
    got_plans: dict[str, list[tuple[int, str]]] = {}
    for p in archive.plans:
        got_plans.setdefault(p.name, []).append((p.revision, p.content_hash))
    assert got_plans == expected_plans
    assert [(e.name, e.revision, e.stage) for e in archive.errors] == [
        (n, r, "load") for n, r in expected_errors]
    assert sum(1 for e in archive.events if e.kind == "unchanged") == unchanged == 1
    assert any(s.source == CORRUPT for s in STEPS)
    # the history table is printed, one block per part
    assert "bracket  (" in out and "spacer  (" in out
    assert rrd_file.stat().st_size > 0


@pytest.mark.parametrize("save", [2, 8])
def test_ctrl_c_during_the_demo_ends_it_at_once_and_cleanly(tmp_path: Path, save: int) -> None:
    # The demo waited up to a minute for the save in progress before it noticed.
    import os
    import signal
    import subprocess
    import sys
    import time

    rec = tmp_path / "rec"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1]),
           "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gripwatch", "demo", "--recordings", str(rec)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        start_new_session=True,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith(f"-- save {save}/"):
            break
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C does
    t0 = time.monotonic()
    try:
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    assert time.monotonic() - t0 < 15, out
    assert err == "", err
    (mcap_file,) = rec.glob("*.mcap")
    archive = read_archive([mcap_file])
    assert archive.notes == []  # finished: summary and index written
    if save == 2:  # save 1, and save 2 when it was planned before the stop
        assert [p.name for p in archive.plans] in (["spacer"], ["spacer", "bracket"]), out
    # its report looked like a whole run's; at the last save it said nothing at all
    assert f"demo: stopped after save {save} of 8\n" in out
    # its folder is gone with it: no part of it is planned "at the next start"
    assert "next start" not in out


def test_a_rotated_session_is_named_and_suggested_whole(tmp_path: Path) -> None:
    # Each rotated file used to get its own line and its own history command, which read
    # that file's plans only; the paths were not quoted for the shell either.
    import shlex
    import subprocess

    from gripwatch.watch.session import archive_files

    folder = tmp_path / "my recs"
    paths = [folder / "s.mcap", *(folder / f"s-{n}.mcap" for n in range(2, 12))]
    shown, arg = archive_files(paths)
    assert shown == f"{folder}/s.mcap ... s-11.mcap (11 files, one session)"
    for p in [*paths, folder / "t.mcap", folder / "s1.mcap"]:  # s1: a longer pid's session
        p.parent.mkdir(exist_ok=True)
        p.touch()
    expanded = subprocess.run(
        ["bash", "-c", f"printf '%s\\n' {arg}"], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert sorted(expanded) == sorted(str(p) for p in paths)
    assert archive_files(paths[:1]) == (str(paths[0]), shlex.quote(str(paths[0])))
