"""Sinks: flags and config resolved, a file, a served web viewer, missing viewers and displays."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import textwrap
import time
import urllib.request
import warnings
from pathlib import Path

import psutil
import pytest
from rerun.chunk import RrdReader
from rerun.error_utils import RerunWarning
from rrd_readback import load_result, read_blueprints, read_recording, temporal

from gripwatch.config import RerunSettings
from gripwatch.rerun_log import PlanLogger
from gripwatch.sinks import (
    Recording,
    SinkError,
    SinkOptions,
    add_sink_arguments,
    connect_url,
    parse_serve,
)
from gripwatch.webviewer import free_port, rerun_executable

REPO = Path(__file__).resolve().parents[1]
T0 = 1_700_000_000_000_000_000


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_sink_arguments(parser)
    return parser.parse_args(list(argv))


def test_flag_then_config_then_default() -> None:
    config = RerunSettings(rrd="from-config.rrd", spawn=True, serve="9090", connect="")
    default = Path("recordings/session.rrd")
    assert SinkOptions.resolve(parse(), config, default_rrd=default) == SinkOptions(
        rrd="from-config.rrd", spawn=True, serve="9090", connect=""
    )
    assert SinkOptions.resolve(
        parse("--rrd", "flag.rrd", "--no-spawn", "--serve", "0.0.0.0:80", "--connect", "9876"),
        config,
    ) == SinkOptions(rrd="flag.rrd", spawn=False, serve="0.0.0.0:80", connect="9876")
    assert SinkOptions.resolve(None, RerunSettings(), default_rrd=default).rrd == str(default)
    assert SinkOptions.resolve(parse(), RerunSettings()) == SinkOptions()


def test_bad_values_name_their_source() -> None:
    with pytest.raises(SinkError, match=r"--serve '99999'"):
        SinkOptions.resolve(parse("--serve", "99999"), RerunSettings())
    with pytest.raises(SinkError, match=r"rerun.serve 'x:y'"):
        SinkOptions.resolve(parse(), RerunSettings(serve="x:y"))
    with pytest.raises(SinkError, match=r"rerun.connect 'http://h:1/proxy'"):
        SinkOptions.resolve(parse(), RerunSettings(connect="http://h:1/proxy"))
    # and the config file the setting came from, as every other setting's error does
    with pytest.raises(SinkError) as info:
        SinkOptions.resolve(parse(), RerunSettings(rrd="/proc/x.rrd"), source="my.toml")
    assert str(info.value) == (
        "my.toml: rerun.rrd '/proc/x.rrd': cannot be written: No such file or directory"
    )


def test_a_config_s_rrd_refused_at_rerun_s_first_write_is_named_as_the_setting(
    tmp_path: Path,
) -> None:
    """The byte written before planning passes, rerun's first write does not (a file size
    limit of one byte, as a disk that fills between the two): the error names the
    setting and its config file, not a flag the user never gave."""
    import resource

    config = tmp_path / "c.toml"
    config.write_text(f'[rerun]\nrrd = "{tmp_path / "out.rrd"}"\n')
    example = Path(__file__).resolve().parents[1] / "examples" / "bracket.geojson"

    def one_byte_files() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (1, 1))

    proc = subprocess.run(
        [sys.executable, "-m", "gripwatch", "plan", str(example), "--config", str(config)],
        preexec_fn=one_byte_files, capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )
    assert proc.returncode == 2
    first = proc.stderr.splitlines()[0]
    assert first.startswith(f"gripwatch: {config}: rerun.rrd '{tmp_path / 'out.rrd'}': "
                            "cannot be written: "), proc.stderr
    assert "File too large" in first


def test_serve_and_connect_forms() -> None:
    assert parse_serve("9090") == ("127.0.0.1", 9090)
    assert parse_serve("0.0.0.0:9090") == ("0.0.0.0", 9090)
    assert parse_serve("[::1]:9090") == ("::1", 9090)
    assert parse_serve("localhost:1") == ("localhost", 1)
    for bad in ("", "0", "65536", "host:", "12ab"):
        with pytest.raises(SinkError):
            parse_serve(bad)
    assert connect_url("9876") == "rerun+http://127.0.0.1:9876/proxy"
    assert connect_url("10.0.0.5:9000") == "rerun+http://10.0.0.5:9000/proxy"
    assert connect_url("rerun+https://viewer.example/proxy") == "rerun+https://viewer.example/proxy"


def test_rrd_folder_is_created_and_a_bad_one_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "recordings" / "deep" / "a.rrd"
    with Recording(SinkOptions(rrd=str(path))) as recording:
        PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
    assert temporal(read_recording(path)["/box_40x20/grips"])[0]["revision"] == 1
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SinkError, match="cannot create its folder"):
        Recording(SinkOptions(rrd=str(blocker / "a.rrd")))
    with pytest.raises(SinkError, match="is a folder"):
        Recording(SinkOptions(rrd=str(tmp_path)))


def test_no_display_skips_spawn_and_keeps_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        pytest.fail("this test needs a platform where the display comes from $DISPLAY")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    path = tmp_path / "a.rrd"
    started = time.monotonic()
    with Recording(SinkOptions(rrd=str(path), spawn=True)) as recording:
        PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
        notes = list(recording.notes)
    assert time.monotonic() - started < 30  # no long wait for a viewer that cannot open
    assert len(notes) == 1 and notes[0].startswith("no display") and "--spawn ignored" in notes[0]
    assert "/box_40x20/grips" in read_recording(path)


def test_connect_to_nobody_is_a_note(tmp_path: Path) -> None:
    port = free_port("127.0.0.1")
    path = tmp_path / "a.rrd"
    with Recording(SinkOptions(rrd=str(path), connect=str(port))) as recording:
        PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
        notes = list(recording.notes)
    assert notes == [
        f"--connect rerun+http://127.0.0.1:{port}/proxy: no viewer is listening "
        "there; not connected"
    ]
    assert "/box_40x20/grips" in read_recording(path)


def _listening(pid: int) -> set[tuple[str, int]]:
    return {
        (c.laddr.ip, c.laddr.port)
        for c in psutil.Process(pid).net_connections("tcp")
        if c.status == psutil.CONN_LISTEN
    }


def test_serve_hosts_a_web_viewer_on_localhost_only(tmp_path: Path) -> None:
    port = free_port("127.0.0.1")
    with Recording(SinkOptions(serve=str(port))) as recording:
        server = recording.web_viewer
        assert server is not None and server.pid is not None
        pid = server.pid
        assert recording.notes == [f"web viewer at {recording.viewer_url}"]
        assert recording.viewer_url.startswith(f"http://127.0.0.1:{port}/?url=")
        assert _listening(pid) == {("127.0.0.1", port), ("127.0.0.1", server.grpc_port)}
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as page:
            assert page.status == 200 and b"rerun" in page.read().lower()
        PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
        assert len(recording.notes) == 1  # the flush reached the server: no note
        # A second client (rerun's CLI saving what the server holds) sees the plan.
        saved = tmp_path / "from-server.rrd"
        assert _saved_from(server.grpc_url, saved, "/box_40x20/grips")
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE


def _saved_from(url: str, path: Path, entity: str) -> bool:
    """Run ``rerun URL --save PATH`` until PATH holds ``entity`` (at most 30 s)."""
    cmd = [
        str(rerun_executable()),
        url,
        "--save",
        str(path),
        "--bind",
        "127.0.0.1",
        "--port",
        str(free_port("127.0.0.1")),
    ]
    with subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as proc:
        try:
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline:
                time.sleep(0.1)
                if not path.exists() or path.stat().st_size == 0:
                    continue
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RerunWarning)  # no footer yet
                        if entity in {c.entity_path for c in RrdReader(path).stream()}:
                            return True
                except (ValueError, RuntimeError, OSError):
                    continue  # caught the file mid-write; read it again
            return False
        finally:
            proc.terminate()
            proc.wait()


def test_serve_on_a_busy_port_is_a_note(tmp_path: Path) -> None:
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        path = tmp_path / "a.rrd"
        with Recording(SinkOptions(rrd=str(path), serve=str(port))) as recording:
            PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
            notes = list(recording.notes)
            assert recording.web_viewer is None
    assert notes == [f"--serve {port}: port {port} on 127.0.0.1 is already in use; not serving"]
    assert "/box_40x20/grips" in read_recording(path)


def test_blueprint_is_in_the_file(tmp_path: Path) -> None:
    path = tmp_path / "a.rrd"
    with Recording(SinkOptions(rrd=str(path))) as recording:
        logger = PlanLogger(recording)
        logger.log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
        logger.log_plan(load_result("plate_hole"), revision=1, saved_at_ns=T0)
    stores = read_blueprints(path)
    assert len(stores) == 3  # at the start, with the first part, with the second

    def views(store: dict) -> set[tuple[str, str]]:
        return {
            (r["ViewBlueprint:class_identifier"][0], r["ViewBlueprint:space_origin"][0])
            for e, rows in store.items()
            if e.startswith("/view/")
            for r in rows
            if "ViewBlueprint:class_identifier" in r
        }

    per_part = {
        ("2D", "/box_40x20"),
        ("3D", "/box_40x20/world"),
        ("TextDocument", "/box_40x20/summary"),
        ("TimeSeries", "/box_40x20/metrics"),
    }
    both = per_part | {(k, o.replace("/box_40x20", "/plate_with_hole")) for k, o in per_part}
    found = [views(s) for s in stores]
    assert per_part in found and both in found
    for store in stores:
        timelines = [
            r["TimePanelBlueprint:timeline"]
            for r in store["/time_panel"]
            if "TimePanelBlueprint:timeline" in r
        ]
        assert timelines == [["revision"]]
    tabs = [s for s in stores if views(s) == both][0]
    containers = [r for e, rows in tabs.items() if e.startswith("/container/") for r in rows]
    names = {r.get("ContainerBlueprint:display_name", [None])[0] for r in containers}
    assert {"box_40x20", "plate_with_hole"} <= names


WRITER = textwrap.dedent("""
    import json, sys, time
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording, SinkOptions
    result = json.load(open(sys.argv[2]))
    recording = Recording(SinkOptions(rrd=sys.argv[1]))
    PlanLogger(recording).log_plan(result, revision=7, saved_at_ns=1)
    print("logged", flush=True)
    time.sleep(600)
""")


def test_a_killed_writer_keeps_every_flushed_revision(tmp_path: Path) -> None:
    path = tmp_path / "killed.rrd"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    with subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path), str(REPO / "tests" / "data" / "rectangle.json")],
        stdout=subprocess.PIPE,
        env=env,
        text=True,
    ) as proc:
        try:
            assert proc.stdout is not None and proc.stdout.readline().strip() == "logged"
        finally:
            proc.send_signal(signal.SIGKILL)  # no chance to flush again or write a footer
            proc.wait()
    with pytest.warns(RerunWarning, match="no footer"):
        rows = read_recording(path)
    table = temporal(rows["/box_40x20/grips"])
    assert [r["revision"] for r in table] == [7]
    assert table[0]["p"] == [g["p"] for g in load_result("rectangle")["grips"]]


@pytest.mark.parametrize("how", ["ctrl-c to the process group", "sigterm to gripwatch"])
def test_a_served_plan_ends_cleanly_and_takes_its_viewer_along(how: str) -> None:
    # Ctrl-C reaches the whole process group: a viewer that died with it before the
    # recording disconnected left rerun's SDK printing transport ERROR lines. A SIGTERM to
    # gripwatch alone used to end it at once, leaving the viewer running with no owner.
    port = free_port("127.0.0.1")
    cmd = [sys.executable, "-m", "gripwatch", "plan", str(REPO / "examples" / "bracket.geojson"),
           "--serve", str(port)]
    with subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          start_new_session=True) as proc:
        assert proc.stderr is not None
        lines = [proc.stderr.readline() for _ in range(2)]
        assert lines[1].startswith("serving the viewer at "), lines
        (viewer,) = psutil.Process(proc.pid).children()
        try:
            if how.startswith("ctrl-c"):
                os.killpg(proc.pid, signal.SIGINT)
            else:
                proc.send_signal(signal.SIGTERM)
            rest = proc.stderr.read()
            assert proc.wait(timeout=30) == 0
            assert "ERROR" not in rest and rest == "", rest
            assert not viewer.is_running() or viewer.status() == psutil.STATUS_ZOMBIE
        finally:  # a failure here must not leave a viewer serving on this machine
            if viewer.is_running():
                viewer.kill()


def test_the_hint_for_a_recording_says_when_this_machine_cannot_open_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from gripwatch.sinks import rrd_hint

    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert rrd_hint("r/a.rrd") == "open it with: rerun r/a.rrd (on a machine with a display)"
    monkeypatch.setenv("DISPLAY", ":0")
    assert rrd_hint("r/a.rrd") == "open it with: rerun r/a.rrd"
    # a command to paste: a space used to split it in two
    assert rrd_hint("my recs/a ü.rrd") == "open it with: rerun 'my recs/a ü.rrd'"


def test_a_pipe_as_the_rrd_gets_the_recording_and_nothing_before_it(tmp_path: Path) -> None:
    # the writability probe must not put a byte into a stream read by `rerun -`, nor wait
    # for the reader of a pipe before it is the recording's turn to write
    import threading

    fifo = tmp_path / "pipe.rrd"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    with Recording(SinkOptions(rrd=str(fifo))) as recording:
        PlanLogger(recording).log_plan(load_result("rectangle"), revision=1, saved_at_ns=T0)
    reader.join(30)
    assert got and got[0][:4] == b"RRF2"
